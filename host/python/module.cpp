// `vkpick._vkpick`, the native half of the Python package (python/vkpick/): a third front
// end over the request layer (requests/requests.h, requests/executors.h), beside the CLI and the
// service. It maps arrays onto requests, runs them through the same validators and
// executors, and hands back arrays; python/vkpick/__init__.py shapes the public API
// (docs/python.md). InputError becomes ValueError, everything else RuntimeError (MemoryError
// for host memory); the GIL is released while a request runs, and a scene casts one request
// at a time (its mutex), so a Scene may be shared between threads.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <sys/mman.h>

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/unique_ptr.h>
#include <nanobind/stl/vector.h>

#include "base/errors.h"
#include "base/names.h"
#include "base/parallel.h"
#include "cast/caster.h"
#include "cast/scene_caster.h"
#include "frames/frame_executor.h"
#include "frames/frame_images.h"
#include "frames/frame_schedule.h"
#include "frames/frames.h"
#include "load/builtin_scenes.h"
#include "load/open_scene.h"
#include "requests/executors.h"
#include "requests/mesh_info.h"
#include "requests/pick_output.h"
#include "requests/requests.h"
#include "scene/camera.h"
#include "scene/mesh.h"
#include "shared/raytrace.h"
#include "version.h"

namespace nb = nanobind;

namespace vkpick::python {

namespace {

constexpr std::uint32_t kInvalidId = std::numeric_limits<std::uint32_t>::max();

// A C-order CPU array of a fixed element type, any shape checked by the caller.
template <class T, class Shape>
using In = nb::ndarray<const T, Shape, nb::c_contig, nb::device::cpu>;

// Host memory for a large output array, uninitialised (every element is written) and, past
// 2 MiB, asked for in transparent huge pages: fresh memory costs a page fault per page,
// and with 4 KiB pages that costs as much as the cast of a frame of primary rays.
template <class T>
struct OutBuffer {
  explicit OutBuffer(std::size_t count) {
    constexpr std::size_t kHuge = std::size_t{2} << 20;
    const std::size_t bytes = std::max<std::size_t>(count * sizeof(T), 1);
    if (bytes >= kHuge) {
      const std::size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
      data = static_cast<T*>(std::aligned_alloc(kHuge, rounded));
      if (data) madvise(data, rounded, MADV_HUGEPAGE);
    } else {
      data = static_cast<T*>(std::malloc(bytes));
    }
    if (!data) throw std::bad_alloc();
  }
  OutBuffer(const OutBuffer&) = delete;
  OutBuffer& operator=(const OutBuffer&) = delete;
  ~OutBuffer() { std::free(data); }
  T& operator[](std::size_t i) { return data[i]; }

  // A numpy array taking over the memory, of elements V (T, or the bytes of the Ts).
  template <class V = T>
  nb::ndarray<nb::numpy, V> release(std::vector<size_t> shape) {
    void* p = std::exchange(data, nullptr);
    nb::capsule owner(p, [](void* q) noexcept { std::free(q); });
    return nb::ndarray<nb::numpy, V>(p, shape.size(), shape.data(), owner);
  }

  T* data = nullptr;
};

// A new numpy array owning `values` (moved to the heap, freed with the array).
template <class T>
nb::ndarray<nb::numpy, T> owned_array(std::vector<T> values, std::vector<size_t> shape) {
  auto* heap = new std::vector<T>(std::move(values));
  nb::capsule owner(heap, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
  return nb::ndarray<nb::numpy, T>(heap->data(), shape.size(), shape.data(), owner);
}

Backend backend_named(const std::string& name) {
  if (const auto backend = value_in(kBackendNames, name)) return *backend;
  throw InputError("unknown backend '" + name + "': expected vulkan or cpu");
}

Accel accel_named(const std::string& name) {
  if (const auto accel = value_in(kAccelNames, name)) return *accel;
  throw InputError("unknown accel '" + name + "': expected bvh or brute");
}

CameraSpec camera_from_json(const std::string& text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(std::string("camera: not JSON: ") + e.what());
  }
  return parse_camera(j, "camera");
}

// One sink for one frame: its rows copied into a (height x width) hit buffer.
class MemorySink final : public FrameSink {
 public:
  MemorySink(gpu::Hit* out, std::uint32_t width) : out_(out), width_(width) {}
  void write_rows(std::uint32_t row0, std::span<const gpu::Hit> hits) override {
    std::copy(hits.begin(), hits.end(), out_ + std::size_t{row0} * width_);
  }
  void commit(const FrameStats&) override {}

 private:
  gpu::Hit* out_;
  std::uint32_t width_;
};

class Scene {
 public:
  // `setup` as open_mesh gives it: a static mesh, or a scene whose triangles move, cast at
  // each request's time (move_to).
  Scene(SceneSetup setup, const std::string& backend, const std::string& accel,
        const std::string& device)
      : setup_(std::move(setup)), mesh_(setup_.mesh) {
    if (setup_.camera_origin == SceneSetup::CameraOrigin::builtin) builtin_camera_ = setup_.camera;
    camera_ = camera_for(setup_.mesh, builtin_camera_);
    const Backend b = backend_named(backend);
    const Accel a = accel_named(accel);
    nb::gil_scoped_release release;
    caster_ = make_scene_caster(b, device_choice_from(device), a, setup_, 0.0, mesh_);
  }

  // `animation` as the CLI's --animation: "" the default (choose_animation); "all"; an
  // index or a name; "none" the rest pose.
  static std::unique_ptr<Scene> load(const std::string& spec, const std::string& backend,
                                     const std::string& accel, const std::string& device,
                                     const std::string& animation) {
    SceneSetup setup = open_mesh(spec, animation);
    setup.drop_unneeded_graph();
    return std::make_unique<Scene>(std::move(setup), backend, accel, device);
  }

  // The camera the CLI uses without --camera: a builtin scene's own (given), else the
  // mesh's default camera; none for a mesh too large for a camera in float.
  static std::optional<CameraSpec> camera_for(const Mesh& mesh, std::optional<CameraSpec> given) {
    if (given) return given;
    try {
      return default_camera(mesh);
    } catch (const InputError&) {
      return std::nullopt;
    }
  }

  static std::unique_ptr<Scene> from_arrays(
      In<float, nb::shape<-1, 3>> vertices, In<std::uint32_t, nb::shape<-1, 3>> triangles,
      std::optional<In<std::uint32_t, nb::ndim<1>>> object_ids,
      std::vector<std::string> object_names, const std::string& backend, const std::string& accel,
      const std::string& device) {
    Mesh mesh;
    mesh.source = "arrays";
    const float* v = vertices.data();
    mesh.vertices.resize(vertices.shape(0));
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
      mesh.vertices[i] = {v[3 * i], v[3 * i + 1], v[3 * i + 2]};
    const std::uint32_t* t = triangles.data();
    mesh.triangles.resize(triangles.shape(0));
    for (std::size_t i = 0; i < mesh.triangles.size(); ++i)
      mesh.triangles[i] = {t[3 * i], t[3 * i + 1], t[3 * i + 2]};
    if (object_ids) {
      if (object_ids->shape(0) != mesh.triangles.size())
        throw InputError("object_ids has " + std::to_string(object_ids->shape(0)) +
                         " entries for " + std::to_string(mesh.triangles.size()) + " triangles");
      mesh.triangle_object.assign(object_ids->data(), object_ids->data() + object_ids->shape(0));
    } else {
      mesh.triangle_object.assign(mesh.triangles.size(), 0);
    }
    std::uint32_t objects = 0;
    for (std::uint32_t id : mesh.triangle_object) objects = std::max(objects, id + 1);
    if (object_names.empty()) {
      for (std::uint32_t i = 0; i < std::max<std::uint32_t>(objects, 1); ++i)
        object_names.push_back(i == 0 && !object_ids ? "mesh" : "object_" + std::to_string(i));
    } else if (object_names.size() < objects) {
      throw InputError("object_ids name object " + std::to_string(objects - 1) + " but only " +
                       std::to_string(object_names.size()) + " object_names are given");
    }
    mesh.object_names = std::move(object_names);
    validate_mesh(mesh);
    SceneSetup setup;
    setup.mesh = std::move(mesh);
    setup.camera_origin = SceneSetup::CameraOrigin::mesh_default;
    return std::make_unique<Scene>(std::move(setup), backend, accel, device);
  }

  // The camera without a camera file (camera_to_json), or None.
  std::optional<std::string> camera_json() const {
    if (!camera_) return std::nullopt;
    return camera_to_json(*camera_).dump();
  }

  // Open3D's RaycastingScene.cast_rays arrays, plus the points, for N rays: one hit per ray
  // for the nearest (hits ""), else the K columns of a list ("K", or "all" with max_hits
  // columns; misses after the last hit) and whether max_hits cut each list.
  using Floats = nb::ndarray<nb::numpy, float>;
  using Ids = nb::ndarray<nb::numpy, std::uint32_t>;
  using Flags = nb::ndarray<nb::numpy, std::uint8_t>;
  // t_hit, primitive_ids, geometry_ids, primitive_uvs, primitive_normals, points, truncated.
  using CastArrays = std::tuple<Floats, Ids, Ids, Floats, Floats, Floats, Flags>;
  CastArrays cast_rays(In<float, nb::shape<-1, 6>> rays, float tmin, float tmax,
                       const std::string& hits_text, std::uint32_t max_hits, double time) {
    const std::size_t n = rays.shape(0);
    const HitsSpec spec = hits_text.empty() ? HitsSpec{} : parse_hits(hits_text, max_hits, "hits");
    const std::size_t columns = spec.mode == HitsSpec::Mode::all ? spec.max_hits : spec.k;
    const std::size_t slots = spec.query().slots;
    const std::size_t m = n * columns;
    OutBuffer<float> t_hit(m), uvs(2 * m), normals(3 * m), points(3 * m);
    OutBuffer<std::uint32_t> prims(m), geometry(m);
    OutBuffer<std::uint8_t> truncated(n);
    {
      nb::gil_scoped_release release;
      std::lock_guard lock(mu_);
      std::vector<gpu::Hit>& hits = hit_scratch_;
      move_to(time);
      cast_into(rays, tmin, tmax, spec, hits);
      const float nan = std::numeric_limits<float>::quiet_NaN();
      // Each ray writes only its own elements: the rays split over the cores.
      parallel_for(
          n, 0,
          [&](std::size_t i) {
            const std::span<const gpu::Hit> mine =
                std::span<const gpu::Hit>(hits).subspan(i * slots, slots);
            const RayHits list = spec.lists() ? ray_hits(spec, mine)
                                              : RayHits{mine.first(mine[0].prim >= 0 ? 1 : 0)};
            truncated[i] = list.truncated;
            for (std::size_t c = 0; c < columns; ++c) {
              const std::size_t o = i * columns + c;
              if (c >= list.hits.size()) {
                t_hit[o] = std::numeric_limits<float>::infinity();
                prims[o] = geometry[o] = kInvalidId;
                uvs[2 * o] = uvs[2 * o + 1] = 0.0f;  // as Open3D's
                for (int k = 0; k < 3; ++k) {
                  normals[3 * o + k] = 0.0f;
                  points[3 * o + k] = nan;
                }
                continue;
              }
              const gpu::Hit& h = list.hits[c];
              const HitDetail d = hit_detail(mesh_, h);
              t_hit[o] = h.t;
              prims[o] = static_cast<std::uint32_t>(h.prim);
              geometry[o] = d.object;
              uvs[2 * o] = h.a;
              uvs[2 * o + 1] = h.b;
              for (int k = 0; k < 3; ++k) {
                normals[3 * o + k] = d.normal[k];
                points[3 * o + k] = d.point[k];
              }
            }
          },
          kParallelRays);
    }
    return std::make_tuple(t_hit.release({m}), prims.release({m}), geometry.release({m}),
                           uvs.release({m, 2}), normals.release({m, 3}), points.release({m, 3}),
                           truncated.release({n}));
  }

  // Open3D's RaycastingScene.test_occlusions: 1 where something is hit in [tmin, tmax].
  nb::ndarray<nb::numpy, std::uint8_t> test_occlusions(In<float, nb::shape<-1, 6>> rays, float tmin,
                                                       float tmax, double time) {
    const std::size_t n = rays.shape(0);
    OutBuffer<std::uint8_t> occluded(n);
    {
      nb::gil_scoped_release release;
      std::lock_guard lock(mu_);
      std::vector<gpu::Hit>& hits = hit_scratch_;
      move_to(time);
      cast_into(rays, tmin, tmax, HitsSpec::any(), hits);
      for (std::size_t i = 0; i < n; ++i) occluded[i] = hits[i].prim >= 0;
    }
    return occluded.release({n});
  }

  // `vkpick pick`'s JSON records, one string each.
  std::vector<std::string> pick(const std::string& camera_text, double time,
                                In<std::uint32_t, nb::shape<-1, 2>> pixels,
                                const std::string& hits_text, std::uint32_t max_hits) {
    const CameraSpec camera = camera_from_json(camera_text);
    PickRequest request{time, {}, {}};
    if (!hits_text.empty()) request.hits = parse_hits(hits_text, max_hits, "hits");
    request.pixels.resize(pixels.shape(0));
    for (std::size_t i = 0; i < request.pixels.size(); ++i)
      request.pixels[i] = {pixels.data()[2 * i], pixels.data()[2 * i + 1]};
    std::vector<std::string> out;
    nb::gil_scoped_release release;
    const gpu::View view = validate(request, camera);
    std::vector<gpu::Hit> hits(request.pixels.size() * request.hits.query().slots);
    std::lock_guard lock(mu_);  // also for mesh_, the scene at `time`
    move_to(time);
    execute(*caster_, view, request, hits);
    check_validation();
    for (const PickRecord& rec : pick_records(view, request, hits))
      out.push_back(pick_to_json(mesh_, rec).dump());
    return out;
  }

  // `vkpick select`'s JSON object. A rect is (x0, y0, x1, y1); a polygon its vertices.
  std::string select(const std::string& camera_text, double time,
                     std::optional<std::vector<std::int64_t>> rect,
                     std::optional<In<double, nb::shape<-1, 2>>> polygon, bool through,
                     std::uint32_t max_hits) {
    const CameraSpec camera = camera_from_json(camera_text);
    SelectRequest request{time, {}};
    request.through = through;
    request.max_hits = max_hits;
    if (rect.has_value() == polygon.has_value())
      throw InputError("give exactly one of rect and polygon");
    if (rect) {
      if (rect->size() != 4) throw InputError("rect: expected (x0, y0, x1, y1)");
      request.region = SelectRequest::Rect{(*rect)[0], (*rect)[1], (*rect)[2], (*rect)[3]};
    } else {
      SelectRequest::Polygon vertices(polygon->shape(0));
      for (std::size_t i = 0; i < vertices.size(); ++i)
        vertices[i] = {polygon->data()[2 * i], polygon->data()[2 * i + 1]};
      request.region = std::move(vertices);
    }
    nb::gil_scoped_release release;
    const SelectArea area = validate(request, camera);
    std::lock_guard lock(mu_);  // also for mesh_, the scene at `time`
    move_to(time);
    const Selection selection = execute(*caster_, area, request, mesh_.triangle_object);
    check_validation();
    return selection_to_json(mesh_, selection).dump();
  }

  // One frame's hits, row-major, as the bytes `vkpick frames` writes (gpu::Hit records).
  nb::ndarray<nb::numpy, std::uint8_t> frame(const std::string& camera_text, double time) {
    const CameraSpec camera = camera_from_json(camera_text);
    const std::size_t pixels = std::size_t{camera.width} * camera.height;
    OutBuffer<gpu::Hit> hits(pixels);
    {
      nb::gil_scoped_release release;
      const gpu::View view = validate(FrameRequest{time}, camera);
      FrameWork work;
      work.count = 1;
      work.size = {camera.width, camera.height};
      work.view = [&](std::size_t) { return view; };
      work.open = [&](std::size_t, const gpu::View&) {
        return std::make_unique<MemorySink>(hits.data, camera.width);
      };
      std::lock_guard lock(mu_);
      move_to(time);
      execute_frames(*caster_, kDefaultTilePixels, work);
      check_validation();
    }
    return hits.release<std::uint8_t>({camera.height, camera.width, sizeof(gpu::Hit)});
  }

  // The frames `indices` of the animation at `fps`, written into `out` (which must exist)
  // exactly as `vkpick frames` writes them (NPY files and pictures; no manifest).
  // Returns the file names written, per frame.
  std::vector<std::vector<std::string>> render_frames(const std::string& camera_text, double fps,
                                                      std::vector<std::uint64_t> indices,
                                                      const std::string& out,
                                                      const std::string& images) {
    const CameraSpec camera = setup_.frames_camera(camera_from_json(camera_text));
    const std::uint64_t count = animation_frame_count(camera, fps);
    for (std::uint64_t k : indices)
      if (k >= count)
        throw InputError("frame " + std::to_string(k) + " is outside the animation's " +
                         std::to_string(count) + " frames");
    if (!std::filesystem::is_directory(out)) throw InputError("out '" + out + "' is not a folder");
    FramesConfig config{out, parse_image_kinds(images)};
    std::vector<std::vector<std::string>> written(indices.size());
    nb::gil_scoped_release release;
    std::lock_guard lock(mu_);
    std::size_t done = 0;
    const auto on_frame = [&](const RenderedFrame& f) {
      std::vector<std::string>& names = written[done++];
      for (const auto& [kind, name] : f.files.images) names.push_back(name);
      names.push_back(f.files.npy);
    };
    if (!setup_.moves()) {
      FrameRenderer renderer(*caster_, mesh_, camera, fps, config);
      renderer.render(indices, on_frame, [] { return false; });
    } else {
      // Each frame at its own time, the scene moved there first (as vkpick frames does).
      for (const std::uint64_t k : indices) {
        move_to(frame_time(k, fps));
        FrameRenderer renderer(*caster_, mesh_, camera, fps, config);
        renderer.render(std::span(&k, 1), on_frame, [] { return false; });
      }
    }
    check_validation();
    return written;
  }

  std::string info() const {
    return mesh_info_json(setup_.mesh, info_camera(setup_.mesh, builtin_camera_)).dump();
  }
  std::string device() const { return caster_->describe(); }
  std::size_t triangle_count() const { return setup_.mesh.triangles.size(); }
  bool moves() const { return setup_.moves(); }
  // The frames render_frames renders at `fps` by default (frames_camera's).
  std::uint64_t frame_count(const std::string& camera_text, double fps) const {
    return animation_frame_count(setup_.frames_camera(camera_from_json(camera_text)), fps);
  }
  // The animation's duration in seconds (0 for a static scene).
  double duration() const { return setup_.moves() ? setup_.motion->duration() : 0.0; }
  // What plays, as JSON: the index of the one animation, "all" for several, null for none.
  std::string animation() const {
    return (setup_.motion ? setup_.motion->animation_id() : nlohmann::json(nullptr)).dump();
  }
  // The default --animation's note where it plays the first rather than all, else "".
  const std::string& animation_note() const { return setup_.animation_note; }

 private:
  // mu_ held: moves a moving scene to time `tau` (its triangles on the device and mesh_);
  // nothing for a static one. After a failure the next call moves it again.
  void move_to(double tau) {
    if (!setup_.moves() || tau == tau_) return;
    if (!std::isfinite(tau)) throw InputError("time is not finite");
    Mesh mesh = setup_.mesh_at(tau);
    tau_ = std::numeric_limits<double>::quiet_NaN();
    move_scene_to(*caster_, setup_, tau, mesh);
    mesh_ = std::move(mesh);
    tau_ = tau;
  }

  void check_validation() const {
    if (std::uint32_t n = caster_->validation_messages(); n > 0)
      throw RuntimeFailure("Vulkan validation reported " + std::to_string(n) + " message(s)");
  }

  // The scene (a moving one's mesh at time 0) and its triangles at time tau_ (mu_ held).
  SceneSetup setup_;
  Mesh mesh_;
  double tau_ = 0.0;
  std::optional<CameraSpec> builtin_camera_;
  std::optional<CameraSpec> camera_;
  // Casts the (N, 6) rays with one interval for all of them into `hits` (spec's
  // query().slots a ray); mu_ held. The request and its hits live in buffers the scene
  // keeps between calls: fresh memory costs a page fault per 4 KiB, as much as the cast
  // itself for primary rays.
  void cast_into(const In<float, nb::shape<-1, 6>>& rays, float tmin, float tmax,
                 const HitsSpec& spec, std::vector<gpu::Hit>& hits) {
    const std::size_t n = rays.shape(0);
    CastRequest& request = cast_scratch_;
    request.hits = spec;
    make_rays_validated(request, {rays.data(), 6 * n}, tmin, tmax);
    hits.resize(n * spec.query().slots);
    execute(*caster_, request, hits);
    check_validation();
  }

  std::unique_ptr<Caster> caster_;
  std::mutex mu_;  // one request at a time; guards the caster and the scratch buffers
  CastRequest cast_scratch_;
  std::vector<gpu::Hit> hit_scratch_;
};

std::string camera_normalize(const std::string& text) {
  return camera_to_json(camera_from_json(text)).dump();
}

// eye, x, y, z (3 each) and the 4x4 view matrix, row-major.
using ViewArrays = std::tuple<nb::ndarray<nb::numpy, float>, nb::ndarray<nb::numpy, float>,
                              nb::ndarray<nb::numpy, float>, nb::ndarray<nb::numpy, float>,
                              nb::ndarray<nb::numpy, float>>;
ViewArrays camera_view(const std::string& text, double time) {
  const CameraSpec camera = camera_from_json(text);
  const ViewFrame f = view_frame_at(camera, time);
  auto vec = [](glm::vec3 v) { return owned_array(std::vector<float>{v.x, v.y, v.z}, {3}); };
  std::vector<float> m(16);
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) m[4 * row + col] = f.view[col][row];  // GLM is column-major
  return std::make_tuple(vec(f.eye), vec(f.x), vec(f.y), vec(f.z),
                         owned_array(std::move(m), {4, 4}));
}

// The pixel rays of the frame at `time`, (h, w, 6): what the shader casts for each pixel.
nb::ndarray<nb::numpy, float> camera_rays(const std::string& text, double time) {
  const CameraSpec camera = camera_from_json(text);
  const gpu::View view = validate(FrameRequest{time}, camera);
  OutBuffer<float> rays(std::size_t{camera.width} * camera.height * 6);
  {
    nb::gil_scoped_release release;
    float* out = rays.data;
    for (std::uint32_t y = 0; y < camera.height; ++y)
      for (std::uint32_t x = 0; x < camera.width; ++x, out += 6) {
        glm::vec3 o, d;
        float depth_scale = 0;
        gpu::pixel_ray(view, x, y, o, d, depth_scale);
        out[0] = o.x, out[1] = o.y, out[2] = o.z, out[3] = d.x, out[4] = d.y, out[5] = d.z;
      }
  }
  return rays.release({camera.height, camera.width, 6});
}

// tau_k = k / fps for every frame of the animation.
std::vector<double> frame_times(const std::string& text, double fps) {
  const CameraSpec camera = camera_from_json(text);
  const std::uint64_t count = animation_frame_count(camera, fps);
  std::vector<double> times(count);
  for (std::uint64_t k = 0; k < count; ++k) times[k] = frame_time(k, fps);
  return times;
}

}  // namespace

NB_MODULE(_vkpick, m) {
  m.doc() = "vkpick's native module; use the vkpick package (docs/python.md)";
  m.attr("__version__") = VKPICK_VERSION;
  m.attr("INVALID_ID") = kInvalidId;
  m.attr("DEFAULT_FPS") = kDefaultFps;

  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const EngineError& e) {
      const bool input = e.status == VKP_TOO_LARGE || e.status == VKP_INVALID_ARGUMENT;
      PyErr_SetString(input ? PyExc_ValueError : PyExc_RuntimeError, e.what());
    } catch (const std::bad_alloc&) {
      PyErr_SetString(PyExc_MemoryError, "out of host memory");
    }
  });

  nb::class_<Scene>(m, "Scene")
      .def_static("load", &Scene::load, nb::arg("spec"), nb::arg("backend"), nb::arg("accel"),
                  nb::arg("device"), nb::arg("animation"))
      .def_static("from_arrays", &Scene::from_arrays, nb::arg("vertices"), nb::arg("triangles"),
                  nb::arg("object_ids").none(), nb::arg("object_names"), nb::arg("backend"),
                  nb::arg("accel"), nb::arg("device"))
      .def("camera_json", &Scene::camera_json)
      .def("cast_rays", &Scene::cast_rays, nb::arg("rays"), nb::arg("tmin"), nb::arg("tmax"),
           nb::arg("hits"), nb::arg("max_hits"), nb::arg("time"))
      .def("test_occlusions", &Scene::test_occlusions, nb::arg("rays"), nb::arg("tmin"),
           nb::arg("tmax"), nb::arg("time"))
      .def("pick", &Scene::pick, nb::arg("camera"), nb::arg("time"), nb::arg("pixels"),
           nb::arg("hits"), nb::arg("max_hits"))
      .def("select", &Scene::select, nb::arg("camera"), nb::arg("time"), nb::arg("rect").none(),
           nb::arg("polygon").none(), nb::arg("through"), nb::arg("max_hits"))
      .def("frame", &Scene::frame, nb::arg("camera"), nb::arg("time"))
      .def("render_frames", &Scene::render_frames, nb::arg("camera"), nb::arg("fps"),
           nb::arg("frames"), nb::arg("out"), nb::arg("images"))
      .def("info", &Scene::info)
      .def("device", &Scene::device)
      .def("triangle_count", &Scene::triangle_count)
      .def("moves", &Scene::moves)
      .def("frame_count", &Scene::frame_count, nb::arg("camera"), nb::arg("fps"))
      .def("duration", &Scene::duration)
      .def("animation", &Scene::animation)
      .def("animation_note", &Scene::animation_note);

  // Validation messages of this process so far, those at device and instance teardown
  // included (the tests check it when they finish).
  m.def("validation_messages_total", [] { return validation_messages_total(); });
  m.def("camera_normalize", &camera_normalize);
  m.def("camera_view", &camera_view);
  m.def("camera_rays", &camera_rays);
  m.def("frame_times", &frame_times);
}

}  // namespace vkpick::python
