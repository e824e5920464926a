#include "core/caster.h"

#include "core/reference.h"

namespace vkpick {

namespace {

template <class E, std::size_t N>
const char* name_in(const std::pair<const char*, E> (&names)[N], E value) {
  for (const auto& [name, v] : names)
    if (v == value) return name;
  return "?";
}

VkpQuery abi(const Query& query) { return {query.kind, query.slots}; }

class VulkanCaster final : public Caster {
 public:
  VulkanCaster(const DeviceChoice& device, std::span<const gpu::Triangle> triangles,
               Accel accel)
      : ctx_(device), scene_(ctx_, triangles, accel), name_(ctx_.device_info().name) {}
  void query_pixels(const Query& query, const gpu::View& view,
                    std::span<const glm::uvec2> pixels, std::span<gpu::Hit> hits) override {
    scene_.query_pixels(abi(query), view, pixels, hits);
  }
  void query_frame(const Query& query, const gpu::View& view, uint32_t first,
                   std::span<gpu::Hit> hits) override {
    scene_.query_frame(abi(query), view, first, hits);
  }
  void query_rays(const Query& query, std::span<const gpu::Ray> rays,
                  std::span<gpu::Hit> hits) override {
    scene_.query_rays(abi(query), rays, hits);
  }
  std::string describe() const override { return name_; }
  uint32_t validation_messages() const override { return ctx_.validation_messages(); }

 private:
  EngineContext ctx_;
  EngineScene scene_;
  std::string name_;
};

class CpuCaster final : public Caster {
 public:
  explicit CpuCaster(std::vector<gpu::Triangle> triangles) : tris_(std::move(triangles)) {}
  void query_pixels(const Query& query, const gpu::View& view,
                    std::span<const glm::uvec2> pixels, std::span<gpu::Hit> hits) override {
    reference_query_pixels(tris_, query, view, pixels, hits.first(pixels.size() * query.slots));
  }
  void query_frame(const Query& query, const gpu::View& view, uint32_t first,
                   std::span<gpu::Hit> hits) override {
    std::vector<glm::uvec2> pixels(hits.size() / query.slots);
    for (size_t i = 0; i < pixels.size(); ++i) {
      uint64_t k = first + i;
      pixels[i] = glm::uvec2(k % view.size.x, k / view.size.x);
    }
    reference_query_pixels(tris_, query, view, pixels, hits);
  }
  void query_rays(const Query& query, std::span<const gpu::Ray> rays,
                  std::span<gpu::Hit> hits) override {
    reference_query_rays(tris_, query, rays, hits.first(rays.size() * query.slots));
  }
  std::string describe() const override { return "cpu reference"; }

 private:
  std::vector<gpu::Triangle> tris_;
};

}  // namespace

const char* name_of(Backend backend) { return name_in(kBackendNames, backend); }
const char* name_of(Accel accel) { return name_in(kAccelNames, accel); }

std::unique_ptr<Caster> make_caster(Backend backend, const DeviceChoice& device,
                                    std::vector<gpu::Triangle> triangles, Accel accel) {
  if (backend == Backend::cpu) return std::make_unique<CpuCaster>(std::move(triangles));
  return std::make_unique<VulkanCaster>(device, triangles, accel);
}

}  // namespace vkpick
