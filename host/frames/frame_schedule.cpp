#include "frames/frame_schedule.h"

#include <charconv>
#include <cmath>

#include "base/errors.h"
#include "base/json_text.h"

namespace vkpick {

namespace {

bool parse_u64(std::string_view text, std::uint64_t& value) {
  if (text.empty()) return false;
  auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc() && p == text.data() + text.size();
}

}  // namespace

std::uint64_t animation_frame_count(const CameraSpec& camera, double fps) {
  if (!std::isfinite(fps) || !(fps > 0))
    throw InputError("--fps must be a finite number greater than 0, not " + shortest_text(fps));
  if (camera.is_static && !(camera.duration > 0)) return 1;
  const double last = std::floor(camera.duration * fps);
  if (!(last < double(kMaxAnimationFrames)))
    throw InputError("--fps " + shortest_text(fps) + " over a duration of " +
                     shortest_text(camera.duration) + " s gives more than " +
                     std::to_string(kMaxAnimationFrames) + " frames");
  auto k = static_cast<std::uint64_t>(last);
  // duration * fps may round up across an integer; the last frame must lie in [0, s].
  while (k > 0 && frame_time(k, fps) > camera.duration) --k;
  return k + 1;
}

double frame_time(std::uint64_t k, double fps) {
  return double(k) / fps;
}

FrameRange parse_frame_range(const std::string& text, std::uint64_t frame_count) {
  const auto colon = text.find(':');
  auto bad = [&] {
    return InputError("bad --frames '" + text +
                      "': expected A:B, frames A .. B-1 (A or B may be left out)");
  };
  if (colon == std::string::npos) throw bad();
  const std::string_view s(text);
  FrameRange r{0, frame_count};
  if (colon > 0 && !parse_u64(s.substr(0, colon), r.begin)) throw bad();
  if (colon + 1 < s.size() && !parse_u64(s.substr(colon + 1), r.end)) throw bad();
  const std::string animation = "the animation has frames 0.." + std::to_string(frame_count - 1);
  if (r.end > frame_count || r.begin >= frame_count)
    throw InputError("--frames " + text + " is outside the animation: " + animation +
                     " (A:B renders frames A .. B-1, so B is at most " +
                     std::to_string(frame_count) + ")");
  if (r.begin >= r.end)
    throw InputError("--frames " + text + " is empty (A:B renders frames A .. B-1)");
  return r;
}

Shard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  auto bad = [&](const std::string& why) {
    return InputError("bad --shard '" + text + "': " + why);
  };
  if (slash == std::string::npos) throw bad("expected K/N with integers 0 <= K < N");
  std::uint64_t k = 0, n = 0;
  const std::string_view s(text);
  if (!parse_u64(s.substr(0, slash), k) || !parse_u64(s.substr(slash + 1), n))
    throw bad("expected K/N with integers 0 <= K < N");
  if (n == 0) throw bad("N must be at least 1");
  if (k >= n) throw bad("K must be less than N (shards are numbered 0 .. N-1)");
  if (n > UINT32_MAX) throw bad("N is too large");
  return {static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(n)};
}

std::vector<std::uint64_t> select_frames(FrameRange range, Shard shard) {
  std::vector<std::uint64_t> frames;
  // The first k >= begin with k mod N == K.
  std::uint64_t k =
      range.begin + (shard.index + shard.count - range.begin % shard.count) % shard.count;
  for (; k < range.end; k += shard.count) frames.push_back(k);
  return frames;
}

}  // namespace vkpick
