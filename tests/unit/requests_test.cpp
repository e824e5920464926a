// The request layer's validators (requests/requests.h) and the tiled frame executor
// (frames/frame_executor.h) over the CPU reference caster.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

#include "cast/caster.h"
#include "frames/frame_executor.h"
#include "requests/requests.h"
#include "test_support.h"

namespace vkpick {
namespace {

CameraSpec small_camera(int w, int h) {
  return test::small_camera_at(
      {{"o0", {0, 0, 3}}, {"o1", {0, 0, 2}}, {"a0", {0, 0, 0}}, {"a1", {0, 0, 0}}, {"duration", 1}},
      w, h);
}

std::string failure_of(const CastRequest& r) {
  try {
    validate(r);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Requests, PickPixelsInsideTheViewport) {
  const CameraSpec cam = small_camera(8, 6);
  EXPECT_NO_THROW(validate(PickRequest{0.5, {{0, 0}, {7, 5}}, {}}, cam));
  try {
    validate(PickRequest{0.5, {{0, 0}, {8, 2}}, {}}, cam);
    FAIL() << "a pixel outside the viewport passed";
  } catch (const PixelOutsideViewport& e) {
    EXPECT_EQ(e.index, 1u);
    EXPECT_STREQ(e.what(), "pixel (8, 2) is outside the 8x6 viewport");
    EXPECT_EQ(e.worded("pixels[1]"), "pixels[1] (8, 2) is outside the 8x6 viewport");
  }
}

TEST(Requests, PickAndFrameTimesInsideTheAnimation) {
  const CameraSpec cam = small_camera(8, 6);
  EXPECT_THROW(validate(PickRequest{1.5, {{0, 0}}, {}}, cam), InputError);
  EXPECT_THROW(validate(FrameRequest{-0.1}, cam), InputError);
  EXPECT_THROW(validate(FrameRequest{std::nan("")}, cam), InputError);
  const gpu::View view = validate(FrameRequest{1.0}, cam);
  EXPECT_EQ(view.size.x, 8u);
  EXPECT_EQ(view.size.y, 6u);
}

TEST(Requests, CastRaysNameTheFirstBadRay) {
  const float inf = std::numeric_limits<float>::infinity(), nan = std::nanf("");
  const glm::vec3 o(0, 0, 1), d(0, 0, -1);
  EXPECT_EQ(failure_of({{make_ray(o, d), make_ray(o, d, 0, 5)}, {}}), "");
  EXPECT_EQ(failure_of({{make_ray(o, d), make_ray(o, {0, 0, 0})}, {}}), "ray 1: direction is zero");
  EXPECT_EQ(failure_of({{make_ray({nan, 0, 0}, d)}, {}}), "ray 0: origin has a NaN");
  EXPECT_EQ(failure_of({{make_ray(o, {inf, 0, 0})}, {}}), "ray 0: direction is not finite");
  EXPECT_EQ(failure_of({{make_ray(o, d, nan, 1)}, {}}), "ray 0: tmin is NaN");
  EXPECT_EQ(failure_of({{make_ray(o, d, 0, nan)}, {}}), "ray 0: tmax is NaN");
  EXPECT_EQ(failure_of({{make_ray(o, d, 2, 1)}, {}}), "ray 0: tmin > tmax");
}

// Collects a frame's rows; records whether it was committed.
struct Capture {
  std::vector<std::uint32_t> row0s;
  std::vector<gpu::Hit> hits;
  bool committed = false, dropped = false;
  std::uint64_t hit_count = 0;
};

class CaptureSink final : public FrameSink {
 public:
  explicit CaptureSink(Capture& c) : c_(c) {}
  ~CaptureSink() override { c_.dropped = !c_.committed; }
  void write_rows(std::uint32_t row0, std::span<const gpu::Hit> hits) override {
    c_.row0s.push_back(row0);
    c_.hits.insert(c_.hits.end(), hits.begin(), hits.end());
  }
  void commit(const FrameStats& stats) override {
    c_.committed = true;
    c_.hit_count = stats.hits;
  }

 private:
  Capture& c_;
};

// The same view `frames.size()` times, each frame into its Capture.
FrameWork capture_work(const gpu::View& view, std::vector<Capture>& frames) {
  FrameWork work;
  work.count = frames.size();
  work.size = {view.size.x, view.size.y};
  work.view = [view](std::size_t) { return view; };
  work.open = [&frames](std::size_t i, const gpu::View&) {
    return std::make_unique<CaptureSink>(frames[i]);
  };
  return work;
}

TEST(FrameExecutor, TilesOfWholeRowsInOrderMatchOneCast) {
  const CameraSpec cam = small_camera(7, 5);
  auto caster = make_caster(Backend::cpu, DeviceChoice{}, test::facing_triangle());
  const gpu::View view = validate(FrameRequest{0.25}, cam);
  std::vector<gpu::Hit> whole(7 * 5);
  caster->cast_frame(view, 0, whole);

  std::vector<Capture> frames(2);
  const FrameRunTotals totals =
      execute_frames(*caster, 15, capture_work(view, frames));  // 15 pixels: 2 rows a tile
  EXPECT_EQ(totals.frames, 2u);
  EXPECT_EQ(totals.rays, 2u * 7 * 5);
  std::uint64_t hits = 0;
  for (const gpu::Hit& h : whole) hits += h.prim >= 0;
  EXPECT_GT(hits, 0u);
  EXPECT_EQ(totals.hits, 2 * hits);
  for (const Capture& c : frames) {
    EXPECT_TRUE(c.committed);
    EXPECT_EQ(c.row0s, (std::vector<std::uint32_t>{0, 2, 4}));
    EXPECT_EQ(c.hit_count, hits);
    test::expect_same_hits(c.hits, whole);
  }
}

TEST(FrameExecutor, KSlotsAPixelInTilesOfFewerRowsMatchOneQuery) {
  const CameraSpec cam = small_camera(7, 5);
  auto caster = make_caster(Backend::cpu, DeviceChoice{}, test::facing_triangle());
  const gpu::View view = validate(FrameRequest{0.25}, cam);
  const Query query = Query::hits(3);
  std::vector<gpu::Hit> whole(7 * 5 * 3);
  caster->query_frame(query, view, 0, whole);

  std::vector<Capture> frames(1);
  FrameWork work = capture_work(view, frames);
  work.query = query;
  // 45 hits a tile: 15 pixels of 3 hits, two rows of 7.
  const FrameRunTotals totals = execute_frames(*caster, 45, work);
  EXPECT_EQ(totals.rays, 7u * 5);
  std::uint64_t hits = 0;
  for (std::size_t p = 0; p < whole.size(); p += 3) hits += whole[p].prim >= 0;
  EXPECT_GT(hits, 0u);
  EXPECT_EQ(totals.hits, hits);  // pixels with a hit, not hits
  const Capture& c = frames[0];
  EXPECT_TRUE(c.committed);
  EXPECT_EQ(c.row0s, (std::vector<std::uint32_t>{0, 2, 4}));
  test::expect_same_hits(c.hits, whole);
}

TEST(FrameExecutor, AFailingHookDropsTheFrameUncommitted) {
  const CameraSpec cam = small_camera(4, 4);
  auto caster = make_caster(Backend::cpu, DeviceChoice{}, test::facing_triangle());
  const gpu::View view = validate(FrameRequest{0}, cam);
  std::vector<Capture> frames(1);
  const Capture& capture = frames[0];
  FrameWork work = capture_work(view, frames);
  work.after_tile = [](std::uint64_t, bool last) {
    if (!last) throw std::runtime_error("too late");
  };
  EXPECT_THROW(execute_frames(*caster, 4, work), std::runtime_error);
  EXPECT_FALSE(capture.committed);
  // The writer may have dropped the tile before opening the frame's sink at all.
  EXPECT_TRUE(capture.row0s.empty() || capture.dropped);
}

TEST(FrameExecutor, StopIsAskedBeforeEachFrame) {
  const CameraSpec cam = small_camera(4, 4);
  auto caster = make_caster(Backend::cpu, DeviceChoice{}, test::facing_triangle());
  const gpu::View view = validate(FrameRequest{0}, cam);
  std::vector<Capture> frames(3);
  FrameWork work = capture_work(view, frames);
  int asked = 0;
  work.stop = [&] { return ++asked > 1; };
  EXPECT_EQ(execute_frames(*caster, 1 << 20, work).frames, 1u);
  EXPECT_TRUE(frames[0].committed);
  EXPECT_TRUE(frames[1].row0s.empty());
}

TEST(Requests, HitsAreAllOrACountAndAreChecked) {
  EXPECT_EQ(parse_hits("all", 64, "--hits").mode, HitsSpec::Mode::all);
  EXPECT_EQ(parse_hits("all", 64, "--hits").query().slots, 65u);  // one more: the cut
  const HitsSpec four = parse_hits("4", 64, "--hits");
  EXPECT_EQ(four.mode, HitsSpec::Mode::first_k);
  EXPECT_EQ(four.query().slots, 4u);
  EXPECT_EQ(four.query().kind, gpu::QUERY_HITS);
  EXPECT_EQ(HitsSpec{}.query().kind, gpu::QUERY_NEAREST);
  EXPECT_EQ(HitsSpec::any().query().kind, gpu::QUERY_ANY);
  for (const char* bad : {"0", "-1", "1025", "two", "", "4x", "99999999999"}) {
    try {
      parse_hits(bad, 64, "--hits");
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--hits is \""), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(parse_hits("all", 1024, "--hits"), InputError);  // the cut needs a slot
  EXPECT_THROW(parse_hits("all", 0, "--hits"), InputError);
  CastRequest cast;
  cast.hits = HitsSpec::first(2000);
  EXPECT_THROW(validate(cast), InputError);
}

TEST(Requests, ARayListEndsAtItsFirstMissAndAllSaysWhenTheCapCutIt) {
  const float inf = std::numeric_limits<float>::infinity();
  const gpu::Hit slots[] = {{1, 3, 0, 0}, {1, 5, 0, 0}, {2, 0, 0, 0}, {inf, -1, 0, 0}};
  const RayHits k = ray_hits(HitsSpec::first(4), slots);
  EXPECT_EQ(k.hits.size(), 3u);
  EXPECT_FALSE(k.truncated);
  EXPECT_TRUE(k.shared(1));
  EXPECT_FALSE(k.shared(2));
  const RayHits cut = ray_hits(HitsSpec::every(2), std::span(slots).first(3));
  EXPECT_EQ(cut.hits.size(), 2u);
  EXPECT_TRUE(cut.truncated);
  EXPECT_FALSE(ray_hits(HitsSpec::every(3), std::span(slots).first(4)).truncated);
}

}  // namespace
}  // namespace vkpick
