// RAII over the engine's C ABI (engine/include/vkpick_engine.h): status codes become
// exceptions carrying the engine's message, handles are destroyed exactly once. The ABI's
// VkpView, VkpTriangle, VkpRay and VkpHit are the gpu:: structs of shaders/shared/types.h,
// so views, triangles, rays and hits pass through without a copy or a cast.
#ifndef VKPICK_HOST_CAST_ENGINE_CLIENT_H
#define VKPICK_HOST_CAST_ENGINE_CLIENT_H

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "shared/types.h"
#include "vkpick_engine.h"

namespace vkpick {

// A failed engine call. The status tells the CLI which exit code and hint to give.
struct EngineError : std::runtime_error {
  EngineError(VkpStatus status, const std::string& what)
      : std::runtime_error(what), status(status) {}
  VkpStatus status;
};

struct DeviceChoice {
  int index = -1;           // -1: automatic
  std::string name;         // empty: automatic; else a case-insensitive substring
  bool validation = false;  // Vulkan validation layers
};

// Reads --device / VKPICK_DEVICE and VKPICK_VALIDATION: an all-digit value is an index,
// anything else a name.
DeviceChoice device_choice_from(const std::string& device_option);

std::vector<VkpDeviceInfo> enumerate_devices(const DeviceChoice& choice);
// Validation messages of every context of this process so far, including those reported
// while devices and instances were destroyed (after their contexts could be asked).
uint32_t validation_messages_total();
std::string device_type_name(uint32_t vk_physical_device_type);

// How a scene finds the nearest triangle (VkpAccel); both answer exactly the same.
enum class Accel { bvh, brute };

class EngineScene;

// An engine object owned by the host, destroyed by its engine function.
template <typename T, void (*Destroy)(T*)>
struct EngineDestroy {
  void operator()(T* p) const { Destroy(p); }
};
template <typename T, void (*Destroy)(T*)>
using EngineHandle = std::unique_ptr<T, EngineDestroy<T, Destroy>>;

// A scene's BVH built on the host with no device (vkp_bvh_build): EngineScene uploads it
// to any context without building it again, so a device made again after a loss gets the
// scene at the cost of an upload.
class HostBvh {
 public:
  explicit HostBvh(std::span<const gpu::Triangle> triangles);
  const VkpBvh* get() const { return bvh_.get(); }

 private:
  EngineHandle<VkpBvh, vkp_bvh_destroy> bvh_;
};

class EngineContext {
 public:
  explicit EngineContext(const DeviceChoice& choice);
  VkpDeviceInfo device_info() const;
  uint32_t validation_messages() const;
  // Whether the validation layer is on, its messages counted.
  bool validation_enabled() const;
  // Whether the context takes a discrete GPU's memory paths on any device
  // (VKPICK_FORCE_STAGED): staged scene data, non-coherent mappings.
  bool force_staged() const;
  // Whether the pipelines came from the saved pipeline cache (no shader compile).
  bool pipeline_cache_warm() const;
  VkpContext* get() const { return ctx_.get(); }

 private:
  EngineHandle<VkpContext, vkp_context_destroy> ctx_;
};

class EngineScene {
 public:
  EngineScene(EngineContext& ctx, std::span<const gpu::Triangle> triangles,
              Accel accel = Accel::bvh);
  // The BVH scene of a HostBvh, uploaded (nothing built: stats().build_ms is 0).
  EngineScene(EngineContext& ctx, const HostBvh& bvh);
  // An instanced scene (a two-level BVH, docs/architecture.md "Two-level BVH
  // (instances)"): each mesh stored once, in its own space, placed by the instances; it
  // answers what the flattened soup answers (vkp_scene_create_instanced).
  EngineScene(EngineContext& ctx, std::span<const VkpMesh> meshes,
              std::span<const VkpInstance> instances, Accel accel = Accel::bvh);
  // An instanced scene's new world matrices, one per instance in order (the instances'
  // mesh and first_triangle must be the scene's): only the placements change.
  void set_instance_transforms(std::span<const VkpInstance> instances);
  // Memory, BVH build time and nodes (VkpSceneStats).
  VkpSceneStats stats() const;
  // The nearest hit, one slot a pixel or ray.
  static constexpr VkpQuery kNearest{gpu::QUERY_NEAREST, 1};
  // query.slots hits per pixel or ray (VkpQuery; hits.size() must be a multiple of
  // query.slots and, for pixels and rays, at least their count times it).
  void query_pixels(const VkpQuery& query, const gpu::View& view,
                    std::span<const glm::uvec2> pixels, std::span<gpu::Hit> hits);
  // Row-major frame pixels first_pixel .. first_pixel + hits.size() / query.slots - 1.
  void query_frame(const VkpQuery& query, const gpu::View& view, uint32_t first_pixel,
                   std::span<gpu::Hit> hits);
  void query_rays(const VkpQuery& query, std::span<const gpu::Ray> rays, std::span<gpu::Hit> hits);

 private:
  EngineHandle<VkpScene, vkp_scene_destroy> scene_;
};

}  // namespace vkpick

#endif  // VKPICK_HOST_CAST_ENGINE_CLIENT_H
