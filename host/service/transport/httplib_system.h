// cpp-httplib (Debian's libcpp-httplib-dev, 0.11) with its warnings kept out of our
// -Werror build: the header is included as a system header.
#ifndef VKPICK_SERVICE_TRANSPORT_HTTPLIB_SYSTEM_H
#define VKPICK_SERVICE_TRANSPORT_HTTPLIB_SYSTEM_H

#pragma GCC system_header
#include <httplib.h>

#endif  // VKPICK_SERVICE_TRANSPORT_HTTPLIB_SYSTEM_H
