#include "cast/caster.h"

#include "base/names.h"
#include "cast/reference.h"

#include <memory>
#include <stdexcept>

namespace vkpick {

namespace {

VkpQuery abi(const Query& query) {
  return {query.kind, query.slots};
}

class VulkanCaster final : public Caster {
 public:
  VulkanCaster(const DeviceChoice& device, std::span<const gpu::Triangle> triangles, Accel accel)
      : ctx_(device),
        scene_(std::make_unique<EngineScene>(ctx_, triangles, accel)),
        accel_(accel),
        name_(ctx_.device_info().name) {}
  // A BVH the host has built already (make_caster_from_bvh).
  VulkanCaster(const DeviceChoice& device, std::shared_ptr<const HostBvh> bvh)
      : ctx_(device),
        scene_(std::make_unique<EngineScene>(ctx_, *bvh)),
        accel_(Accel::bvh),
        name_(ctx_.device_info().name) {}
  // Instances of meshes (Accel::bvh only: make_instanced_caster).
  VulkanCaster(const DeviceChoice& device, const std::vector<std::vector<gpu::Triangle>>& meshes,
               std::span<const VkpInstance> placements)
      : ctx_(device), accel_(Accel::bvh), instanced_(true), name_(ctx_.device_info().name) {
    std::vector<VkpMesh> views;
    views.reserve(meshes.size());
    for (const auto& m : meshes) views.push_back({m.data(), static_cast<uint32_t>(m.size())});
    scene_ = std::make_unique<EngineScene>(ctx_, views, placements, Accel::bvh);
  }
  void query_pixels(const Query& query, const gpu::View& view, std::span<const glm::uvec2> pixels,
                    std::span<gpu::Hit> hits) override {
    scene().query_pixels(abi(query), view, pixels, hits);
  }
  void query_frame(const Query& query, const gpu::View& view, uint32_t first,
                   std::span<gpu::Hit> hits) override {
    scene().query_frame(abi(query), view, first, hits);
  }
  void query_rays(const Query& query, std::span<const gpu::Ray> rays,
                  std::span<gpu::Hit> hits) override {
    scene().query_rays(abi(query), rays, hits);
  }
  void replace_triangles(std::vector<gpu::Triangle> triangles) override {
    scene_.reset();  // the old scene's memory is free before the new one is made
    instanced_ = false;
    scene_ = std::make_unique<EngineScene>(ctx_, triangles, accel_);
  }
  void move_to(std::span<const VkpInstance> placements, const Mesh& mesh) override {
    if (!instanced_) return Caster::move_to(placements, mesh);
    scene().set_instance_transforms(placements);
  }
  std::string describe() const override { return name_; }
  uint32_t validation_messages() const override { return ctx_.validation_messages(); }
  std::optional<VkpSceneStats> scene_stats() const override {
    if (!scene_) return std::nullopt;
    return scene_->stats();
  }

 private:
  EngineScene& scene() {
    if (!scene_) throw std::runtime_error("the scene could not be made on the device");
    return *scene_;
  }

  EngineContext ctx_;
  std::unique_ptr<EngineScene> scene_;  // null after a failed replace_triangles
  Accel accel_;
  bool instanced_ = false;  // scene_ holds instances (make_instanced_caster)
  std::string name_;
};

class CpuCaster final : public Caster {
 public:
  explicit CpuCaster(std::vector<gpu::Triangle> triangles) : tris_(std::move(triangles)) {}
  void query_pixels(const Query& query, const gpu::View& view, std::span<const glm::uvec2> pixels,
                    std::span<gpu::Hit> hits) override {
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
  void replace_triangles(std::vector<gpu::Triangle> triangles) override {
    tris_ = std::move(triangles);
  }
  std::string describe() const override { return "cpu reference"; }

 private:
  std::vector<gpu::Triangle> tris_;
};

}  // namespace

void Caster::replace_triangles(std::vector<gpu::Triangle>) {
  throw std::logic_error(describe() + ": this caster cannot change its triangles");
}

void Caster::move_to(std::span<const VkpInstance>, const Mesh& mesh) {
  replace_triangles(to_gpu_triangles(mesh));
}

const char* name_of(Backend backend) {
  return name_in(kBackendNames, backend);
}
const char* name_of(Accel accel) {
  return name_in(kAccelNames, accel);
}

std::unique_ptr<Caster> make_caster(Backend backend, const DeviceChoice& device,
                                    std::vector<gpu::Triangle> triangles, Accel accel) {
  if (backend == Backend::cpu) return std::make_unique<CpuCaster>(std::move(triangles));
  return std::make_unique<VulkanCaster>(device, triangles, accel);
}

std::unique_ptr<Caster> make_caster_from_bvh(const DeviceChoice& device,
                                             std::shared_ptr<const HostBvh> bvh) {
  return std::make_unique<VulkanCaster>(device, std::move(bvh));
}

std::unique_ptr<Caster> make_instanced_caster(Backend backend, const DeviceChoice& device,
                                              const std::vector<std::vector<gpu::Triangle>>& meshes,
                                              std::span<const VkpInstance> placements,
                                              const Mesh& mesh, Accel accel) {
  if (backend == Backend::vulkan && accel == Accel::bvh)
    return std::make_unique<VulkanCaster>(device, meshes, placements);
  return make_caster(backend, device, to_gpu_triangles(mesh), accel);
}

}  // namespace vkpick
