// The two-level traversal of pick_bvh.comp's INSTANCED variant: a top-level BVH over the
// instances' world boxes (binding BVH_BINDING_TOP), and in each instance reached, the
// bottom-level BVH of its mesh walked with the ray in the instance's local space. Format,
// margin and its derivation: shared/bvh.h ("Two-level BVH") and docs/architecture.md.
//
// Exactness: a triangle is tested by the flat path's unchanged test (intersect_triangle,
// in_range, hit_closer through cast.glsl) with the WORLD ray on WORLD vertices, computed
// here in double in the host's operation order and rounded once to float, so a hit is
// bit for bit the one brute force finds on the flattened soup. The local ray only decides
// which boxes are entered, and their margin is grown so that it never skips a triangle the
// world test would accept.
//
// Included by pick_bvh.comp after its bindings and state; defines load_triangle.

// The instance being walked (load_instance): its matrix, its inverse and its numbering.
double inst_m[12];
double inst_inv[12];
uint inst_node_base;
uint inst_tri_base;
int inst_first;
uint inst_tri_count;
vec4 inst_margin;  // E_l, c0, c1, E_i (bvh.h)
// Loop iterations of both levels so far (against pc.max_iterations, llvmpipe's limit).
uint steps;

double texel_double(uvec2 halves) { return packDouble2x32(halves); }

void load_instance(uint k) {
  int b = int(k * INST_TEXELS);
  // Unrolled: a loop would count against llvmpipe's iteration limit.
  uvec4 m0 = texelFetch(instances, b);
  uvec4 m1 = texelFetch(instances, b + 1);
  uvec4 m2 = texelFetch(instances, b + 2);
  uvec4 m3 = texelFetch(instances, b + 3);
  uvec4 m4 = texelFetch(instances, b + 4);
  uvec4 m5 = texelFetch(instances, b + 5);
  inst_m[0] = texel_double(m0.xy);
  inst_m[1] = texel_double(m0.zw);
  inst_m[2] = texel_double(m1.xy);
  inst_m[3] = texel_double(m1.zw);
  inst_m[4] = texel_double(m2.xy);
  inst_m[5] = texel_double(m2.zw);
  inst_m[6] = texel_double(m3.xy);
  inst_m[7] = texel_double(m3.zw);
  inst_m[8] = texel_double(m4.xy);
  inst_m[9] = texel_double(m4.zw);
  inst_m[10] = texel_double(m5.xy);
  inst_m[11] = texel_double(m5.zw);
  uvec4 n0 = texelFetch(instances, b + 6);
  uvec4 n1 = texelFetch(instances, b + 7);
  uvec4 n2 = texelFetch(instances, b + 8);
  uvec4 n3 = texelFetch(instances, b + 9);
  uvec4 n4 = texelFetch(instances, b + 10);
  uvec4 n5 = texelFetch(instances, b + 11);
  inst_inv[0] = texel_double(n0.xy);
  inst_inv[1] = texel_double(n0.zw);
  inst_inv[2] = texel_double(n1.xy);
  inst_inv[3] = texel_double(n1.zw);
  inst_inv[4] = texel_double(n2.xy);
  inst_inv[5] = texel_double(n2.zw);
  inst_inv[6] = texel_double(n3.xy);
  inst_inv[7] = texel_double(n3.zw);
  inst_inv[8] = texel_double(n4.xy);
  inst_inv[9] = texel_double(n4.zw);
  inst_inv[10] = texel_double(n5.xy);
  inst_inv[11] = texel_double(n5.zw);
  uvec4 meta = texelFetch(instances, b + 12);
  inst_node_base = meta.x;
  inst_tri_base = meta.y;
  inst_first = int(meta.z);
  inst_tri_count = meta.w;
  inst_margin = uintBitsToFloat(texelFetch(instances, b + 13));
}

// Row r of the instance's world transform of local vertex v: the host's glTF reader's
// dmat4 * dvec4(v, 1) order, (m0 x + m1 y) + (m2 z + m3), in double without contraction,
// rounded once to float.
float world_row(uint r, vec3 v) {
  precise double x = double(v.x);
  precise double y = double(v.y);
  precise double z = double(v.z);
  precise double w = (inst_m[4u * r] * x + inst_m[4u * r + 1u] * y) +
                     (inst_m[4u * r + 2u] * z + inst_m[4u * r + 3u]);
  return float(w);
}

vec3 to_world(vec3 v) { return vec3(world_row(0u, v), world_row(1u, v), world_row(2u, v)); }

// Triangle j of the bound triangle buffer (a mesh's leaf order, tri_base = 0) as the
// current instance's world triangle; it reports first_triangle + its index in the mesh.
// False for a world triangle without area: the host's rule (host/core/mesh.cpp,
// to_gpu_triangles: glm::cross(p1 - p0, p2 - p0) exactly zero in float) on the world
// vertices, which the mesh's local zero-area flag does not decide.
bool load_triangle(uint j, out vec3 p0, out vec3 p1, out vec3 p2, out int prim) {
  uint base = (j - pc.tri_base) * BVH_TRI_TEXELS;
  uvec4 t0 = texelFetch(tris, int(base));
  uvec4 t1 = texelFetch(tris, int(base + 1u));
  uvec4 t2 = texelFetch(tris, int(base + 2u));
  p0 = to_world(uintBitsToFloat(t0.xyz));
  p1 = to_world(uintBitsToFloat(t1.xyz));
  p2 = to_world(uintBitsToFloat(t2.xyz));
  prim = inst_first + int(t0.w);
  precise vec3 e1 = p1 - p0;
  precise vec3 e2 = p2 - p0;
  precise float cx = e1.y * e2.z - e2.y * e1.z;
  precise float cy = e1.z * e2.x - e2.z * e1.x;
  precise float cz = e1.x * e2.y - e2.x * e1.y;
  return cx != 0.0 || cy != 0.0 || cz != 0.0;
}

// Compare-and-swap of two (distance, child) pairs, nearer first.
void sort2(inout float ta, inout uint ca, inout float tb, inout uint cb) {
  if (tb < ta) {
    float t = ta;
    ta = tb;
    tb = t;
    uint c = ca;
    ca = cb;
    cb = c;
  }
}

// The children of node `base` (its first texel) of `tree` whose boxes, grown by delta
// times their amplification, the ray (inv, ainv = |inv|, oi = o * inv, near-plane texels
// nx, ny, nz) enters within [t_lo, limit]: their entry distances and references, nearest
// first (BVH_EMPTY and +inf for the others). Both levels of the instanced walk use it.
void enter_children(utextureBuffer tree, int base, float delta, vec3 inv, vec3 ainv, vec3 oi, uint nx,
                    uint ny, uint nz, float t_lo, float limit, out float t0, out float t1, out float t2,
                    out float t3, out uint c0, out uint c1, out uint c2, out uint c3) {
  vec4 g = delta * uintBitsToFloat(texelFetch(tree, base + 7));
  vec4 t_near_x = uintBitsToFloat(texelFetch(tree, base + int(nx))) * inv.x - (oi.x + g * ainv.x);
  vec4 t_far_x = uintBitsToFloat(texelFetch(tree, base + int(nx ^ 1u))) * inv.x - (oi.x - g * ainv.x);
  vec4 t_near_y = uintBitsToFloat(texelFetch(tree, base + int(ny))) * inv.y - (oi.y + g * ainv.y);
  vec4 t_far_y = uintBitsToFloat(texelFetch(tree, base + int(ny ^ 1u))) * inv.y - (oi.y - g * ainv.y);
  vec4 t_near_z = uintBitsToFloat(texelFetch(tree, base + int(nz))) * inv.z - (oi.z + g * ainv.z);
  vec4 t_far_z = uintBitsToFloat(texelFetch(tree, base + int(nz ^ 1u))) * inv.z - (oi.z - g * ainv.z);
  vec4 t_enter = max(max(t_near_x, t_near_y), max(t_near_z, vec4(t_lo)));
  vec4 t_exit = min(min(t_far_x, t_far_y), min(t_far_z, vec4(limit)));
  bvec4 hit = lessThanEqual(t_enter, t_exit);
  uvec4 child = texelFetch(tree, base + 6);
  const float INF = uintBitsToFloat(0x7f800000u);
  t0 = hit.x ? t_enter.x : INF;
  t1 = hit.y ? t_enter.y : INF;
  t2 = hit.z ? t_enter.z : INF;
  t3 = hit.w ? t_enter.w : INF;
  c0 = hit.x ? child.x : BVH_EMPTY;
  c1 = hit.y ? child.y : BVH_EMPTY;
  c2 = hit.z ? child.z : BVH_EMPTY;
  c3 = hit.w ? child.w : BVH_EMPTY;
  sort2(t0, c0, t1, c1);
  sort2(t2, c2, t3, c3);
  sort2(t0, c0, t2, c2);
  sort2(t1, c1, t3, c3);
  sort2(t1, c1, t2, c2);
}

// The slab test's reciprocal direction, as the flat traversal makes it: components of
// (nearly) zero become a tiny one of the same sign.
vec3 safe_inverse(vec3 d) {
  float dmax = max(abs(d.x), max(abs(d.y), abs(d.z)));
  float dmin = dmax * 9.094947e-13;  // 2^-40
  vec3 dd = vec3(abs(d.x) < dmin ? (d.x < 0.0 ? -dmin : dmin) : d.x,
                 abs(d.y) < dmin ? (d.y < 0.0 ? -dmin : dmin) : d.y,
                 abs(d.z) < dmin ? (d.z < 0.0 ? -dmin : dmin) : d.z);
  return 1.0 / dd;
}

// The bottom level of instance slot k for the world ray (o, d). t_lo, t_hi: the widened
// accepted interval (the ray parameter is the world ray's: the local ray is its image,
// not normalised). Returns false when it ran out of iterations.
bool traverse_instance(uint k, vec3 o, vec3 d, float depth_scale, float lo, float hi, float t_lo,
                       float t_hi) {
  load_instance(k);
  // The local ray, in double, rounded once.
  precise double ox = double(o.x);
  precise double oy = double(o.y);
  precise double oz = double(o.z);
  precise double dx = double(d.x);
  precise double dy = double(d.y);
  precise double dz = double(d.z);
  precise double lox = (inst_inv[0] * ox + inst_inv[1] * oy) + (inst_inv[2] * oz + inst_inv[3]);
  precise double loy = (inst_inv[4] * ox + inst_inv[5] * oy) + (inst_inv[6] * oz + inst_inv[7]);
  precise double loz = (inst_inv[8] * ox + inst_inv[9] * oy) + (inst_inv[10] * oz + inst_inv[11]);
  precise double ldx = (inst_inv[0] * dx + inst_inv[1] * dy) + inst_inv[2] * dz;
  precise double ldy = (inst_inv[4] * dx + inst_inv[5] * dy) + inst_inv[6] * dz;
  precise double ldz = (inst_inv[8] * dx + inst_inv[9] * dy) + inst_inv[10] * dz;
  vec3 lo3 = vec3(float(lox), float(loy), float(loz));
  vec3 ld3 = vec3(float(ldx), float(ldy), float(ldz));
  vec3 inv = safe_inverse(ld3);
  vec3 ainv = abs(inv);
  float local_extent = max(inst_margin.x, max(abs(lo3.x), max(abs(lo3.y), abs(lo3.z))));
  float world_extent = max(inst_margin.w, max(abs(o.x), max(abs(o.y), abs(o.z))));
  // D of bvh.h: the flat rule in local space, the world test's reach mapped into local
  // space, the world vertices' rounding (c0 = +inf: an exhaustive instance).
  float delta = max(local_extent, 7.888609e-31) * BVH_MARGIN + inst_margin.z * world_extent +
                inst_margin.y;
  float reach = local_extent * max(ainv.x, max(ainv.y, ainv.z));
  if (!(reach < 1.2676506e30)) return false;  // 2^100: as the flat traversal
  vec3 oi = lo3 * inv;
  uint nx = ld3.x >= 0.0 ? 0u : 1u;
  uint ny = ld3.y >= 0.0 ? 2u : 3u;
  uint nz = ld3.z >= 0.0 ? 4u : 5u;
  // safe_inverse keeps the sign of a zero component's replacement: +dmin for +0 and -0
  // alike in the flat traversal's rule (d < 0 is false for -0), so the near plane agrees.

  uint stack_node[BVH_STACK_SIZE];
  float stack_t[BVH_STACK_SIZE];
  uint sp = 0u;
  uint cur = 0u;  // the mesh's root, an internal node
  float cur_t = 0.0;
  uint reserve = pc.query == QUERY_HITS ? pc.slots : 0u;
  for (; steps + spent + reserve < pc.max_iterations; ++steps) {
    if (cur == BVH_EMPTY) {
      if (sp == 0u) return true;
      --sp;
      cur = stack_node[sp];
      cur_t = stack_t[sp];
    }
    float limit = min(cull_t, t_hi);
    if (cur_t > limit) {
      cur = BVH_EMPTY;
      continue;
    }
    if ((cur & BVH_LEAF_BIT) != 0u) {
      uint first = (cur & BVH_LEAF_FIRST_MASK) + inst_tri_base;
      uint count = ((cur & ~BVH_LEAF_BIT) >> BVH_LEAF_COUNT_SHIFT) + 1u;
      if (pc.query == QUERY_HITS) {
        for (uint j = 0u; j < count; ++j) list_triangle(first + j, o, d, depth_scale, lo, hi);
        spent += count;
      } else {
        test_triangle(first, o, d, depth_scale, lo, hi);
        if (count > 1u) test_triangle(first + 1u, o, d, depth_scale, lo, hi);
        if (count > 2u) test_triangle(first + 2u, o, d, depth_scale, lo, hi);
        if (count > 3u) test_triangle(first + 3u, o, d, depth_scale, lo, hi);
        if (answered()) return true;
      }
      cur = BVH_EMPTY;
      continue;
    }
    int base = int((cur + inst_node_base) * BVH_NODE_TEXELS);
    float t0, t1, t2, t3;
    uint c0, c1, c2, c3;
    enter_children(nodes, base, delta, inv, ainv, oi, nx, ny, nz, t_lo, limit, t0, t1, t2, t3, c0, c1, c2,
                   c3);
    if (c3 != BVH_EMPTY) {
      stack_node[sp] = c3;
      stack_t[sp] = t3;
      ++sp;
    }
    if (c2 != BVH_EMPTY) {
      stack_node[sp] = c2;
      stack_t[sp] = t2;
      ++sp;
    }
    if (c1 != BVH_EMPTY) {
      stack_node[sp] = c1;
      stack_t[sp] = t1;
      ++sp;
    }
    cur = c0;
    cur_t = t0;
  }
  return cur == BVH_EMPTY && sp == 0u;
}

// The top level: the flat traversal's walk (scene box first, nearest first, the same
// margin rule in world space, each instance's amplification bounding its world
// triangles'), entering an instance at each leaf. Returns false when it ran out of
// iterations (the ray must be cast again).
bool traverse(vec3 o, vec3 d, float depth_scale, float lo, float hi) {
  steps = 0u;
  vec3 inv = safe_inverse(d);
  float extent = max(pc.scene_extent, max(abs(o.x), max(abs(o.y), abs(o.z))));
  float delta = max(extent, 7.888609e-31) * BVH_MARGIN;
  vec3 ainv = abs(inv);
  float reach = extent * max(ainv.x, max(ainv.y, ainv.z));
  if (!(reach < 1.2676506e30)) return false;
  vec3 oi = o * inv;
  uint nx = d.x >= 0.0 ? 0u : 1u;
  uint ny = d.y >= 0.0 ? 2u : 3u;
  uint nz = d.z >= 0.0 ? 4u : 5u;
  float t_lo = lo > 0.0 ? (lo / depth_scale) * (1.0 - 9.536743e-7) : 0.0;
  float t_hi = (hi / depth_scale) * (1.0 + 9.536743e-7);
  {
    float g = 2.0 * delta * pc.root_amp;
    vec3 lo_plane = vec3(pc.scene_lo_x, pc.scene_lo_y, pc.scene_lo_z);
    vec3 hi_plane = vec3(pc.scene_hi_x, pc.scene_hi_y, pc.scene_hi_z);
    vec3 near_plane = vec3(nx == 0u ? lo_plane.x : hi_plane.x, ny == 2u ? lo_plane.y : hi_plane.y,
                           nz == 4u ? lo_plane.z : hi_plane.z);
    vec3 far_plane = vec3(nx == 0u ? hi_plane.x : lo_plane.x, ny == 2u ? hi_plane.y : lo_plane.y,
                          nz == 4u ? hi_plane.z : lo_plane.z);
    vec3 t_near = near_plane * inv - (oi + g * ainv);
    vec3 t_far = far_plane * inv - (oi - g * ainv);
    float enter = max(max(t_near.x, t_near.y), max(t_near.z, t_lo));
    float exit = min(min(t_far.x, t_far.y), min(t_far.z, min(cull_t, t_hi)));
    if (!(enter <= exit)) return true;
  }

  uint stack_node[BVH_STACK_SIZE];
  float stack_t[BVH_STACK_SIZE];
  uint sp = 0u;
  uint cur = 0u;
  float cur_t = 0.0;
  uint reserve = pc.query == QUERY_HITS ? pc.slots : 0u;
  for (; steps + spent + reserve < pc.max_iterations; ++steps) {
    if (cur == BVH_EMPTY) {
      if (sp == 0u) return true;
      --sp;
      cur = stack_node[sp];
      cur_t = stack_t[sp];
    }
    float limit = min(cull_t, t_hi);
    if (cur_t > limit) {
      cur = BVH_EMPTY;
      continue;
    }
    if ((cur & BVH_LEAF_BIT) != 0u) {
      uint first = cur & BVH_LEAF_FIRST_MASK;
      uint count = ((cur & ~BVH_LEAF_BIT) >> BVH_LEAF_COUNT_SHIFT) + 1u;
      for (uint j = 0u; j < count; ++j) {
        if (!traverse_instance(first + j, o, d, depth_scale, lo, hi, t_lo, t_hi)) return false;
        if (answered()) return true;
      }
      cur = BVH_EMPTY;
      continue;
    }
    int base = int(cur * BVH_NODE_TEXELS);
    float t0, t1, t2, t3;
    uint c0, c1, c2, c3;
    enter_children(top, base, delta, inv, ainv, oi, nx, ny, nz, t_lo, limit, t0, t1, t2, t3, c0, c1, c2,
                   c3);
    if (c3 != BVH_EMPTY) {
      stack_node[sp] = c3;
      stack_t[sp] = t3;
      ++sp;
    }
    if (c2 != BVH_EMPTY) {
      stack_node[sp] = c2;
      stack_t[sp] = t2;
      ++sp;
    }
    if (c1 != BVH_EMPTY) {
      stack_node[sp] = c1;
      stack_t[sp] = t1;
      ++sp;
    }
    cur = c0;
    cur_t = t0;
  }
  return cur == BVH_EMPTY && sp == 0u;
}
