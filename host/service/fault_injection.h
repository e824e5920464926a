// Device failures on demand, for tests of the service's failure paths: lavapipe does not
// lose its device or run out of memory when asked. VKPICK_FAULT=KIND@N makes the N-th
// dispatch (counting from 1, over the whole run: a caster made again after a lost device
// goes on counting) fail with KIND:
//   device_lost@N           that dispatch and every later one fail with VKP_DEVICE_LOST, on
//                           every device made again too: recovery never works
//   device_lost_once@N      only that dispatch fails with VKP_DEVICE_LOST: recovery works
//   out_of_device_memory@N  that dispatch fails with VKP_OUT_OF_DEVICE_MEMORY
//   slow@MS                 every dispatch first sleeps MS milliseconds (a busy device)
// Unset (the normal case), the caster is used as it is.
#ifndef VKPICK_SERVICE_FAULT_INJECTION_H
#define VKPICK_SERVICE_FAULT_INJECTION_H

#include <memory>
#include <string>

#include "cast/caster.h"

namespace vkpick::service {

// The parsed spec and the dispatch count, shared by every caster of a run.
struct FaultPlan;

// Null when `spec` (VKPICK_FAULT's value) is empty; InputError when it is malformed.
std::shared_ptr<FaultPlan> parse_faults(const std::string& spec);

// Wraps the caster when `plan` is not null.
std::unique_ptr<Caster> with_faults(std::unique_ptr<Caster> caster,
                                    std::shared_ptr<FaultPlan> plan);

}  // namespace vkpick::service

#endif  // VKPICK_SERVICE_FAULT_INJECTION_H
