// What the fuzz targets share: a reader either returns a valid mesh or throws InputError;
// any other exception escapes to libFuzzer and is reported as a crash, as are sanitizer
// reports, hangs (-timeout) and allocations past -rss_limit_mb/-malloc_limit_mb.
#ifndef VKPICK_TESTS_FUZZ_FUZZ_SUPPORT_H
#define VKPICK_TESTS_FUZZ_FUZZ_SUPPORT_H

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "base/errors.h"
#include "scene/mesh.h"

namespace vkpick::fuzz {

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// What a reader returns must pass the same checks load_mesh applies, and its derived data
// (GPU triangles, hash) must be computable.
inline void check_mesh(const Mesh& mesh) {
  try {
    validate_mesh(mesh);
  } catch (const InputError&) {
    // A reader may leave non-finite values only where validate_mesh catches them; the
    // strict readers never do, so reaching here is a reader bug.
    std::abort();
  }
  (void)to_gpu_triangles(mesh);
  (void)mesh_hash(mesh);
}

}  // namespace vkpick::fuzz

#endif  // VKPICK_TESTS_FUZZ_FUZZ_SUPPORT_H
