// What the pick shader (pick_bvh.comp) takes from here beyond shared/raytrace.h: the ray
// of an invocation, the miss record, keeping the nearer of two hits, and the brute-force
// loop over a triangle range. GLSL only (the host has its own loops).
//
// The including shader declares, before the #include: the View uniform `view`, the Ray
// buffer `rays[]`, the Hit buffer `hits[]`, the push constants `pc` with `mode` (MODE_*),
// `query` (QUERY_*) and `slots` fields, and the answer's state below (best, list_base,
// list_n, cull_t, spent); and it defines load_triangle (declared below) for its triangle
// storage.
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

// What the invocation answers so far (the including shader declares them):
//   QUERY_NEAREST and QUERY_ANY: the nearest accepted hit in `best`;
//   QUERY_HITS: the first `list_n` accepted hits in (t, prim) order, in the hit buffer's
//   slots hits[list_base .. list_base + list_n), at most pc.slots of them.
// `cull_t` is the t past which no triangle can change the answer: best.t, or the last
// slot's t once all pc.slots are full (+inf before). `spent` counts the loop iterations the
// list's insertions took, against llvmpipe's total (BVH_MAX_ITERATIONS in bvh.h).

// Inserts an accepted hit into the sorted list (QUERY_HITS): a hit no closer than the
// last of a full list is dropped; otherwise the farther ones move down one slot and the
// last falls off.
void insert_hit(float t, int prim, float a, float b) {
  uint n = list_n;
  if (n == pc.slots) {
    Hit last = hits[list_base + n - 1u];
    if (!hit_closer(t, prim, last.t, last.prim)) return;
    --n;  // the last one falls off
  }
  uint pos = n;
  while (pos > 0u) {
    Hit h = hits[list_base + pos - 1u];
    if (!hit_closer(t, prim, h.t, h.prim)) break;
    hits[list_base + pos] = h;
    --pos;
  }
  spent += n - pos + 1u;
  Hit h;
  h.t = t;
  h.prim = prim;
  h.a = a;
  h.b = b;
  hits[list_base + pos] = h;
  list_n = n + 1u;
  if (list_n == pc.slots) cull_t = hits[list_base + list_n - 1u].t;
}

// Whether triangle k (load_triangle) is hit in range, and where.
bool accepted(uint k, vec3 o, vec3 d, float depth_scale, float lo, float hi, out float t,
              out int prim, out float a, out float b) {
  vec3 p0;
  vec3 p1;
  vec3 p2;
  if (!load_triangle(k, p0, p1, p2, prim)) return false;
  return intersect_triangle(o, d, p0, p1, p2, t, a, b) && in_range(t, depth_scale, lo, hi);
}

// QUERY_NEAREST and QUERY_ANY: keeps triangle k in best when it is accepted and nearer
// (hit_closer).
void test_triangle(uint k, vec3 o, vec3 d, float depth_scale, float lo, float hi) {
  float t;
  int prim;
  float a;
  float b;
  if (accepted(k, o, d, depth_scale, lo, hi, t, prim, a, b) &&
      hit_closer(t, prim, best.t, best.prim)) {
    best.t = t;
    best.prim = prim;
    best.a = a;
    best.b = b;
    cull_t = t;
  }
}

// QUERY_HITS: inserts triangle k into the list when it is accepted.
void list_triangle(uint k, vec3 o, vec3 d, float depth_scale, float lo, float hi) {
  float t;
  int prim;
  float a;
  float b;
  if (accepted(k, o, d, depth_scale, lo, hi, t, prim, a, b)) insert_hit(t, prim, a, b);
}

// Whether the answer is complete before every triangle was seen: QUERY_ANY once one is
// accepted.
bool answered() {
  return pc.query == QUERY_ANY && best.prim >= 0;
}

// Brute force over triangles begin .. end-1. The host keeps each range short enough for
// llvmpipe's loop-iteration limit; the answer so far lives in the hit buffer between
// ranges.
void brute_range(uint begin, uint end, vec3 o, vec3 d, float depth_scale, float lo, float hi) {
  if (pc.query == QUERY_HITS) {
    for (uint k = begin; k < end; ++k) list_triangle(k, o, d, depth_scale, lo, hi);
  } else {
    for (uint k = begin; k < end && !answered(); ++k) test_triangle(k, o, d, depth_scale, lo, hi);
  }
}

#endif  // VKPICK_SHARED_CAST_GLSL
