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

#include "shared/cast.glsl"

// Triangle k of the scene, at k - tri_base in the bound window; zero-area ones are never
// hit.
bool load_triangle(uint k, out vec3 p0, out vec3 p1, out vec3 p2, out int prim) {
  Triangle tri = tris[k - pc.tri_base];
  p0 = tri.v0.xyz;
  p1 = tri.v1.xyz;
  p2 = tri.v2.xyz;
  prim = int(k);
  return tri.v0.w != 0.0;
}

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.count) return;

  uvec2 p = uvec2(0u);
  if (pc.mode == MODE_PIXELS) {
    p = pixels[i];
  } else if (pc.mode == MODE_FRAME) {
    uint k = pc.first + i;
    p = uvec2(k % view.size.x, k / view.size.x);
  }
  vec3 o;
  vec3 d;
  float depth_scale;
  float lo;
  float hi;
  cast_ray(i, p, o, d, depth_scale, lo, hi);

  // (if/else, not ?:, which glslang turns into a store of mismatched struct types.)
  Hit best;
  if (pc.init != 0u) {
    best = miss_hit();
  } else {
    best = hits[i];
  }
  brute_range(pc.tri_begin, pc.tri_end, o, d, depth_scale, lo, hi, best);
  hits[i] = best;
}
