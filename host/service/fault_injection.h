// Device failures on demand, for tests of the service's failure paths: lavapipe does not
// lose its device or run out of memory when asked. VKPICK_FAULT=KIND@N makes the N-th
// dispatch (counting from 1) fail with KIND:
//   device_lost@N           that dispatch and every later one fail with VKP_DEVICE_LOST
//   out_of_device_memory@N  that dispatch fails with VKP_OUT_OF_DEVICE_MEMORY
//   slow@MS                 every dispatch first sleeps MS milliseconds (a busy device)
// Unset (the normal case), the caster is used as it is.
#ifndef VKPICK_SERVICE_FAULT_INJECTION_H
#define VKPICK_SERVICE_FAULT_INJECTION_H

#include <memory>
#include <string>

#include "core/caster.h"

namespace vkpick::service {

// Wraps the caster when `spec` (VKPICK_FAULT's value) is non-empty; InputError when the
// spec is malformed.
std::unique_ptr<Caster> with_faults(std::unique_ptr<Caster> caster, const std::string& spec);

}  // namespace vkpick::service

#endif  // VKPICK_SERVICE_FAULT_INJECTION_H
