// Arbitrary rays as users give them (the service's cast op, `vkpick cast`'s NPY files),
// checked and turned into the gpu::Ray the backends cast.
//
// A ray is o + t d with t in units of |d| (d need not be unit, as in Open3D and Embree);
// a hit counts for tmin <= t <= tmax and t > 0. tmin defaults to 0 and tmax to +inf.
#ifndef VKPICK_HOST_RAY_INPUT_H
#define VKPICK_HOST_RAY_INPUT_H

#include <cstddef>
#include <limits>

#include <glm/glm.hpp>

#include "shared/types.h"

namespace vkpick {

inline constexpr float kDefaultTmin = 0.0f;
inline constexpr float kDefaultTmax = std::numeric_limits<float>::infinity();

// Throws InputError naming ray `index` when the origin or direction is not finite (NaN
// or infinite), the direction is zero, tmin or tmax is NaN, or tmin > tmax.
gpu::Ray make_ray(glm::vec3 origin, glm::vec3 direction, float tmin, float tmax,
                  std::size_t index);

}  // namespace vkpick

#endif  // VKPICK_HOST_RAY_INPUT_H
