// The two backends behind one interface: the Vulkan engine (the product) and the CPU
// reference (the oracle). Both answer the same contract (docs/conventions.md).
#ifndef VKPICK_HOST_CAST_CASTER_H
#define VKPICK_HOST_CAST_CASTER_H

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "cast/engine_client.h"
#include "cast/query.h"
#include "scene/mesh.h"
#include "shared/types.h"

namespace vkpick {

enum class Backend { vulkan, cpu };

// The names users give the backends and the accelerations (--backend, --accel; the
// service's info), in the order help lists them. Front ends map names through these.
inline constexpr std::pair<const char*, Backend> kBackendNames[] = {{"vulkan", Backend::vulkan},
                                                                    {"cpu", Backend::cpu}};
inline constexpr std::pair<const char*, Accel> kAccelNames[] = {{"bvh", Accel::bvh},
                                                                {"brute", Accel::brute}};
const char* name_of(Backend backend);
const char* name_of(Accel accel);

class Caster {
 public:
  virtual ~Caster() = default;
  // query.slots hits per pixel or ray, pixel or ray i's at i * slots.
  virtual void query_pixels(const Query& query, const gpu::View& view,
                            std::span<const glm::uvec2> pixels, std::span<gpu::Hit> hits) = 0;
  // Row-major frame pixels first .. first + hits.size() / query.slots - 1.
  virtual void query_frame(const Query& query, const gpu::View& view, uint32_t first_pixel,
                           std::span<gpu::Hit> hits) = 0;
  virtual void query_rays(const Query& query, std::span<const gpu::Ray> rays,
                          std::span<gpu::Hit> hits) = 0;
  // The nearest hits.
  void cast_pixels(const gpu::View& view, std::span<const glm::uvec2> pixels,
                   std::span<gpu::Hit> hits) {
    query_pixels(Query::nearest(), view, pixels, hits);
  }
  // Row-major frame pixels first .. first + hits.size() - 1.
  void cast_frame(const gpu::View& view, uint32_t first_pixel, std::span<gpu::Hit> hits) {
    query_frame(Query::nearest(), view, first_pixel, hits);
  }
  void cast_rays(std::span<const gpu::Ray> rays, std::span<gpu::Hit> hits) {
    query_rays(Query::nearest(), rays, hits);
  }
  // Casts against other triangles from this call on (an animated scene at another time): a
  // new engine scene on the same device, its old one destroyed first. Casters that cannot
  // (wrappers) throw std::logic_error.
  virtual void replace_triangles(std::vector<gpu::Triangle> triangles);
  // Moves a scene made by make_instanced_caster: `placements` are its instances at the
  // new time (instance_placements; the same meshes and first triangles), `mesh` the soup
  // flattened with the same world matrices. A Vulkan BVH caster moves its instances (the
  // meshes and their BVHs stay on the device); the others cast `mesh`'s triangles.
  virtual void move_to(std::span<const VkpInstance> placements, const Mesh& mesh);
  // What the device holds for the scene (memory, instances), or nothing (the CPU
  // reference).
  virtual std::optional<VkpSceneStats> scene_stats() const { return std::nullopt; }
  // What answers: the device name, or "cpu reference".
  virtual std::string describe() const = 0;
  // Validation messages seen so far (the CLI fails when any were seen).
  virtual uint32_t validation_messages() const { return 0; }
};

// Uploads the triangles once; the caster owns its copy. `accel` chooses the Vulkan
// backend's search (the CPU reference is always brute force).
std::unique_ptr<Caster> make_caster(Backend backend, const DeviceChoice& device,
                                    std::vector<gpu::Triangle> triangles, Accel accel = Accel::bvh);

// The Vulkan BVH scene of a BVH the host has built already (HostBvh): only uploaded, so
// casters made from one HostBvh, one after another on new devices, never build it again.
std::unique_ptr<Caster> make_caster_from_bvh(const DeviceChoice& device,
                                             std::shared_ptr<const HostBvh> bvh);

// A scene graph's meshes placed by instances (scene/scene_instances.h), `mesh` the soup they
// flatten to. The Vulkan backend with Accel::bvh uploads the meshes once with a two-level
// BVH over the instances; brute force and the CPU reference cast `mesh`'s triangles. All
// answer the same.
std::unique_ptr<Caster> make_instanced_caster(Backend backend, const DeviceChoice& device,
                                              const std::vector<std::vector<gpu::Triangle>>& meshes,
                                              std::span<const VkpInstance> placements,
                                              const Mesh& mesh, Accel accel = Accel::bvh);

}  // namespace vkpick

#endif  // VKPICK_HOST_CAST_CASTER_H
