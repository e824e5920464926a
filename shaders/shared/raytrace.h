// Ray generation and the ray-triangle test, written once for the GLSL shader and the C++
// CPU reference (GLM mirrors GLSL, so the same source compiles as both). Every step is
// `precise` (no FMA contraction) so both sides round alike; see docs/conventions.md.
#ifndef VKPICK_SHARED_RAYTRACE_H
#define VKPICK_SHARED_RAYTRACE_H

#include "types.h"

#ifdef __cplusplus
namespace vkpick::gpu {
using glm::abs;
using glm::dot;
using glm::sqrt;
#endif

// The ray through the centre of pixel (xp, yp); (0, 0) is the top-left pixel.
//   xn = l + (r - l)(xp + 0.5)/w,  yn = t - (t - b)(yp + 0.5)/h,
//   d = normalize(xn x + yn y - n z).
// depth_scale = dot(d, -z) turns the ray parameter into eye depth: the hit is visible
// when n <= t * depth_scale <= f.
VKP_FN void pixel_ray(View v, uint xp, uint yp, VKP_OUT(vec3) origin, VKP_OUT(vec3) dir,
               VKP_OUT(float) depth_scale) {
  precise float w = float(v.size.x);
  precise float h = float(v.size.y);
  precise float xn = v.frustum.x + (v.frustum.y - v.frustum.x) * ((float(xp) + 0.5f) / w);
  precise float yn = v.frustum.w - (v.frustum.w - v.frustum.z) * ((float(yp) + 0.5f) / h);
  precise vec3 d = xn * vec3(v.x) + yn * vec3(v.y) - v.depth.x * vec3(v.z);
  // An explicit sqrt and divide rather than normalize(): GLSL lets normalize() use an
  // approximate inverse square root, and the CPU reference must see the same ray.
  precise float len = sqrt(dot(d, d));
  dir = d / len;
  depth_scale = -dot(dir, vec3(v.z));
  origin = vec3(v.eye);
}

// Index of the largest component of a non-negative vector.
VKP_FN int max_dimension(vec3 a) {
  return (a.x > a.y) ? ((a.x > a.z) ? 0 : 2) : ((a.y > a.z) ? 1 : 2);
}

VKP_FN vec3 permute(vec3 a, int kx, int ky, int kz) { return vec3(a[kx], a[ky], a[kz]); }

// Watertight ray-triangle intersection (Woop, Benthin, Wald 2013, "Watertight Ray/Triangle
// Intersection", JCGT 2(1); the form of pbrt-v4's IntersectTriangle). Rays through a
// shared edge or vertex hit at least one of the triangles that share it, because the
// edge functions of a shared edge are computed from the same operands in both triangles
// and differ only in sign. Edge values of exactly zero count as inside, so hits on edges
// and vertices are reported (the tie rule then picks the lowest triangle index).
// Returns true with t > 0 and barycentrics (a, b) of p - v0 = a (v1 - v0) + b (v2 - v0).
VKP_FN bool intersect_triangle(vec3 o, vec3 d, vec3 p0, vec3 p1, vec3 p2, VKP_OUT(float) t_out,
                        VKP_OUT(float) a_out, VKP_OUT(float) b_out) {
  // Translate the vertices so the ray starts at the origin.
  precise vec3 q0 = p0 - o;
  precise vec3 q1 = p1 - o;
  precise vec3 q2 = p2 - o;
  // Permute so the dominant axis of the direction is z (no division by a tiny d.z).
  int kz = max_dimension(abs(d));
  int kx = kz + 1;
  if (kx == 3) kx = 0;
  int ky = kx + 1;
  if (ky == 3) ky = 0;
  precise vec3 dp = permute(d, kx, ky, kz);
  q0 = permute(q0, kx, ky, kz);
  q1 = permute(q1, kx, ky, kz);
  q2 = permute(q2, kx, ky, kz);
  // Shear so the ray runs along +z; only x and y are needed for the edge tests.
  precise float sx = -dp.x / dp.z;
  precise float sy = -dp.y / dp.z;
  precise float sz = 1.0f / dp.z;
  precise float x0 = q0.x + sx * q0.z;
  precise float y0 = q0.y + sy * q0.z;
  precise float x1 = q1.x + sx * q1.z;
  precise float y1 = q1.y + sy * q1.z;
  precise float x2 = q2.x + sx * q2.z;
  precise float y2 = q2.y + sy * q2.z;
  // Edge functions: twice the signed areas of the sub-triangles seen from the ray.
  precise float e0 = x1 * y2 - y1 * x2;
  precise float e1 = x2 * y0 - y2 * x0;
  precise float e2 = x0 * y1 - y0 * x1;
  // An edge function that rounds to zero is recomputed in double precision (Woop et al.,
  // section 4; pbrt-v4): a product of two floats is exact in double, so only the
  // difference rounds, and the sign is the true sign of the sheared float vertices'. In
  // float, a sliver seen edge-on can round two edge functions to zero for a ray nowhere
  // near it, which the sign test below would take for a hit on a vertex.
  if (e0 == 0.0f || e1 == 0.0f || e2 == 0.0f) {
    precise double d0 = double(x1) * double(y2) - double(y1) * double(x2);
    precise double d1 = double(x2) * double(y0) - double(y2) * double(x0);
    precise double d2 = double(x0) * double(y1) - double(y0) * double(x1);
    if ((d0 < 0.0 || d1 < 0.0 || d2 < 0.0) && (d0 > 0.0 || d1 > 0.0 || d2 > 0.0)) return false;
    e0 = float(d0);
    e1 = float(d1);
    e2 = float(d2);
  }
  // The ray misses when the signs are mixed; zero is on an edge and counts as inside.
  if ((e0 < 0.0f || e1 < 0.0f || e2 < 0.0f) && (e0 > 0.0f || e1 > 0.0f || e2 > 0.0f))
    return false;
  precise float det = e0 + e1 + e2;
  // det == 0: the ray lies in the triangle's plane (or the triangle has no area).
  if (det == 0.0f) return false;
  // Scaled hit distance; compare its sign with det's before dividing, so t > 0 strictly.
  precise float z0 = sz * q0.z;
  precise float z1 = sz * q1.z;
  precise float z2 = sz * q2.z;
  precise float t_scaled = e0 * z0 + e1 * z1 + e2 * z2;
  if (det < 0.0f && t_scaled >= 0.0f) return false;
  if (det > 0.0f && t_scaled <= 0.0f) return false;
  precise float inv_det = 1.0f / det;
  t_out = t_scaled * inv_det;
  // Barycentric weight e1 belongs to p1 and e2 to p2: p = e0 p0 + e1 p1 + e2 p2 (/det).
  a_out = e1 * inv_det;
  b_out = e2 * inv_det;
  return t_out > 0.0f;
}

// The nearest-hit order: smaller t wins, and on equal t the lower triangle index, so the
// answer does not depend on the order triangles are visited in.
VKP_FN bool hit_closer(float t, int prim, float best_t, int best_prim) {
  return t < best_t || (t == best_t && prim < best_prim);
}

// Whether a hit at ray parameter t lies in the ray's accepted interval: for pixel rays
// depth_scale = dot(d, -z) and [lo, hi] = [n, f] (eye depth); for arbitrary rays
// depth_scale = 1 and [lo, hi] = [tmin, tmax].
VKP_FN bool in_range(float t, float depth_scale, float lo, float hi) {
  precise float depth = t * depth_scale;
  return depth >= lo && depth <= hi;
}

#ifdef __cplusplus
}  // namespace vkpick::gpu
#endif

#endif  // VKPICK_SHARED_RAYTRACE_H
