// glTF 2.0 animation samplers, evaluated in double precision (the glTF 2.0 specification,
// section 3.11 "Animations" and Appendix C "Interpolation"). A sampler holds key times
// t_0 < t_1 < ... < t_{n-1} (seconds) and per key one value (STEP, LINEAR) or three
// (CUBICSPLINE: in-tangent a_k, value v_k, out-tangent b_k). At time tau:
//   tau <= t_0: v_0; tau >= t_{n-1}: v_{n-1} (held, also for CUBICSPLINE);
//   else the k with t_k <= tau < t_{k+1}, t_d = t_{k+1} - t_k, t = (tau - t_k) / t_d, and
//   STEP         v_k
//   LINEAR       (1 - t) v_k + t v_{k+1} for translation and scale; for rotation the
//                spherical interpolation of the unit quaternions v_k, v_{k+1} along the
//                shorter arc: d = dot(v_k, v_{k+1}), a = acos(|d|), s = sign(d),
//                (sin(a (1 - t)) v_k + s sin(a t) v_{k+1}) / sin(a), the normalized
//                lerp of v_k and s v_{k+1} when sin(a) is below 1e-9 (the keys coincide)
//   CUBICSPLINE  (2t^3 - 3t^2 + 1) v_k + t_d (t^3 - 2t^2 + t) b_k + (-2t^3 + 3t^2) v_{k+1}
//                + t_d (t^3 - t^2) a_{k+1}; rotations normalized afterwards.
// Values are vec4: translation and scale in xyz (w = 0), rotation as glTF writes it,
// (x, y, z, w).
#ifndef VKPICK_HOST_SCENE_ANIMATION_H
#define VKPICK_HOST_SCENE_ANIMATION_H

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

namespace vkpick {

enum class Interpolation { step, linear, cubic_spline };
enum class AnimatedPath { translation, rotation, scale };

// The glTF names, for name_in and value_in (base/names.h).
inline constexpr std::pair<const char*, Interpolation> kInterpolationNames[] = {
    {"STEP", Interpolation::step},
    {"LINEAR", Interpolation::linear},
    {"CUBICSPLINE", Interpolation::cubic_spline}};
inline constexpr std::pair<const char*, AnimatedPath> kAnimatedPathNames[] = {
    {"translation", AnimatedPath::translation},
    {"rotation", AnimatedPath::rotation},
    {"scale", AnimatedPath::scale}};

const char* name_of(Interpolation interpolation);
const char* name_of(AnimatedPath path);

struct AnimationSampler {
  Interpolation interpolation = Interpolation::linear;
  std::vector<double> times;       // strictly increasing, finite, at least one
  std::vector<glm::dvec4> values;  // times.size() values, or 3 per key for CUBICSPLINE (a, v, b)
};

struct AnimationChannel {
  std::size_t node;  // the glTF node index
  AnimatedPath path;
  std::size_t sampler;  // into Animation::samplers
};

struct Animation {
  std::string name;  // as in the file (may be empty)
  std::vector<AnimationSampler> samplers;
  std::vector<AnimationChannel> channels;
  double duration = 0;  // the latest key time of its channels' samplers (0 with no channels)
};

// The sampler's value at tau (see above). tau must be finite.
glm::dvec4 sample(const AnimationSampler& sampler, AnimatedPath path, double tau);

// The spherical interpolation above of quaternions (x, y, z, w), t in [0, 1].
glm::dvec4 slerp_shortest(const glm::dvec4& q0, const glm::dvec4& q1, double t);

}  // namespace vkpick

#endif  // VKPICK_HOST_SCENE_ANIMATION_H
