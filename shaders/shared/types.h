// Data shared by the GLSL shaders, the Rust engine and the C++ host, written once (nvpro's
// host_device.h pattern). The header has three modes:
//   GLSL: as written.
//   C++ (__cplusplus): the GLSL vector names are aliased to GLM, in namespace vkpick::gpu.
//   C (__STDC__): the vector names are float/int arrays (vec4 is float[4]). engine/build.rs
//     runs bindgen over this mode, so the engine's Rust structs and constants
//     (engine/src/gpu_types.rs) are generated from it, and the engine's C ABI
//     (engine/include/vkpick_engine.h) includes it: VkpView is View, in C and in C++.
//
// Buffer structs hold vec4/uvec4 (or 4-byte scalars) only: a std430 vec3 is 16-byte
// aligned while glm::vec3 is 12, so vec3 members would silently disagree. The engine checks
// its generated layouts against the compiled shaders' (engine/src/vulkan/spirv.rs).
#ifndef VKPICK_SHARED_TYPES_H
#define VKPICK_SHARED_TYPES_H

#ifdef __cplusplus
#include <cstdint>
#include <glm/glm.hpp>
namespace vkpick::gpu {
using glm::ivec4;
using glm::uvec2;
using glm::uvec4;
using glm::vec2;
using glm::vec3;
using glm::vec4;
using uint = std::uint32_t;
#define VKP_OUT(T) T&
#define VKP_INOUT(T) T&
#define VKP_CONST constexpr
#define VKP_FN inline
// GLSL's `precise` forbids fused multiply-add contraction; on the host the same effect
// comes from compiling with -ffp-contract=off (see host/CMakeLists.txt).
#define precise
#elif defined(__STDC__)
#include <stdint.h>
typedef uint32_t uint;
typedef float vec2[2];
typedef float vec3[3];
typedef float vec4[4];
typedef int32_t ivec4[4];
typedef uint32_t uvec2[2];
typedef uint32_t uvec4[4];
#define VKP_CONST static const
#else
#define VKP_OUT(T) out T
#define VKP_INOUT(T) inout T
#define VKP_CONST const
#define VKP_FN
#endif

// What one dispatch casts.
VKP_CONST uint MODE_PIXELS = 0u;  // rays through the pixels listed in the pixel buffer
VKP_CONST uint MODE_FRAME = 1u;   // rays through row-major frame pixels first .. first+count-1
VKP_CONST uint MODE_RAYS = 2u;    // arbitrary rays listed in the ray buffer

// What one dispatch answers per ray (docs/conventions.md, "Queries").
VKP_CONST uint QUERY_NEAREST = 0u;  // the nearest hit: one Hit per ray
VKP_CONST uint QUERY_HITS = 1u;     // the first `slots` accepted hits in (t, prim) order: `slots`
                                    // Hits per ray, the unused ones misses
VKP_CONST uint QUERY_ANY = 2u;      // whether any triangle is accepted: one Hit per ray, some
                                    // accepted hit (which one is unspecified) or a miss
// The most Hit slots per ray a QUERY_HITS dispatch keeps.
VKP_CONST uint QUERY_MAX_SLOTS = 1024u;

VKP_CONST uint WORKGROUP_SIZE = 64u;

// The camera at one time, as the host computed it: the view frame and the frustum.
struct View {
  vec4 eye;      // xyz: eye position o_ec (world)
  vec4 x;        // xyz: view frame x axis (world)
  vec4 y;        // xyz: view frame y axis
  vec4 z;        // xyz: view frame z axis; the camera looks along -z
  vec4 frustum;  // l, r, b, t on the near plane
  vec4 depth;    // n, f, 0, 0: eye depth range that can be picked
  uvec4 size;    // viewport width w, height h, 0, 0
};

// One triangle; v0.w is 1 for a triangle that can be hit and 0 for a zero-area one
// (decided once by the host with an exact float cross product), so every backend
// skips the same triangles.
struct Triangle {
  vec4 v0;
  vec4 v1;
  vec4 v2;
};

// An arbitrary ray: a hit counts when tmin <= t <= tmax and t > 0, with t in units of
// |direction|.
struct Ray {
  vec4 origin;     // xyz origin, w = tmin
  vec4 direction;  // xyz direction (need not be unit), w = tmax
};

// The nearest hit of one ray: the layout of the NPY files too (t, prim, a, b).
// A miss is t = +inf, prim = -1, a = b = 0.
struct Hit {
  float t;  // ray parameter of the hit
  int prim; // original triangle index, -1 for a miss
  float a;  // barycentrics: p - v0 = a (v1 - v0) + b (v2 - v0)
  float b;
};

#ifdef __cplusplus
// The GLM types have the layout of the C mode's arrays, so each struct is the same in C++
// and in C (and so in the engine's Rust).
static_assert(sizeof(vec4) == 16 && alignof(vec4) == alignof(float));
static_assert(sizeof(uvec4) == 16 && alignof(uvec4) == alignof(uint));
static_assert(sizeof(View) == 112);
static_assert(sizeof(Triangle) == 48);
static_assert(sizeof(Ray) == 32);
static_assert(sizeof(Hit) == 16);
}  // namespace vkpick::gpu
#endif

#endif  // VKPICK_SHARED_TYPES_H
