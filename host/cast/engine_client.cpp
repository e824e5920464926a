#include "cast/engine_client.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>

namespace vkpick {

namespace {

void check(VkpStatus status, const char* what) {
  if (status == VKP_OK) return;
  std::string msg = vkp_last_error();
  if (msg.empty()) msg = "status " + std::to_string(static_cast<int>(status));
  throw EngineError(status, std::string(what) + ": " + msg);
}

VkpContextDesc to_desc(const DeviceChoice& choice) {
  VkpContextDesc desc{};
  desc.device_index = choice.index;
  desc.device_name = choice.name.empty() ? nullptr : choice.name.c_str();
  desc.validation = choice.validation ? 1u : 0u;
  return desc;
}

uint32_t checked_count(size_t n) {
  if (n > UINT32_MAX) throw EngineError(VKP_TOO_LARGE, "too many rays in one call");
  return static_cast<uint32_t>(n);
}

}  // namespace

DeviceChoice device_choice_from(const std::string& device_option) {
  DeviceChoice choice;
  std::string value = device_option;
  if (value.empty()) {
    if (const char* env = std::getenv("VKPICK_DEVICE")) value = env;
  }
  if (!value.empty()) {
    bool digits =
        std::all_of(value.begin(), value.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (digits && value.size() < 9) {
      choice.index = std::stoi(value);
    } else {
      choice.name = value;
    }
  }
  const char* validation = std::getenv("VKPICK_VALIDATION");
  choice.validation =
      validation && std::strcmp(validation, "") != 0 && std::strcmp(validation, "0") != 0;
  return choice;
}

std::vector<VkpDeviceInfo> enumerate_devices(const DeviceChoice& choice) {
  VkpContextDesc desc = to_desc(choice);
  uint32_t count = 0;
  check(vkp_enumerate_devices(&desc, nullptr, 0, &count), "listing Vulkan devices");
  std::vector<VkpDeviceInfo> devices(count);
  check(vkp_enumerate_devices(&desc, devices.data(), count, &count), "listing Vulkan devices");
  devices.resize(std::min<size_t>(count, devices.size()));
  return devices;
}

std::string device_type_name(uint32_t type) {
  switch (type) {
    case 1: return "integrated";
    case 2: return "discrete";
    case 3: return "virtual";
    case 4: return "cpu";
    default: return "other";
  }
}

EngineContext::EngineContext(const DeviceChoice& choice) {
  VkpContextDesc desc = to_desc(choice);
  VkpContext* ctx = nullptr;
  check(vkp_context_create(&desc, &ctx), "starting Vulkan");
  ctx_.reset(ctx);
}

VkpDeviceInfo EngineContext::device_info() const {
  VkpDeviceInfo info{};
  check(vkp_context_device_info(ctx_.get(), &info), "reading the device");
  return info;
}

uint32_t EngineContext::validation_messages() const {
  return vkp_context_validation_messages(ctx_.get());
}

bool EngineContext::validation_enabled() const {
  return vkp_context_validation_enabled(ctx_.get()) != 0;
}

bool EngineContext::force_staged() const {
  return vkp_context_force_staged(ctx_.get()) != 0;
}

uint32_t validation_messages_total() {
  return vkp_validation_messages_total();
}

bool EngineContext::pipeline_cache_warm() const {
  return vkp_context_pipeline_cache_warm(ctx_.get()) != 0;
}

EngineScene::EngineScene(EngineContext& ctx, std::span<const gpu::Triangle> triangles,
                         Accel accel) {
  VkpSceneDesc desc{};
  desc.accel = accel == Accel::brute ? VKP_ACCEL_BRUTE : VKP_ACCEL_BVH;
  VkpScene* scene = nullptr;
  check(
      vkp_scene_create(ctx.get(), &desc, triangles.data(), checked_count(triangles.size()), &scene),
      "uploading the mesh");
  scene_.reset(scene);
}

HostBvh::HostBvh(std::span<const gpu::Triangle> triangles) {
  VkpBvh* bvh = nullptr;
  check(vkp_bvh_build(triangles.data(), checked_count(triangles.size()), &bvh), "building the BVH");
  bvh_.reset(bvh);
}

EngineScene::EngineScene(EngineContext& ctx, const HostBvh& bvh) {
  VkpScene* scene = nullptr;
  check(vkp_scene_create_from_bvh(ctx.get(), bvh.get(), &scene), "uploading the BVH");
  scene_.reset(scene);
}

EngineScene::EngineScene(EngineContext& ctx, std::span<const VkpMesh> meshes,
                         std::span<const VkpInstance> instances, Accel accel) {
  VkpScene* scene = nullptr;
  check(vkp_scene_create_instanced(ctx.get(), meshes.data(), checked_count(meshes.size()),
                                   instances.data(), checked_count(instances.size()),
                                   accel == Accel::brute ? VKP_ACCEL_BRUTE : VKP_ACCEL_BVH, &scene),
        "uploading the instanced scene");
  scene_.reset(scene);
}

void EngineScene::set_instance_transforms(std::span<const VkpInstance> instances) {
  std::vector<double> worlds;
  worlds.reserve(instances.size() * 12);
  for (const VkpInstance& i : instances) worlds.insert(worlds.end(), i.world, i.world + 12);
  check(vkp_scene_set_instance_transforms(scene_.get(), worlds.data(),
                                          checked_count(instances.size())),
        "moving the instances");
}

VkpSceneStats EngineScene::stats() const {
  VkpSceneStats stats{};
  check(vkp_scene_stats(scene_.get(), &stats), "reading the scene's figures");
  return stats;
}

void EngineScene::query_pixels(const VkpQuery& query, const gpu::View& view,
                               std::span<const glm::uvec2> pixels, std::span<gpu::Hit> hits) {
  if (hits.size() < pixels.size() * query.slots)
    throw std::logic_error("query_pixels: hit span too small");
  if (pixels.empty()) return;
  static_assert(sizeof(glm::uvec2) == 2 * sizeof(uint32_t));
  check(vkp_query_pixels(scene_.get(), &query, &view,
                         reinterpret_cast<const uint32_t*>(pixels.data()),
                         checked_count(pixels.size()), hits.data()),
        "casting pixel rays");
}

void EngineScene::query_frame(const VkpQuery& query, const gpu::View& view, uint32_t first_pixel,
                              std::span<gpu::Hit> hits) {
  if (query.slots == 0 || hits.size() % query.slots != 0)
    throw std::logic_error("query_frame: hit span not a whole number of answers");
  if (hits.empty()) return;
  check(vkp_query_frame(scene_.get(), &query, &view, first_pixel,
                        checked_count(hits.size() / query.slots), hits.data()),
        "casting a frame");
}

void EngineScene::query_rays(const VkpQuery& query, std::span<const gpu::Ray> rays,
                             std::span<gpu::Hit> hits) {
  if (hits.size() < rays.size() * query.slots)
    throw std::logic_error("query_rays: hit span too small");
  if (rays.empty()) return;
  check(vkp_query_rays(scene_.get(), &query, rays.data(), checked_count(rays.size()), hits.data()),
        "casting rays");
}

}  // namespace vkpick
