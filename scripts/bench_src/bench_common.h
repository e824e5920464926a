// What the benchmark drivers (bench_driver.cpp, bench_instances.cpp) share: wall-clock
// milliseconds, medians, --size's WxH, and main (VKPICK_BENCH_MAIN) with its reporting of the
// result and of failures.
#ifndef VKPICK_BENCH_COMMON_H
#define VKPICK_BENCH_COMMON_H

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <exception>
#include <iostream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace vkpick::bench {

using Clock = std::chrono::steady_clock;

inline double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

// WIDTHxHEIGHT (--size) as (width, height).
inline std::pair<uint32_t, uint32_t> parse_size(const std::string& v) {
  const auto x = v.find('x');
  if (x == std::string::npos) throw std::invalid_argument("--size takes WxH");
  return {uint32_t(std::stoul(v.substr(0, x))), uint32_t(std::stoul(v.substr(x + 1)))};
}

// Prints run(parse(argc, argv)) (a JSON value) on stdout and returns 0; a bad argument
// (std::invalid_argument) returns 2 and any other failure 1, each with a line on stderr.
template <class Parse, class Run>
int driver_main(const char* name, int argc, char** argv, Parse parse, Run run) {
  try {
    const auto options = parse(argc, argv);
    std::cout << run(options).dump() << "\n";
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << name << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << name << ": error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace vkpick::bench

// A driver's main: driver_main under the binary's NAME, over the vkpick::bench::parse and
// vkpick::bench::run of the file that ends with it.
#define VKPICK_BENCH_MAIN(NAME)                                                                    \
  int main(int argc, char** argv) {                                                                \
    return vkpick::bench::driver_main(NAME, argc, argv, vkpick::bench::parse, vkpick::bench::run); \
  }

#endif  // VKPICK_BENCH_COMMON_H
