// JSON Lines over a pair of descriptors (stdin, stdout): one request object per line, one
// response line per request line, in order. Logs go to stderr only. Whitespace-only lines
// are skipped. A line longer than Limits::max_request_bytes is read past (never held) and
// answered too_large.
//
// Lines are parsed and submitted as they are read, without waiting for earlier answers,
// so a burst of lines is batched on the device; a writer thread answers them in order.
// Reading stops at end of input, at a shutdown line or when shutdown is requested; every
// line read by then is answered before this returns.
#ifndef VKPICK_SERVICE_TRANSPORT_STDIO_TRANSPORT_H
#define VKPICK_SERVICE_TRANSPORT_STDIO_TRANSPORT_H

#include "service/service.h"
#include "service/shutdown.h"

namespace vkpick::service {

void run_stdio(Service& service, Shutdown& shutdown, int in_fd = 0, int out_fd = 1);

}  // namespace vkpick::service

#endif  // VKPICK_SERVICE_TRANSPORT_STDIO_TRANSPORT_H
