// The pictures of a frame, for people: `ids` (a false colour per triangle), `objects` (per
// object), `depth` (eye depth normalised over [n, f], 16-bit grey, near is bright, a miss
// is 0) and `shaded` (the object's colour lit by a headlight from the geometric normal).
// Rows arrive a tile at a time and are streamed to PNG files (or memory, for the service); colours
// depend only on ids, so they are stable across frames.
#ifndef VKPICK_HOST_FRAME_IMAGES_H
#define VKPICK_HOST_FRAME_IMAGES_H

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "io/png_writer.h"
#include "scene/mesh.h"
#include "shared/types.h"

namespace vkpick {

enum class ImageKind { ids, objects, depth, shaded };
inline constexpr ImageKind kImageKinds[] = {ImageKind::ids, ImageKind::objects, ImageKind::depth,
                                            ImageKind::shaded};

// A comma-separated list of kinds ("ids,depth"; "all" for every kind; "" for none); duplicates are
// dropped and the result is in the order above. Throws InputError naming an unknown kind.
std::vector<ImageKind> parse_image_kinds(const std::string& list);
std::string image_kind_name(ImageKind kind);  // "ids", ...
std::string image_suffix(ImageKind kind);     // ".ids.png", ...

// What the pictures need from the mesh, computed once for all frames.
struct ImageScene {
  ImageScene(const Mesh& mesh, std::span<const ImageKind> kinds);
  const Mesh& mesh;
  std::vector<glm::vec3> normals;  // geometric normals, when `shaded` is wanted
};

// The pictures of one frame, written as its rows arrive (top row first).
class FrameImages {
 public:
  FrameImages(const ImageScene& scene, const gpu::View& view, std::span<const ImageKind> kinds,
              std::span<const std::string> paths);
  // The same pictures into memory, pngs[i] for kinds[i] (complete once commit returns).
  FrameImages(const ImageScene& scene, const gpu::View& view, std::span<const ImageKind> kinds,
              std::span<std::vector<std::uint8_t>* const> pngs);
  // Rows row0 .. row0 + hits.size() / width - 1 of the frame, row-major.
  void add_rows(std::uint32_t row0, std::span<const gpu::Hit> hits);
  void commit();

 private:
  const ImageScene& scene_;
  gpu::View view_;
  std::vector<ImageKind> kinds_;
  std::vector<std::unique_ptr<PngWriter>> writers_;
  std::vector<std::uint8_t> row_;
};

}  // namespace vkpick

#endif  // VKPICK_HOST_FRAME_IMAGES_H
