// The two kinds of failure the host reports, so callers map them to exit codes in one
// place: bad user input (exit code 2) and everything else going wrong (exit code 1).
#ifndef VKPICK_HOST_ERRORS_H
#define VKPICK_HOST_ERRORS_H

#include <stdexcept>

namespace vkpick {

// The user's input is wrong (a file, a camera, an argument): a one-line message naming
// the problem, and the file and line where there is one. Exit code 2.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The input was fine but the work failed (device, driver, I/O while writing). Exit code 1.
struct RuntimeFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace vkpick

#endif  // VKPICK_HOST_ERRORS_H
