// Which frames an animation has and which of them one invocation renders: frame k is at
// tau_k = k / fps for k = 0 .. floor(duration * fps) (a static camera without a duration
// has the single frame k = 0); --frames A:B keeps the half-open range [A, B) and
// --shard K/N keeps the frames with k mod N == K, so an external scheduler can split an
// animation any way it likes and every frame is still rendered exactly once.
#ifndef VKPICK_HOST_FRAME_SCHEDULE_H
#define VKPICK_HOST_FRAME_SCHEDULE_H

#include <cstdint>
#include <string>
#include <vector>

#include "scene/camera.h"

namespace vkpick {

// The frame rate of `vkpick frames` without --fps (docs/frames.md): a common video rate,
// the same for every scene (a glTF animation stores key times, not a rate).
inline constexpr int kDefaultFps = 30;

// More frames than this is taken as a typo (fps in frames per millisecond, say).
inline constexpr std::uint64_t kMaxAnimationFrames = 10'000'000;

struct FrameRange {
  std::uint64_t begin = 0, end = 0;  // [begin, end)
};

struct Shard {
  std::uint32_t index = 0, count = 1;  // K, N
};

// The number of frames of the camera's animation at fps frames per second. Throws
// InputError when fps is not a finite positive number or the count exceeds
// kMaxAnimationFrames.
std::uint64_t animation_frame_count(const CameraSpec& camera, double fps);

// tau_k = k / fps.
double frame_time(std::uint64_t k, double fps);

// "A:B" (A or B may be left out: from the start, to the end) within [0, frame_count).
// Throws InputError when malformed, empty, or outside the animation.
FrameRange parse_frame_range(const std::string& text, std::uint64_t frame_count);

// "K/N" with integers 0 <= K < N. Throws InputError otherwise.
Shard parse_shard(const std::string& text);

// The frames of the range that belong to the shard, ascending.
std::vector<std::uint64_t> select_frames(FrameRange range, Shard shard);

}  // namespace vkpick

#endif  // VKPICK_HOST_FRAME_SCHEDULE_H
