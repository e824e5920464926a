// The two kinds of failure the host reports, so callers map them to exit codes in one
// place: bad user input (exit code 2) and everything else going wrong (exit code 1).
#ifndef VKPICK_HOST_BASE_ERRORS_H
#define VKPICK_HOST_BASE_ERRORS_H

#include <stdexcept>
#include <string>
#include <string_view>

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

// Bytes from a file or a request as they may appear in a message: valid UTF-8 text is kept,
// and every byte that is not part of it, or that would act on a terminal, is written as
// \xNN (two uppercase hex digits): invalid UTF-8 (stray, overlong, surrogate or truncated
// sequences), the C0 controls and DEL (0x00-0x1F, 0x7F), the C1 controls (U+0080-U+009F)
// and the bidirectional overrides (U+202A-U+202E, U+2066-U+2069), each of its bytes. A
// backslash is written \\, so the escapes are unambiguous. Every message that quotes
// content goes through this (docs/conventions.md, "Exit codes").
std::string printable(std::string_view bytes);

}  // namespace vkpick

#endif  // VKPICK_HOST_BASE_ERRORS_H
