// Which frames an animation has and how --frames and --shard select them.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>

#include "base/errors.h"
#include "frames/frame_schedule.h"

namespace vkpick {
namespace {

CameraSpec animated(double duration) {
  CameraSpec c;
  c.duration = duration;
  return c;
}

TEST(FrameSchedule, CountIsFloorOfDurationTimesFpsPlusOne) {
  EXPECT_EQ(animation_frame_count(animated(2.0), 30), 61u);  // 0 .. 60, tau_60 = 2 = s
  EXPECT_EQ(animation_frame_count(animated(1.0), 2.5), 3u);  // 0, 0.4, 0.8
  EXPECT_EQ(animation_frame_count(animated(0.01), 24), 1u);  // only tau = 0
  // 0.1 * 30 is 3.0000000000000004 in double, and tau_3 = 3 / 30 = 0.1 is still inside.
  EXPECT_EQ(animation_frame_count(animated(0.1), 30), 4u);
  EXPECT_LE(frame_time(3, 30), 0.1);
}

TEST(FrameSchedule, LastFrameNeverLeavesTheAnimation) {
  for (double s : {0.1, 0.3, 0.7, 1.1, 2.9, 3.3}) {
    for (double fps : {3.0, 7.0, 23.976, 29.97, 30.0, 60.0}) {
      const auto n = animation_frame_count(animated(s), fps);
      EXPECT_LE(frame_time(n - 1, fps), s) << s << " " << fps;
      EXPECT_GT(frame_time(n, fps), s) << s << " " << fps;
    }
  }
}

TEST(FrameSchedule, StaticCameraWithoutDurationHasOneFrame) {
  CameraSpec c;
  c.is_static = true;
  EXPECT_EQ(animation_frame_count(c, 30), 1u);
  c.duration = 1;  // a static camera may still give a duration: frames over it
  EXPECT_EQ(animation_frame_count(c, 30), 31u);
}

TEST(FrameSchedule, BadFps) {
  for (double fps : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()})
    EXPECT_THROW(animation_frame_count(animated(1), fps), InputError) << fps;
  EXPECT_THROW(animation_frame_count(animated(1e6), 1e6), InputError);  // 10^12 frames
}

TEST(FrameSchedule, Ranges) {
  EXPECT_EQ(parse_frame_range("2:5", 10).begin, 2u);
  EXPECT_EQ(parse_frame_range("2:5", 10).end, 5u);
  EXPECT_EQ(parse_frame_range(":4", 10).begin, 0u);
  EXPECT_EQ(parse_frame_range("7:", 10).end, 10u);
  EXPECT_EQ(parse_frame_range("0:10", 10).end, 10u);
  for (const char* bad : {"3", "a:b", "1:2:3", "-1:3", "3:3", "5:2", "0:11", "10:", " 1:2"})
    EXPECT_THROW(parse_frame_range(bad, 10), InputError) << bad;
}

TEST(FrameSchedule, Shards) {
  EXPECT_EQ(parse_shard("0/1").count, 1u);
  EXPECT_EQ(parse_shard("3/4").index, 3u);
  for (const char* bad : {"", "1", "4/4", "5/4", "0/0", "-1/4", "a/b", "1/2/3", "1 /2"})
    EXPECT_THROW(parse_shard(bad), InputError) << bad;
}

TEST(FrameSchedule, ShardsPartitionTheRange) {
  const FrameRange r{3, 20};
  for (std::uint32_t n : {1u, 2u, 3u, 7u, 40u}) {
    std::multiset<std::uint64_t> all;
    for (std::uint32_t k = 0; k < n; ++k) {
      for (std::uint64_t f : select_frames(r, {k, n})) {
        EXPECT_EQ(f % n, k);
        all.insert(f);
      }
    }
    std::multiset<std::uint64_t> expect;
    for (std::uint64_t f = r.begin; f < r.end; ++f) expect.insert(f);
    EXPECT_EQ(all, expect) << n;
  }
}

}  // namespace
}  // namespace vkpick
