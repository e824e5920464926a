#version 460
// Brute-force nearest hit: one invocation per ray, testing the triangle range of this
// dispatch. The host splits the triangles into chunks (tri_begin..tri_end) and the rays
// into batches so that no loop runs past llvmpipe's 65,535-iteration limit and no
// submission runs for long; the best hit so far lives in the hit buffer between chunks.
#extension GL_GOOGLE_include_directive : require

#include "shared/types.h"
#include "shared/raytrace.h"

layout(local_size_x = WORKGROUP_SIZE) in;

layout(std140, set = 0, binding = BINDING_VIEW) uniform ViewBlock { View view; };
layout(std430, set = 0, binding = BINDING_TRIANGLES) readonly buffer Triangles { Triangle tris[]; };
layout(std430, set = 0, binding = BINDING_PIXELS) readonly buffer Pixels { uvec2 pixels[]; };
layout(std430, set = 0, binding = BINDING_RAYS) readonly buffer Rays { Ray rays[]; };
layout(std430, set = 0, binding = BINDING_HITS) buffer Hits { Hit hits[]; };
layout(push_constant) uniform Push { Dispatch pc; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.count) return;

  vec3 o;
  vec3 d;
  float depth_scale;
  float lo;
  float hi;
  if (pc.mode == MODE_RAYS) {
    o = rays[i].origin.xyz;
    d = rays[i].direction.xyz;
    depth_scale = 1.0;
    lo = rays[i].origin.w;
    hi = rays[i].direction.w;
  } else {
    uvec2 p;
    if (pc.mode == MODE_PIXELS) {
      p = pixels[i];
    } else {
      uint k = pc.first + i;
      p = uvec2(k % view.size.x, k / view.size.x);
    }
    pixel_ray(view, p.x, p.y, o, d, depth_scale);
    lo = view.depth.x;
    hi = view.depth.y;
  }

  Hit best;
  if (pc.init != 0u) {
    best.t = uintBitsToFloat(0x7f800000u);  // +inf
    best.prim = -1;
    best.a = 0.0;
    best.b = 0.0;
  } else {
    best = hits[i];
  }

  for (uint k = pc.tri_begin; k < pc.tri_end; ++k) {
    Triangle tri = tris[k - pc.tri_base];
    if (tri.v0.w == 0.0) continue;  // zero-area: never hit
    float t;
    float a;
    float b;
    if (intersect_triangle(o, d, tri.v0.xyz, tri.v1.xyz, tri.v2.xyz, t, a, b) &&
        in_range(t, depth_scale, lo, hi) && hit_closer(t, int(k), best.t, best.prim)) {
      best.t = t;
      best.prim = int(k);
      best.a = a;
      best.b = b;
    }
  }
  hits[i] = best;
}
