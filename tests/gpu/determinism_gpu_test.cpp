// Determinism on the device (docs/conventions.md, "Determinism"): the same frame cast
// twice, and cast in differently sized pieces, gives byte-identical hits; against the
// CPU reference the triangle ids are exactly equal and t agrees within 1e-5 relative.
#include <cstring>

#include "load/builtin_scenes.h"
#include "test_support.h"

namespace vkpick::test {
namespace {

class DeterminismGpu : public ValidationCheck {};

TEST_F(DeterminismGpu, FramesAreByteIdenticalAcrossRunsAndPieces) {
  for (const char* name : {"room", "spheres?n=6"}) {
    const BuiltinScene scene = builtin_at(name, 80, 60);
    const gpu::View view = view_at_start(scene.camera);
    const std::vector<gpu::Triangle> tris = to_gpu_triangles(scene.mesh);
    const std::size_t n = 80 * 60;
    std::vector<gpu::Hit> first(n), second(n), pieces(n), ref(n);
    {
      EngineScene s(context(), tris);
      s.query_frame(EngineScene::kNearest, view, 0, first);
    }
    {
      EngineScene s(context(), tris);  // a fresh scene: nothing carried over
      s.query_frame(EngineScene::kNearest, view, 0, second);
      // Uneven pieces: 1, 999, then the rest.
      std::span<gpu::Hit> all(pieces);
      s.query_frame(EngineScene::kNearest, view, 0, all.subspan(0, 1));
      s.query_frame(EngineScene::kNearest, view, 1, all.subspan(1, 999));
      s.query_frame(EngineScene::kNearest, view, 1000, all.subspan(1000));
    }
    EXPECT_TRUE(same_bytes(first, second)) << name;
    EXPECT_TRUE(same_bytes(first, pieces)) << name;
    reference_cast_frame(tris, view, ref);
    EXPECT_GT(expect_same_hits(first, ref, name), n / 20);
  }
}

}  // namespace
}  // namespace vkpick::test
