#include "service/images.h"

namespace vkpick::service {

const std::vector<std::uint8_t>& FramePictures::of(ImageKind kind) const {
  for (std::size_t i = 0; i < kImageKinds.size(); ++i)
    if (kImageKinds[i] == kind) return png[i];
  return png.back();
}

std::shared_ptr<const FramePictures> ImageCache::find(const Key& key) {
  std::lock_guard lk(mu_);
  for (auto it = entries_.begin(); it != entries_.end(); ++it) {
    const Key& k = it->key;
    if (k.camera == key.camera && k.time == key.time && k.width == key.width &&
        k.height == key.height) {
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
