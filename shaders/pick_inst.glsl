// The two-level traversal of pick_bvh.comp's INSTANCED variant: a top-level BVH over the
// instances' world boxes (binding BVH_BINDING_TOP), and in each instance reached, the
// bottom-level BVH of its mesh walked with the ray in the instance's local space. Format,
// margin and its derivation: shared/bvh.h ("Two-level BVH") and docs/architecture.md.
//
// Exactness: a triangle is tested by the flat path's test (intersect_triangle,
// in_range, hit_closer through cast.glsl) with the WORLD ray on WORLD vertices, computed
// here in double in the host's operation order and rounded once to float, so a hit is
// bit for bit the one brute force finds on the flattened soup. The local ray only decides
// which boxes are entered, and their margin is grown so that it never skips a triangle the
// world test would accept.
//
// Included by pick_bvh.comp after its bindings, its state and shared/traverse.glsl; defines
// load_instance, load_triangle and walk_scene (traverse.glsl), the top-level walk.

// The instance being walked (load_instance): its matrix, its inverse and its numbering.
double inst_m[12];
double inst_inv[12];
uint inst_node_base;
uint inst_tri_base;
int inst_first;
uint inst_tri_count;
vec4 inst_margin;  // E_l, c0, c1, E_i (bvh.h)

double texel_double(uvec2 halves) { return packDouble2x32(halves); }

// dst[0..11] = the twelve doubles, two to a texel, of texels first .. first + 5 of the
// instance whose texels start at base (its matrix or its inverse, shared/bvh.h).
// Unrolled: a loop would count against llvmpipe's iteration limit.
#define LOAD_MATRIX(dst, base, first)                             \
  {                                                               \
    uvec4 q0 = texelFetch(instances, base + (first));             \
    uvec4 q1 = texelFetch(instances, base + ((first) + 1));       \
    uvec4 q2 = texelFetch(instances, base + ((first) + 2));       \
    uvec4 q3 = texelFetch(instances, base + ((first) + 3));       \
    uvec4 q4 = texelFetch(instances, base + ((first) + 4));       \
    uvec4 q5 = texelFetch(instances, base + ((first) + 5));       \
    dst[0] = texel_double(q0.xy); dst[1] = texel_double(q0.zw);   \
    dst[2] = texel_double(q1.xy); dst[3] = texel_double(q1.zw);   \
    dst[4] = texel_double(q2.xy); dst[5] = texel_double(q2.zw);   \
    dst[6] = texel_double(q3.xy); dst[7] = texel_double(q3.zw);   \
    dst[8] = texel_double(q4.xy); dst[9] = texel_double(q4.zw);   \
    dst[10] = texel_double(q5.xy); dst[11] = texel_double(q5.zw); \
  }

void load_instance(uint k) {
  int b = int(k * INST_TEXELS);
  LOAD_MATRIX(inst_m, b, 0)
  LOAD_MATRIX(inst_inv, b, 6)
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
// False for a world triangle without area: the host's rule (host/scene/mesh.cpp,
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

// The bottom level of instance slot k for the world ray (o, d): the mesh's tree walked with
// the local ray. t_lo, t_hi: the widened accepted interval (the ray parameter is the world
// ray's: the local ray is its image, not normalised). Returns false when it gave up.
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
  SlabRay r = slab_ray(lo3, vec3(float(ldx), float(ldy), float(ldz)));
  float local_extent = max(inst_margin.x, max_abs(lo3));
  if (!slab_in_reach(r, local_extent)) return false;
  // D of bvh.h: the flat rule in local space, the world test's reach mapped into local
  // space, the world vertices' rounding (c0 = +inf: an exhaustive instance).
  float world_extent = max(inst_margin.w, max_abs(o));
  float delta = slab_margin(local_extent) + inst_margin.z * world_extent + inst_margin.y;
  return walk_mesh(nodes, inst_node_base, inst_tri_base, r, delta, o, d, depth_scale, lo, hi, t_lo,
                   t_hi);
}

// A leaf of the top level: instance slots first .. first + count - 1, each walked in turn.
uint leaf_instances(uint first, uint count, vec3 o, vec3 d, float depth_scale, float lo, float hi,
                    float t_lo, float t_hi) {
  for (uint j = 0u; j < count; ++j) {
    if (!traverse_instance(first + j, o, d, depth_scale, lo, hi, t_lo, t_hi)) return WALK_GAVE_UP;
    if (answered()) return WALK_ANSWERED;
  }
  return WALK_ON;
}

// walk_top(top, 0, 0, ...): the top level, in world space with the flat margin rule, each
// instance's amplification bounding its world triangles'.
#define WALK_NAME walk_top
#define WALK_LEAF leaf_instances
#include "shared/walk.glsl"

bool walk_scene(SlabRay r, float delta, vec3 o, vec3 d, float depth_scale, float lo, float hi,
                float t_lo, float t_hi) {
  return walk_top(top, 0u, 0u, r, delta, o, d, depth_scale, lo, hi, t_lo, t_hi);
}
