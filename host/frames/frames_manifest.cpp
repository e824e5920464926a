#include "frames/frames_manifest.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "base/errors.h"
#include "base/json_text.h"
#include "frames/frame_schedule.h"
#include "io/atomic_file.h"
#include "io/npy.h"

namespace vkpick {

namespace fs = std::filesystem;
using nlohmann::json;

// Timings to the microsecond: more digits are noise.
double round_ms(double ms) {
  return std::round(ms * 1000.0) / 1000.0;
}

FrameFiles frame_files(std::uint64_t k, std::span<const ImageKind> kinds) {
  char base[32];
  std::snprintf(base, sizeof base, "frame_%05llu", static_cast<unsigned long long>(k));
  FrameFiles f;
  f.npy = std::string(base) + ".npy";
  for (ImageKind kind : kinds) f.images.emplace_back(kind, base + image_suffix(kind));
  return f;
}

json manifest_header(const std::string& mesh_path, const Mesh& mesh, const CameraSpec& camera,
                     double fps, std::uint32_t layers) {
  json h = json::object();
  h["mesh"] = {
      {"path", mesh_path}, {"triangles", mesh.triangles.size()}, {"hash", mesh_hash(mesh)}};
  h["camera"] = camera_to_json(camera);
  h["fps"] = fps;
  h["npy"] = {{"dtype", json::array({json::array({"t", "<f4"}), json::array({"prim", "<i4"}),
                                     json::array({"a", "<f4"}), json::array({"b", "<f4"})})},
              {"shape", json::array({camera.height, camera.width})}};
  if (layers > 1) {
    h["npy"]["shape"].push_back(layers);
    h["layers"] = layers;
  }
  return h;
}

json frame_entry(std::uint64_t k, const ViewFrame& fr, std::uint64_t hits, const FrameFiles& files,
                 const FrameTiming& timing) {
  json e = json::object();
  e["k"] = k;
  e["tau"] = fr.tau;
  e["eye"] = vec_json(fr.eye);
  e["at"] = vec_json(fr.at);
  e["x"] = vec_json(fr.x);
  e["y"] = vec_json(fr.y);
  e["z"] = vec_json(fr.z);
  json view = json::array();
  for (int row = 0; row < 4; ++row) {
    json r = json::array();
    for (int col = 0; col < 4; ++col) r.push_back(shortest(fr.view[col][row]));  // glm: [col][row]
    view.push_back(r);
  }
  e["view"] = view;
  e["hits"] = hits;
  e["npy"] = files.npy;
  if (!files.images.empty()) {
    json images = json::object();
    for (const auto& [kind, name] : files.images) images[image_kind_name(kind)] = name;
    e["images"] = images;
  }
  e["ms"] = round_ms(timing.ms);
  e["ms_parts"] = {{"cast", round_ms(timing.cast_ms)},
                   {"npy", round_ms(timing.npy_ms)},
                   {"png", round_ms(timing.png_ms)}};
  return e;
}

FramesManifest::FramesManifest(json header) : header_(std::move(header)) {
  header_.erase("frames");
  header_.erase("run");
}

FramesManifest FramesManifest::read(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot read " + path);
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error&) {
    throw InputError(path + ": not a vkpick frames manifest (invalid JSON)");
  }
  auto bad = [&](const std::string& why) {
    return InputError(path + ": not a vkpick frames manifest: " + why);
  };
  if (!j.is_object()) throw bad("not a JSON object");
  for (const char* key : {"mesh", "camera", "fps", "frames"})
    if (!j.contains(key)) throw bad(std::string("no \"") + key + "\"");
  if (!j["frames"].is_array()) throw bad("\"frames\" is not a list");
  FramesManifest m(j);
  for (const auto& e : j["frames"]) {
    if (!e.is_object() || !e.contains("k") || !e["k"].is_number_unsigned() || !e.contains("npy") ||
        !e["npy"].is_string())
      throw bad("a frame entry without k or npy");
    m.set_frame(e);
  }
  return m;
}

const json* FramesManifest::frame(std::uint64_t k) const {
  auto it = frames_.find(k);
  return it == frames_.end() ? nullptr : &it->second;
}

void FramesManifest::set_frame(json entry) {
  const auto k = entry.at("k").get<std::uint64_t>();
  frames_[k] = std::move(entry);
}

void FramesManifest::erase_frame(std::uint64_t k) {
  frames_.erase(k);
}

json FramesManifest::to_json() const {
  json j = header_;
  json frames = json::array();
  for (const auto& [k, e] : frames_) frames.push_back(e);
  j["frames"] = std::move(frames);
  if (!run_.is_null()) j["run"] = run_;
  return j;
}

void FramesManifest::write(const std::string& path) const {
  write_file_atomically(path, to_json().dump(1) + "\n");
}

std::string header_mismatch(const json& a, const json& b) {
  auto get = [](const json& j, const char* key, const char* sub) -> json {
    if (!j.contains(key)) return nullptr;
    const json& v = j[key];
    if (!sub) return v;
    return v.is_object() && v.contains(sub) ? v[sub] : json();
  };
  // --animation first: the same file moved by another animation (or none) is another scene.
  if (get(a, "animation", nullptr) != get(b, "animation", nullptr))
    return "another --animation (" + get(a, "animation", nullptr).dump() + " vs " +
           get(b, "animation", nullptr).dump() + ")";
  if (get(a, "mesh", "hash") != get(b, "mesh", "hash") ||
      get(a, "mesh", "triangles") != get(b, "mesh", "triangles"))
    return "another mesh (hash " + get(a, "mesh", "hash").dump() + " vs " +
           get(b, "mesh", "hash").dump() + ")";
  if (get(a, "camera", nullptr) != get(b, "camera", nullptr)) return "another camera";
  if (get(a, "fps", nullptr) != get(b, "fps", nullptr))
    return "another fps (" + get(a, "fps", nullptr).dump() + " vs " +
           get(b, "fps", nullptr).dump() + ")";
  // --layers: frames of (h, w) and of (h, w, K) hits are not the same files.
  if (get(a, "npy", "shape") != get(b, "npy", "shape"))
    return "another NPY shape (" + get(a, "npy", "shape").dump() + " vs " +
           get(b, "npy", "shape").dump() + "; --layers differs)";
  return "";
}

namespace {

// The header's camera, as far as merging needs it (size and duration). A glTF camera
// ("gltf_camera", camera_to_json) is not a camera file: its size and duration are read alone.
CameraSpec manifest_camera(const json& header, const std::string& origin) {
  const json& j = header.at("camera");
  if (!j.is_object() || !j.contains("gltf_camera")) return parse_camera(j, origin);
  auto number = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_number())
      throw InputError(origin + ": the glTF camera has no number \"" + key + "\"");
    return j[key].get<double>();
  };
  CameraSpec c;
  c.is_static = true;
  c.duration = number("duration");
  const double w = number("width"), h = number("height");
  if (!(w >= 1 && w <= kMaxViewportSide && h >= 1 && h <= kMaxViewportSide) || w != std::floor(w) ||
      h != std::floor(h))
    throw InputError(origin + ": the glTF camera's width and height are not a viewport");
  c.width = static_cast<std::uint32_t>(w);
  c.height = static_cast<std::uint32_t>(h);
  return c;
}

}  // namespace

std::vector<std::size_t> manifest_frame_shape(const json& header, const std::string& origin) {
  const CameraSpec camera = manifest_camera(header, origin);
  std::vector<std::size_t> shape{camera.height, camera.width};
  // A run with --layers K records it (and the (h, w, K) shape).
  if (header.contains("layers")) {
    const json& k = header["layers"];
    if (!k.is_number_unsigned() || k.get<std::uint64_t>() < 2 ||
        k.get<std::uint64_t>() > gpu::QUERY_MAX_SLOTS)
      throw InputError(origin + ": \"layers\" is " + k.dump() + ", not a count of 2 to " +
                       std::to_string(gpu::QUERY_MAX_SLOTS));
    shape.push_back(k.get<std::size_t>());
  }
  return shape;
}

MergeResult merge_manifests(std::span<const std::string> paths, const std::string& out_path) {
  if (paths.empty()) throw InputError("merge-manifests: no manifests given");
  const fs::path out_dir = fs::absolute(fs::path(out_path)).parent_path();
  std::vector<FramesManifest> inputs;
  for (const auto& p : paths) inputs.push_back(FramesManifest::read(p));
  const json& first = inputs.front().header();
  FramesManifest merged(first);
  merged.header().erase("selection");
  const std::vector<std::size_t> shape = manifest_frame_shape(first, paths.front());
  std::map<std::uint64_t, std::string> origin;  // k -> manifest that has it
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    if (std::string why = header_mismatch(first, inputs[i].header()); !why.empty())
      throw InputError(paths[i] + " describes another animation than " + paths.front() + ": " +
                       why);
    const fs::path in_dir = fs::absolute(fs::path(paths[i])).parent_path();
    auto relocate = [&](const std::string& name) {
      return fs::path(name).is_absolute()
                 ? name
                 : (in_dir / name).lexically_normal().lexically_relative(out_dir).generic_string();
    };
    for (const auto& [k, entry] : inputs[i].frames()) {
      if (auto [it, fresh] = origin.emplace(k, paths[i]); !fresh)
        throw InputError("frame " + std::to_string(k) + " is in both " + it->second + " and " +
                         paths[i]);
      const std::string npy_path = (in_dir / entry["npy"].get<std::string>()).string();
      if (!npy::is_complete_hits_file(npy_path, shape))
        throw InputError(paths[i] + ": frame " + std::to_string(k) + ": " + npy_path +
                         " is missing or incomplete");
      json e = entry;
      e["npy"] = relocate(entry["npy"].get<std::string>());
      if (e.contains("images"))
        for (auto& [kind, name] : e["images"].items()) name = relocate(name.get<std::string>());
      merged.set_frame(std::move(e));
    }
  }
  MergeResult result{std::move(merged), 0, {}};
  const CameraSpec camera = manifest_camera(first, paths.front());
  result.animation_frames = animation_frame_count(camera, first.at("fps").get<double>());
  for (std::uint64_t k = 0; k < result.animation_frames; ++k)
    if (!origin.count(k)) result.missing.push_back(k);
  return result;
}

}  // namespace vkpick
