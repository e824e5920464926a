#include "scene/animation.h"

#include <algorithm>
#include <cmath>

#include "base/names.h"

namespace vkpick {

const char* name_of(Interpolation interpolation) {
  return name_in(kInterpolationNames, interpolation);
}

const char* name_of(AnimatedPath path) {
  return name_in(kAnimatedPathNames, path);
}

namespace {

glm::dvec4 normalized(const glm::dvec4& q) {
  return q / std::sqrt(glm::dot(q, q));
}

}  // namespace

glm::dvec4 slerp_shortest(const glm::dvec4& q0, const glm::dvec4& q1, double t) {
  const double d = glm::dot(q0, q1);
  // The quaternions q and -q are the same rotation: take the shorter arc.
  const double s = d < 0 ? -1.0 : 1.0;
  const double a = std::acos(std::min(1.0, std::abs(d)));
  const double sin_a = std::sin(a);
  // Coinciding keys: the arc is too short for the division; the chord is the arc.
  if (sin_a < 1e-9) return normalized((1 - t) * q0 + t * s * q1);
  return (std::sin(a * (1 - t)) / sin_a) * q0 + (s * std::sin(a * t) / sin_a) * q1;
}

glm::dvec4 sample(const AnimationSampler& sampler, AnimatedPath path, double tau) {
  const std::vector<double>& times = sampler.times;
  const bool cubic = sampler.interpolation == Interpolation::cubic_spline;
  // The value of key k (the middle of a CUBICSPLINE triple).
  auto value = [&](std::size_t k) { return sampler.values[cubic ? 3 * k + 1 : k]; };
  const std::size_t n = times.size();
  if (tau <= times.front()) return value(0);
  if (tau >= times.back()) return value(n - 1);
  // The last key at or before tau: t_k <= tau < t_{k+1}.
  const std::size_t k =
      static_cast<std::size_t>(std::upper_bound(times.begin(), times.end(), tau) - times.begin()) -
      1;
  const double td = times[k + 1] - times[k];
  const double t = (tau - times[k]) / td;
  switch (sampler.interpolation) {
    case Interpolation::step: return value(k);
    case Interpolation::linear:
      if (path == AnimatedPath::rotation) return slerp_shortest(value(k), value(k + 1), t);
      return (1 - t) * value(k) + t * value(k + 1);
    case Interpolation::cubic_spline: {
      const double t2 = t * t, t3 = t2 * t;
      const glm::dvec4 b_k = sampler.values[3 * k + 2];
      const glm::dvec4 a_k1 = sampler.values[3 * (k + 1)];
      const glm::dvec4 p = (2 * t3 - 3 * t2 + 1) * value(k) + td * (t3 - 2 * t2 + t) * b_k +
                           (-2 * t3 + 3 * t2) * value(k + 1) + td * (t3 - t2) * a_k1;
      return path == AnimatedPath::rotation ? normalized(p) : p;
    }
  }
  return value(k);
}

}  // namespace vkpick
