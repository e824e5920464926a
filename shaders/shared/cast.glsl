// What the pick shader (pick_bvh.comp) takes from here beyond shared/raytrace.h: the ray
// of an invocation, the miss record, keeping the nearer of two hits, and the brute-force
// loop over a triangle range. GLSL only (the host has its own loops).
//
// The including shader declares, before the #include: the View uniform `view`, the Ray
// buffer `rays[]` and the push constants `pc` with a `mode` field (MODE_*); and it
// defines load_triangle (declared below) for its triangle storage.
#ifndef VKPICK_SHARED_CAST_GLSL
#define VKPICK_SHARED_CAST_GLSL

// Triangle k of the bound triangles: its vertices and the prim it reports. Returns false
// for a triangle that can never be hit (it is skipped).
bool load_triangle(uint k, out vec3 p0, out vec3 p1, out vec3 p2, out int prim);

// The ray of invocation i (pixel p unless pc.mode is MODE_RAYS) and the interval a hit may
// lie in: lo <= t * depth_scale <= hi (see in_range).
void cast_ray(uint i, uvec2 p, out vec3 o, out vec3 d, out float depth_scale, out float lo,
              out float hi) {
  if (pc.mode == MODE_RAYS) {
    o = rays[i].origin.xyz;
    d = rays[i].direction.xyz;
    depth_scale = 1.0;
    lo = rays[i].origin.w;
    hi = rays[i].direction.w;
  } else {
    pixel_ray(view, p.x, p.y, o, d, depth_scale);
    lo = view.depth.x;
    hi = view.depth.y;
  }
}

// The record of a miss: t = +inf, prim = -1, a = b = 0.
Hit miss_hit() {
  Hit h;
  h.t = uintBitsToFloat(0x7f800000u);  // +inf
  h.prim = -1;
  h.a = 0.0;
  h.b = 0.0;
  return h;
}

// Tests triangle k (load_triangle) and keeps it in best when it is hit in range and
// nearer (hit_closer).
void test_triangle(uint k, vec3 o, vec3 d, float depth_scale, float lo, float hi,
                   inout Hit best) {
  vec3 p0;
  vec3 p1;
  vec3 p2;
  int prim;
  if (!load_triangle(k, p0, p1, p2, prim)) return;
  float t;
  float a;
  float b;
  if (intersect_triangle(o, d, p0, p1, p2, t, a, b) && in_range(t, depth_scale, lo, hi) &&
      hit_closer(t, prim, best.t, best.prim)) {
    best.t = t;
    best.prim = prim;
    best.a = a;
    best.b = b;
  }
}

// Brute force over triangles begin .. end-1. The host keeps each range short enough for
// llvmpipe's loop-iteration limit; the best hit so far lives in the hit buffer between
// ranges.
void brute_range(uint begin, uint end, vec3 o, vec3 d, float depth_scale, float lo, float hi,
                 inout Hit best) {
  for (uint k = begin; k < end; ++k) test_triangle(k, o, d, depth_scale, lo, hi, best);
}

#endif  // VKPICK_SHARED_CAST_GLSL
