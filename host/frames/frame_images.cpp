#include "frames/frame_images.h"

#include <algorithm>
#include <cmath>

#include "base/errors.h"
#include "frames/false_color.h"
#include "shared/raytrace.h"

namespace vkpick {

namespace {

PngFormat format_of(ImageKind kind) {
  return kind == ImageKind::depth ? PngFormat::gray16 : PngFormat::rgb8;
}

void put_rgb(std::uint8_t* p, const Rgb8& c) {
  p[0] = c[0];
  p[1] = c[1];
  p[2] = c[2];
}

}  // namespace

std::string image_kind_name(ImageKind kind) {
  switch (kind) {
    case ImageKind::ids: return "ids";
    case ImageKind::objects: return "objects";
    case ImageKind::depth: return "depth";
    case ImageKind::shaded: return "shaded";
  }
  return "?";
}

std::string image_suffix(ImageKind kind) {
  // Appended rather than "." + name: gcc 12 at -O3 warns falsely (-Wrestrict) on
  // operator+(const char*, std::string&&).
  std::string s(".");
  s += image_kind_name(kind);
  s += ".png";
  return s;
}

std::vector<ImageKind> parse_image_kinds(const std::string& list) {
  if (list.empty()) return {};
  std::vector<bool> wanted(std::size(kImageKinds), false);
  std::size_t start = 0;
  while (start <= list.size()) {
    const std::size_t comma = std::min(list.find(',', start), list.size());
    const std::string name = list.substr(start, comma - start);
    bool known = false;
    for (std::size_t i = 0; i < std::size(kImageKinds); ++i) {
      if (name == image_kind_name(kImageKinds[i]) || name == "all") {
        wanted[i] = true;
        known = true;
      }
    }
    if (!known)
      throw InputError("unknown --images kind '" + name +
                       "' (use a comma-separated list of "
                       "ids, objects, depth, shaded, or all)");
    start = comma + 1;
  }
  std::vector<ImageKind> kinds;
  for (std::size_t i = 0; i < std::size(kImageKinds); ++i)
    if (wanted[i]) kinds.push_back(kImageKinds[i]);
  return kinds;
}

ImageScene::ImageScene(const Mesh& m, std::span<const ImageKind> kinds) : mesh(m) {
  if (std::find(kinds.begin(), kinds.end(), ImageKind::shaded) != kinds.end()) {
    normals.resize(mesh.triangles.size());
    for (std::uint32_t i = 0; i < normals.size(); ++i) normals[i] = geometric_normal(mesh, i);
  }
}

FrameImages::FrameImages(const ImageScene& scene, const gpu::View& view,
                         std::span<const ImageKind> kinds, std::span<const std::string> paths)
    : scene_(scene), view_(view), kinds_(kinds.begin(), kinds.end()) {
  for (std::size_t i = 0; i < kinds_.size(); ++i)
    writers_.push_back(
        std::make_unique<PngWriter>(paths[i], view.size.x, view.size.y, format_of(kinds_[i])));
  row_.resize(std::size_t(view.size.x) * 3);
}

FrameImages::FrameImages(const ImageScene& scene, const gpu::View& view,
                         std::span<const ImageKind> kinds,
                         std::span<std::vector<std::uint8_t>* const> pngs)
    : scene_(scene), view_(view), kinds_(kinds.begin(), kinds.end()) {
  for (std::size_t i = 0; i < kinds_.size(); ++i)
    writers_.push_back(
        std::make_unique<PngWriter>(*pngs[i], view.size.x, view.size.y, format_of(kinds_[i])));
  row_.resize(std::size_t(view.size.x) * 3);
}

void FrameImages::add_rows(std::uint32_t row0, std::span<const gpu::Hit> hits) {
  const std::uint32_t w = view_.size.x;
  const float n = view_.depth.x, f = view_.depth.y;
  const auto& objects = scene_.mesh.triangle_object;
  for (std::size_t k = 0; k < kinds_.size(); ++k) {
    const ImageKind kind = kinds_[k];
    for (std::size_t r = 0; r * w < hits.size(); ++r) {
      const gpu::Hit* row = hits.data() + r * w;
      const std::uint32_t yp = row0 + static_cast<std::uint32_t>(r);
      std::uint8_t* out = row_.data();
      for (std::uint32_t xp = 0; xp < w; ++xp) {
        const gpu::Hit& h = row[xp];
        const bool hit = h.prim >= 0;
        const auto prim = static_cast<std::uint32_t>(h.prim);
        switch (kind) {
          case ImageKind::ids:
            put_rgb(out + 3 * xp, hit ? id_color(ColorFamily::triangle, prim) : kMissColor);
            break;
          case ImageKind::objects:
            put_rgb(out + 3 * xp, hit ? id_color(ColorFamily::object, objects[prim]) : kMissColor);
            break;
          case ImageKind::depth: {
            std::uint16_t v = 0;
            if (hit) {
              glm::vec3 o, d;
              float depth_scale = 0;
              gpu::pixel_ray(view_, xp, yp, o, d, depth_scale);
              const float u = std::clamp((h.t * depth_scale - n) / (f - n), 0.0f, 1.0f);
              // 1 .. 65535: near is bright, and no hit is ever drawn as a miss.
              v = static_cast<std::uint16_t>(1 + std::lround((1.0f - u) * 65534.0f));
            }
            out[2 * xp] = static_cast<std::uint8_t>(v >> 8);
            out[2 * xp + 1] = static_cast<std::uint8_t>(v & 0xff);
            break;
          }
          case ImageKind::shaded: {
            Rgb8 c = kMissColor;
            if (hit) {
              glm::vec3 o, d;
              float depth_scale = 0;
              gpu::pixel_ray(view_, xp, yp, o, d, depth_scale);
              // A headlight: both faces count, so the absolute cosine.
              const float light = 0.25f + 0.75f * std::abs(glm::dot(scene_.normals[prim], d));
              c = id_color(ColorFamily::object, objects[prim]);
              for (auto& ch : c) ch = static_cast<std::uint8_t>(std::lround(ch * light));
            }
            put_rgb(out + 3 * xp, c);
            break;
          }
        }
      }
      writers_[k]->write_row(
          std::span(row_.data(), std::size_t(w) * png_bytes_per_pixel(format_of(kind))));
    }
  }
}

void FrameImages::commit() {
  for (auto& w : writers_) w->commit();
}

}  // namespace vkpick
