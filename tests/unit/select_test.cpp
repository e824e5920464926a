// Selections (requests/requests.h, requests/executors.h): which pixels a rect or polygon selects
// (docs/conventions.md, "Selection"), drawn by hand; the counts and their order on
// hand-made hits; and the executor over the CPU reference against a whole frame.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "cast/caster.h"
#include "requests/executors.h"
#include "requests/requests.h"
#include "test_support.h"

namespace vkpick {
namespace {

using Pixels = std::set<std::pair<std::uint32_t, std::uint32_t>>;  // (x, y)

CameraSpec small_static_camera(int w, int h) {
  return test::small_camera_at({{"eye", {0, 0, 3}}, {"at", {0, 0, 0}}}, w, h);
}

SelectRequest polygon(std::vector<glm::dvec2> vertices) {
  return {0.0, std::move(vertices)};
}
SelectRequest rect(std::int64_t x0, std::int64_t y0, std::int64_t x1, std::int64_t y1) {
  return {0.0, SelectRequest::Rect{x0, y0, x1, y1}};
}

// The pixels a request selects: the row spans, filtered by the polygon test, as the
// executor casts and keeps them.
Pixels selected(const SelectRequest& request, const CameraSpec& camera) {
  const SelectArea area = validate(request, camera);
  const auto* poly = std::get_if<SelectRequest::Polygon>(&request.region);
  Pixels out;
  for (std::uint32_t y = area.lo.y; y <= area.hi.y; ++y) {
    const auto span = select_row_span(request, area, y);
    if (!span) continue;
    for (std::uint32_t x = span->first; x <= span->second; ++x)
      if (!poly || in_polygon(*poly, x + 0.5, y + 0.5)) out.insert({x, y});
  }
  return out;
}

std::string failure_of(const SelectRequest& request, const CameraSpec& camera) {
  try {
    validate(request, camera);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Select, ATriangleSelectsTheCentresInsideIt) {
  // The hypotenuse x + y = 4 is the right edge of every row: the centres on it
  // ((2.5, 1.5), (1.5, 2.5), ...) are outside.
  const Pixels want{{0, 0}, {1, 0}, {2, 0}, {0, 1}, {1, 1}, {0, 2}};
  EXPECT_EQ(selected(polygon({{0, 0}, {4, 0}, {0, 4}}), small_static_camera(8, 6)), want);
}

TEST(Select, AConcaveLShape) {
  const Pixels want{{0, 0}, {1, 0}, {2, 0}, {3, 0}, {0, 1}, {1, 1},
                    {2, 1}, {3, 1}, {0, 2}, {1, 2}, {0, 3}, {1, 3}};
  EXPECT_EQ(selected(polygon({{0, 0}, {4, 0}, {4, 2}, {2, 2}, {2, 4}, {0, 4}}),
                     small_static_camera(8, 6)),
            want);
}

TEST(Select, ACentreOnALeftEdgeIsInsideOnARightEdgeOutside) {
  const std::vector<glm::dvec2> square{{0.5, 0.0}, {2.5, 0.0}, {2.5, 2.0}, {0.5, 2.0}};
  EXPECT_TRUE(in_polygon(square, 0.5, 0.5));
  EXPECT_TRUE(in_polygon(square, 1.5, 1.5));
  EXPECT_FALSE(in_polygon(square, 2.5, 0.5));
  // Vertex order does not change it: the rule looks at x only.
  const std::vector<glm::dvec2> reversed{{0.5, 2.0}, {2.5, 2.0}, {2.5, 0.0}, {0.5, 0.0}};
  EXPECT_TRUE(in_polygon(reversed, 0.5, 0.5));
  EXPECT_FALSE(in_polygon(reversed, 2.5, 0.5));
  const Pixels want{{0, 0}, {1, 0}, {0, 1}, {1, 1}};
  EXPECT_EQ(selected(polygon(square), small_static_camera(8, 6)), want);
}

TEST(Select, APolygonIsClippedToTheViewport) {
  // A triangle reaching far outside on every side keeps only the viewport's pixels.
  const Pixels all =
      selected(polygon({{-100, -100}, {100, -100}, {0, 100}}), small_static_camera(4, 3));
  EXPECT_EQ(all.size(), 12u);
}

TEST(Select, ARectIsClippedToTheViewport) {
  const CameraSpec cam = small_static_camera(8, 6);
  const SelectArea area = validate(rect(-3, -2, 100, 1), cam);
  EXPECT_EQ(area.lo, glm::uvec2(0, 0));
  EXPECT_EQ(area.hi, glm::uvec2(7, 1));
  EXPECT_EQ(selected(rect(6, 4, 9, 9), cam), (Pixels{{6, 4}, {7, 4}, {6, 5}, {7, 5}}));
  EXPECT_EQ(selected(rect(2, 3, 2, 3), cam), (Pixels{{2, 3}}));
}

TEST(Select, BadRegionsAreNamed) {
  const CameraSpec cam = small_static_camera(8, 6);
  EXPECT_EQ(failure_of(rect(5, 0, 3, 1), cam), "rect (5, 0, 3, 1): x0 5 > x1 3");
  EXPECT_EQ(failure_of(rect(0, 2, 3, 1), cam), "rect (0, 2, 3, 1): y0 2 > y1 1");
  EXPECT_THROW(validate(rect(8, 0, 9, 1), cam), RegionOutsideViewport);
  EXPECT_EQ(failure_of(rect(8, 0, 9, 1), cam), "rect (8, 0, 9, 1) is outside the 8x6 viewport");
  EXPECT_EQ(failure_of(rect(-5, -5, -1, 3), cam),
            "rect (-5, -5, -1, 3) is outside the 8x6 viewport");
  EXPECT_EQ(failure_of(polygon({{0, 0}, {4, 0}}), cam),
            "polygon has 2 vertices; at least 3 are needed");
  EXPECT_EQ(failure_of(polygon({{0, 0}, {4, 0}, {0, std::nan("")}}), cam),
            "polygon vertex 2 (0, nan) is not finite");
  EXPECT_THROW(validate(polygon({{20, 0}, {24, 0}, {20, 4}}), cam), RegionOutsideViewport);
  // The time is a pick's: outside a static camera's animation is any finite time, so use NaN.
  SelectRequest bad_time = rect(0, 0, 1, 1);
  bad_time.time = std::nan("");
  EXPECT_THROW(validate(bad_time, cam), InputError);
}

// The selection's objects are exactly `want` ({id, pixels}), in order.
void expect_objects(const Selection& s,
                    const std::vector<std::pair<std::uint32_t, std::uint64_t>>& want) {
  ASSERT_EQ(s.objects.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(s.objects[i].id, want[i].first) << i;
    EXPECT_EQ(s.objects[i].pixels, want[i].second) << i;
  }
}

// The selection's triangles are exactly `want` ({triangle, pixels}), in order, each with
// its object from `triangle_object`.
void expect_triangles(const Selection& s,
                      const std::vector<std::pair<std::uint32_t, std::uint64_t>>& want,
                      const std::vector<std::uint32_t>& triangle_object) {
  ASSERT_EQ(s.triangles.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(s.triangles[i].triangle, want[i].first) << i;
    EXPECT_EQ(s.triangles[i].pixels, want[i].second) << i;
    EXPECT_EQ(s.triangles[i].object, triangle_object[want[i].first]) << i;
  }
}

gpu::Hit hit(std::int32_t prim) {
  gpu::Hit h{};
  h.prim = prim;
  h.t = prim < 0 ? std::numeric_limits<float>::infinity() : 1.0f;
  return h;
}

TEST(Select, CountsSortedByPixelsThenId) {
  // Triangles 0, 1 of object 0; 2, 3 of object 1; 4 of object 2.
  const std::vector<std::uint32_t> triangle_object{0, 0, 1, 1, 2};
  SelectionCounts counts;
  for (std::int32_t prim : {3, -1, 1, 3, 4, 0, -1, 4, 2, 3, 1}) counts.add(hit(prim));
  const Selection s = sorted_selection(0.25, counts, triangle_object);
  EXPECT_EQ(s.time, 0.25);
  EXPECT_EQ(s.pixels, 11u);
  EXPECT_EQ(s.background, 2u);
  // Objects: 0 has 3 (triangles 1, 0, 1), 1 has 4 (3, 3, 2, 3), 2 has 2.
  expect_objects(s, {{1, 4}, {0, 3}, {2, 2}});
  // Triangles: 3 (3 pixels), then 1 and 4 (2 each, by index), then 0 and 2 (1 each).
  expect_triangles(s, {{3, 3}, {1, 2}, {4, 2}, {0, 1}, {2, 1}}, triangle_object);
}

TEST(Select, TheExecutorCountsTheFramesPixelsInAnyChunks) {
  const CameraSpec cam = small_static_camera(16, 12);
  auto caster = make_caster(Backend::cpu, DeviceChoice{}, test::facing_triangle());
  const std::vector<std::uint32_t> triangle_object{0};
  const gpu::View view = validate(FrameRequest{0.0}, cam);
  std::vector<gpu::Hit> frame(16 * 12);
  caster->cast_frame(view, 0, frame);
  auto frame_count = [&](const SelectRequest& r) {
    SelectionCounts counts;
    for (const auto& [x, y] : selected(r, cam)) counts.add(frame[y * 16 + x]);
    return counts;
  };
  const std::vector<SelectRequest> requests{
      rect(0, 0, 15, 11), rect(3, 2, 12, 9), rect(-4, 5, 30, 40),
      polygon({{1, 1}, {15, 2}, {8, 11.5}}),
      polygon({{0, 0}, {16, 0}, {16, 6}, {8, 6}, {8, 12}, {0, 12}})};
  for (const SelectRequest& r : requests) {
    const SelectArea area = validate(r, cam);
    const SelectionCounts want = frame_count(r);
    ASSERT_GT(want.pixels - want.background, 0u);
    for (std::uint32_t chunk : {1u, 7u, 16u, 50u, kSelectChunkPixels}) {
      int hooks = 0;
      const Selection s = execute(
          *caster, area, r, triangle_object, [&] { ++hooks; }, chunk);
      EXPECT_EQ(s.pixels, want.pixels) << chunk;
      EXPECT_EQ(s.background, want.background) << chunk;
      ASSERT_EQ(s.objects.size(), 1u);
      EXPECT_EQ(s.objects[0].pixels, want.pixels - want.background) << chunk;
      ASSERT_EQ(s.triangles.size(), 1u);
      EXPECT_EQ(s.triangles[0].pixels, want.pixels - want.background);
      if (chunk == 1u) {
        EXPECT_GT(hooks, 0);
      }
    }
  }
}

TEST(Select, ThroughCountsEachTriangleAndObjectOncePerPixel) {
  // Triangles 0, 1 of object 0 (a closed one's front and back); 2 of object 1.
  const std::vector<std::uint32_t> triangle_object{0, 0, 1};
  SelectionCounts counts;
  const std::vector<std::vector<std::int32_t>> pixels{{0, 2, 1}, {}, {2}, {0, 1}};
  for (const auto& prims : pixels) {
    std::vector<gpu::Hit> list;
    for (std::int32_t p : prims) list.push_back(hit(p));
    counts.add(RayHits{list, false}, triangle_object);
  }
  std::vector<gpu::Hit> cut{hit(1)};
  counts.add(RayHits{cut, true}, triangle_object);
  const Selection s = sorted_selection(0.5, counts, triangle_object);
  EXPECT_EQ(s.pixels, 5u);
  EXPECT_EQ(s.background, 1u);
  EXPECT_EQ(s.truncated, 1u);
  // Object 0: pixels 0, 3 and 4 (not 5: pixels 0 and 3 cross it twice); object 1: 0 and 2.
  expect_objects(s, {{0, 3}, {1, 2}});
  // Triangles: 1 (pixels 0, 3, 4), then 0 and 2 (2 each).
  expect_triangles(s, {{1, 3}, {0, 2}, {2, 2}}, triangle_object);
}

TEST(Select, ThroughFindsWhatIsBehindInAnyChunks) {
  const CameraSpec cam = small_static_camera(16, 12);
  // The facing triangle, and a smaller one behind it (object 1), wholly hidden.
  std::vector<gpu::Triangle> tris = test::facing_triangle();
  gpu::Triangle back{};
  back.v0 = {-0.5, -0.5, -1, 1};
  back.v1 = {0.5, -0.5, -1, 0};
  back.v2 = {0, 0.5, -1, 0};
  tris.push_back(back);
  auto caster = make_caster(Backend::cpu, DeviceChoice{}, tris);
  const std::vector<std::uint32_t> triangle_object{0, 1};
  const gpu::View view = validate(FrameRequest{0.0}, cam);
  std::vector<gpu::Hit> nearest(16 * 12);
  caster->cast_frame(view, 0, nearest);
  // Every pixel's list, by one query of the whole frame: the truth counted by hand here.
  const std::uint32_t max_hits = 4;
  const Query q = HitsSpec::every(max_hits).query();
  std::vector<gpu::Hit> lists(16 * 12 * q.slots);
  caster->query_frame(q, view, 0, lists);
  for (SelectRequest r :
       {rect(0, 0, 15, 11), rect(3, 2, 12, 9), polygon({{1, 1}, {15, 2}, {8, 11.5}})}) {
    std::uint64_t pixels = 0, background = 0, front = 0, behind = 0;
    for (const auto& [x, y] : selected(r, cam)) {
      ++pixels;
      bool f = false, b = false;
      for (std::uint32_t k = 0; k < q.slots; ++k) {
        const gpu::Hit& h = lists[(y * 16 + x) * q.slots + k];
        f = f || h.prim == 0;
        b = b || h.prim == 1;
      }
      background += !f && !b;
      front += f;
      behind += b;
      EXPECT_NE(nearest[y * 16 + x].prim, 1);  // hidden: never the nearest
    }
    ASSERT_GT(behind, 0u);
    const SelectArea area = validate(r, cam);
    const Selection plain = execute(*caster, area, r, triangle_object);
    ASSERT_EQ(plain.objects.size(), 1u);
    r.through = true;
    r.max_hits = max_hits;
    for (std::uint32_t chunk : {1u, 3u, 7u, 50u, kSelectChunkPixels}) {
      int hooks = 0;
      const Selection s = execute(
          *caster, area, r, triangle_object, [&] { ++hooks; }, chunk);
      EXPECT_TRUE(s.through);
      EXPECT_EQ(s.max_hits, max_hits);
      EXPECT_EQ(s.pixels, pixels) << chunk;
      EXPECT_EQ(s.background, background) << chunk;
      EXPECT_EQ(s.truncated, 0u) << chunk;
      SCOPED_TRACE(chunk);
      expect_objects(s, {{0, front}, {1, behind}});
      if (chunk <= 7u) {
        EXPECT_GT(hooks, 0);
      }
    }
    r.max_hits = 1;
    const Selection cut = execute(*caster, area, r, triangle_object);
    EXPECT_EQ(cut.truncated, behind);
    ASSERT_EQ(cut.objects.size(), 1u);
  }
}

}  // namespace
}  // namespace vkpick
