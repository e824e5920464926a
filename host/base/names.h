// Tables of the names of an enum's values ({name, value} pairs, one per value), read both
// ways: the name a value is written as, and the value a name stands for.
#ifndef VKPICK_HOST_BASE_NAMES_H
#define VKPICK_HOST_BASE_NAMES_H

#include <cstddef>
#include <optional>
#include <string_view>
#include <utility>

namespace vkpick {

template <class E, std::size_t N>
const char* name_in(const std::pair<const char*, E> (&names)[N], E value) {
  for (const auto& [name, v] : names)
    if (v == value) return name;
  return "?";
}

template <class E, std::size_t N>
std::optional<E> value_in(const std::pair<const char*, E> (&names)[N], std::string_view name) {
  for (const auto& [n, v] : names)
    if (name == n) return v;
  return std::nullopt;
}

}  // namespace vkpick

#endif  // VKPICK_HOST_BASE_NAMES_H
