#include "service/fault_injection.h"

#include <atomic>
#include <charconv>
#include <chrono>
#include <thread>

#include "base/errors.h"
#include "base/names.h"
#include "cast/engine_client.h"

namespace vkpick::service {

// (Fault is not in the anonymous namespace: FaultPlan, declared in the header, holds one.)
enum class Fault { device_lost, device_lost_once, out_of_device_memory, slow };

struct FaultPlan {
  Fault fault{};
  unsigned long n = 0;
  std::atomic<unsigned long> count{0};
};

namespace {

class FaultyCaster final : public Caster {
 public:
  FaultyCaster(std::unique_ptr<Caster> inner, std::shared_ptr<FaultPlan> plan)
      : inner_(std::move(inner)), plan_(std::move(plan)) {}
  void query_pixels(const Query& query, const gpu::View& view, std::span<const glm::uvec2> pixels,
                    std::span<gpu::Hit> hits) override {
    before();
    inner_->query_pixels(query, view, pixels, hits);
  }
  void query_frame(const Query& query, const gpu::View& view, uint32_t first,
                   std::span<gpu::Hit> hits) override {
    before();
    inner_->query_frame(query, view, first, hits);
  }
  void query_rays(const Query& query, std::span<const gpu::Ray> rays,
                  std::span<gpu::Hit> hits) override {
    before();
    inner_->query_rays(query, rays, hits);
  }
  // Moving the scene (a moving scene's requests at their times) counts as no dispatch.
  void replace_triangles(std::vector<gpu::Triangle> triangles) override {
    inner_->replace_triangles(std::move(triangles));
  }
  void move_to(std::span<const VkpInstance> placements, const Mesh& mesh) override {
    inner_->move_to(placements, mesh);
  }
  std::string describe() const override { return inner_->describe(); }
  uint32_t validation_messages() const override { return inner_->validation_messages(); }
  std::optional<VkpSceneStats> scene_stats() const override { return inner_->scene_stats(); }

 private:
  void before() {
    const unsigned long count = ++plan_->count;
    const unsigned long n = plan_->n;
    switch (plan_->fault) {
      case Fault::slow: std::this_thread::sleep_for(std::chrono::milliseconds(n)); break;
      case Fault::device_lost:
        if (count >= n)
          throw EngineError(VKP_DEVICE_LOST, "injected fault (VKPICK_FAULT): device lost");
        break;
      case Fault::device_lost_once:
        if (count == n)
          throw EngineError(VKP_DEVICE_LOST, "injected fault (VKPICK_FAULT): device lost once");
        break;
      case Fault::out_of_device_memory:
        if (count == n)
          throw EngineError(VKP_OUT_OF_DEVICE_MEMORY,
                            "injected fault (VKPICK_FAULT): out of device memory");
        break;
    }
  }
  std::unique_ptr<Caster> inner_;
  std::shared_ptr<FaultPlan> plan_;
};

}  // namespace

std::unique_ptr<Caster> with_faults(std::unique_ptr<Caster> caster,
                                    std::shared_ptr<FaultPlan> plan) {
  if (!plan) return caster;
  return std::make_unique<FaultyCaster>(std::move(caster), std::move(plan));
}

std::shared_ptr<FaultPlan> parse_faults(const std::string& spec) {
  if (spec.empty()) return nullptr;
  const auto at = spec.find('@');
  const std::string kind = spec.substr(0, at);
  unsigned long n = 0;
  bool ok = at != std::string::npos;
  if (ok) {
    const char* b = spec.data() + at + 1;
    const char* e = spec.data() + spec.size();
    auto [p, ec] = std::from_chars(b, e, n);
    ok = ec == std::errc() && p == e && b != e;
  }
  constexpr std::pair<const char*, Fault> kFaultNames[] = {
      {"device_lost", Fault::device_lost},
      {"device_lost_once", Fault::device_lost_once},
      {"out_of_device_memory", Fault::out_of_device_memory},
      {"slow", Fault::slow}};
  const std::optional<Fault> fault = value_in(kFaultNames, kind);
  ok = ok && fault.has_value();
  if (!ok)
    throw InputError(
        "VKPICK_FAULT='" + spec +
        "': expected device_lost@N, device_lost_once@N, out_of_device_memory@N or slow@MS");
  auto plan = std::make_shared<FaultPlan>();
  plan->fault = *fault;
  plan->n = n;
  return plan;
}

}  // namespace vkpick::service
