#include "service/images.h"

#include <charconv>
#include <cmath>

#include "service/protocol.h"

namespace vkpick::service {

namespace {

const char* kKinds = "shaded, ids, objects or depth";

double parse_time(const std::string& text) {
  double v = 0;
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || p != end || !std::isfinite(v))
    throw ServiceError(ErrorCode::bad_request, "time '" + text + "' is not a finite number");
  return v;
}

std::uint32_t parse_side(const std::string& name, const std::string& text) {
  std::uint64_t v = 0;
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || p != end || (ec != std::errc() && ec != std::errc::result_out_of_range) || v == 0)
    throw ServiceError(ErrorCode::bad_request, name + " '" + text + "' is not a positive whole number");
  if (ec == std::errc::result_out_of_range || v > kMaxImageSide)
    throw ServiceError(ErrorCode::too_large,
                       name + " " + text + " is past the largest image side, " + std::to_string(kMaxImageSide));
  return static_cast<std::uint32_t>(v);
}

}  // namespace

ImageQuery parse_image_query(const std::multimap<std::string, std::string>& params) {
  ImageQuery q;
  for (const auto& [name, value] : params) {
    if (params.count(name) > 1)
      throw ServiceError(ErrorCode::bad_request, "parameter '" + name + "' is given more than once");
    if (name == "time") {
      q.time = parse_time(value);
    } else if (name == "kind") {
      bool known = false;
      for (ImageKind kind : kImageKinds) {
        if (value == image_kind_name(kind)) {
          q.kind = kind;
          known = true;
        }
      }
      if (!known) throw ServiceError(ErrorCode::bad_request, "kind '" + value + "' is not one of " + kKinds);
    } else if (name == "width") {
      q.width = parse_side(name, value);
    } else if (name == "height") {
      q.height = parse_side(name, value);
    } else {
      throw ServiceError(ErrorCode::bad_request,
                         "unknown parameter '" + name + "' (GET /v1/image takes time, kind, width, height)");
    }
  }
  return q;
}

const std::vector<std::uint8_t>& FramePictures::of(ImageKind kind) const {
  for (std::size_t i = 0; i < kImageKinds.size(); ++i)
    if (kImageKinds[i] == kind) return png[i];
  return png.back();
}

std::shared_ptr<const FramePictures> ImageCache::find(const Key& key) {
  std::lock_guard lk(mu_);
  for (auto it = entries_.begin(); it != entries_.end(); ++it) {
    const Key& k = it->key;
    if (k.camera == key.camera && k.time == key.time && k.width == key.width && k.height == key.height) {
      Entry e = std::move(*it);
      entries_.erase(it);
      entries_.push_back(std::move(e));
      return entries_.back().pictures;
    }
  }
  return nullptr;
}

void ImageCache::put(const Key& key, std::shared_ptr<const FramePictures> pictures) {
  std::lock_guard lk(mu_);
  if (entries_.size() >= kImageCacheFrames) entries_.erase(entries_.begin());
  entries_.push_back({key, std::move(pictures)});
}

}  // namespace vkpick::service
