// GET /v1/image's pictures (ops/image.cpp): a frame's four PNGs, and the small cache of
// recent frames' pictures.
//
// A frame's pictures are rendered through the request layer (a FrameRequest validated
// against the camera, cast by the frame executor on the device worker) into the same
// FrameImages that `vkpick frames --images` uses, in memory: the bytes are those of the
// files `vkpick frames` writes for that frame. All four kinds are made in one pass, so the
// viewer's shaded picture and the objects picture it highlights from cost one cast.
#ifndef VKPICK_SERVICE_IMAGES_H
#define VKPICK_SERVICE_IMAGES_H

#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "frames/frame_images.h"
#include "scene/camera.h"

namespace vkpick::service {

// Frames whose pictures the cache keeps.
inline constexpr std::size_t kImageCacheFrames = 8;

// Every kind of one frame, in the order of kImageKinds.
inline constexpr std::array<ImageKind, 4> kImageKinds{ImageKind::ids, ImageKind::objects,
                                                      ImageKind::depth, ImageKind::shaded};
struct FramePictures {
  std::array<std::vector<std::uint8_t>, 4> png;
  const std::vector<std::uint8_t>& of(ImageKind kind) const;
};

// The pictures of the last kImageCacheFrames frames asked for, by camera, time and
// viewport. A camera replaced by PUT /v1/camera is a new key (the entries hold the camera
// they were made with, so its address is never reused while they live).
class ImageCache {
 public:
  struct Key {
    std::shared_ptr<const CameraSpec> camera;
    double time;
    std::uint32_t width, height;
  };
  std::shared_ptr<const FramePictures> find(const Key& key);
  void put(const Key& key, std::shared_ptr<const FramePictures> pictures);

 private:
  struct Entry {
    Key key;
    std::shared_ptr<const FramePictures> pictures;
  };
  std::mutex mu_;
  std::vector<Entry> entries_;  // most recently used last
};

}  // namespace vkpick::service

#endif  // VKPICK_SERVICE_IMAGES_H
