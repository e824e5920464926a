#include "scene/camera.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "base/errors.h"
#include "base/json_text.h"

namespace vkpick {
namespace {

using nlohmann::json;

constexpr std::array<const char*, 14> kTopKeys = {"o0",      "o1",       "a0",   "a1",    "eye",
                                                  "at",      "duration", "up",   "width", "height",
                                                  "frustum", "fovy_deg", "near", "far"};
constexpr std::array<const char*, 6> kFrustumKeys = {"l", "r", "b", "t", "n", "f"};

template <std::size_t N>
std::string key_list(const std::array<const char*, N>& keys) {
  std::string s;
  for (const char* k : keys) {
    if (!s.empty()) s += ", ";
    s += k;
  }
  return s;
}

// A short rendering of an offending value for messages.
std::string show(const json& v) {
  std::string s = v.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

class Reader {
 public:
  explicit Reader(const std::string& origin) : prefix_(origin.empty() ? "" : origin + ": ") {}

  [[noreturn]] void fail(const std::string& msg) const {
    throw InputError(prefix_ + "camera: " + msg);
  }

  const json& require(const json& obj, const char* key, const std::string& where = "") const {
    auto it = obj.find(key);
    if (it == obj.end()) fail("missing key \"" + where + key + "\"");
    return *it;
  }

  // A JSON number that is finite as a double.
  double number(const json& v, const std::string& key) const {
    if (!v.is_number()) fail("\"" + key + "\" must be a number, got " + show(v));
    double d = v.get<double>();
    if (!std::isfinite(d)) fail("\"" + key + "\" must be finite, got " + shortest_text(d));
    return d;
  }

  // A number the GPU will see as a finite float.
  float single(const json& v, const std::string& key) const {
    double d = number(v, key);
    float f = static_cast<float>(d);
    if (!std::isfinite(f)) fail("\"" + key + "\" is out of float range: " + shortest_text(d));
    return f;
  }

  glm::vec3 vec3(const json& v, const std::string& key) const {
    if (!v.is_array() || v.size() != 3)
      fail("\"" + key + "\" must be an array of 3 numbers, got " + show(v));
    return {single(v[0], key + "[0]"), single(v[1], key + "[1]"), single(v[2], key + "[2]")};
  }

  // A point in world coordinates as a float offset from `origin`.
  glm::vec3 point(const json& v, const std::string& key, const glm::dvec3& origin) const {
    if (origin == glm::dvec3(0.0)) return vec3(v, key);
    if (!v.is_array() || v.size() != 3)
      fail("\"" + key + "\" must be an array of 3 numbers, got " + show(v));
    glm::vec3 p;
    for (int i = 0; i < 3; ++i) {
      const std::string k = key + "[" + std::to_string(i) + "]";
      const double d = number(v[i], k);
      p[i] = static_cast<float>(d - origin[i]);
      if (!std::isfinite(p[i]))
        fail("\"" + k +
             "\" is out of float range as an offset from the scene origin: " + shortest_text(d));
    }
    return p;
  }

  std::uint32_t side(const json& v, const std::string& key) const {
    bool ok = v.is_number_unsigned() || (v.is_number_integer() && v.get<std::int64_t>() >= 0);
    if (!ok) fail("\"" + key + "\" must be a positive integer, got " + show(v));
    std::uint64_t s = v.get<std::uint64_t>();
    if (s == 0 || s > kMaxViewportSide)
      fail("\"" + key + "\" must be in [1, " + std::to_string(kMaxViewportSide) + "], got " +
           std::to_string(s));
    return static_cast<std::uint32_t>(s);
  }

 private:
  std::string prefix_;
};

template <std::size_t N>
void reject_unknown_keys(const Reader& rd, const json& obj, const std::array<const char*, N>& keys,
                         const std::string& where) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool known = false;
    for (const char* k : keys) known = known || it.key() == k;
    if (!known)
      rd.fail("unknown key \"" + where + printable(it.key()) + "\" (valid" +
              (where.empty() ? "" : " in " + where.substr(0, where.size() - 1)) + ": " +
              key_list(keys) + ")");
  }
}

}  // namespace

CameraSpec parse_camera(const json& j, const std::string& name, const glm::dvec3& origin) {
  Reader rd(name);
  if (!j.is_object()) rd.fail("must be a JSON object, got " + show(j));
  reject_unknown_keys(rd, j, kTopKeys, "");

  CameraSpec c;
  c.source = j;
  c.origin = origin;

  const bool has_static = j.contains("eye") || j.contains("at");
  const bool has_anim =
      j.contains("o0") || j.contains("o1") || j.contains("a0") || j.contains("a1");
  if (has_static && has_anim)
    rd.fail("mixes \"eye\"/\"at\" (static) with \"o0\"/\"o1\"/\"a0\"/\"a1\"");
  if (has_static) {
    c.is_static = true;
    c.o0 = c.o1 = rd.point(rd.require(j, "eye"), "eye", origin);
    c.a0 = c.a1 = rd.point(rd.require(j, "at"), "at", origin);
    if (j.contains("duration")) {
      c.duration = rd.number(j["duration"], "duration");
      if (!(c.duration > 0)) rd.fail("\"duration\" must be > 0, got " + shortest_text(c.duration));
    }
  } else {
    if (!has_anim) rd.fail("missing key \"o0\" (give o0, o1, a0, a1, duration, or eye, at)");
    c.o0 = rd.point(rd.require(j, "o0"), "o0", origin);
    c.o1 = rd.point(rd.require(j, "o1"), "o1", origin);
    c.a0 = rd.point(rd.require(j, "a0"), "a0", origin);
    c.a1 = rd.point(rd.require(j, "a1"), "a1", origin);
    c.duration = rd.number(rd.require(j, "duration"), "duration");
    if (!(c.duration > 0)) rd.fail("\"duration\" must be > 0, got " + shortest_text(c.duration));
  }
  if (j.contains("up")) {
    c.up = rd.vec3(j["up"], "up");
    if (c.up == glm::vec3(0)) rd.fail("\"up\" must not be the zero vector");
  }

  c.width = rd.side(rd.require(j, "width"), "width");
  c.height = rd.side(rd.require(j, "height"), "height");
  if (std::uint64_t{c.width} * c.height > kMaxViewportPixels)
    rd.fail("viewport " + std::to_string(c.width) + "x" + std::to_string(c.height) +
            " has more than 2^28 pixels");

  const bool has_frustum = j.contains("frustum");
  const bool has_fovy = j.contains("fovy_deg") || j.contains("near") || j.contains("far");
  if (has_frustum && has_fovy)
    rd.fail("give either \"frustum\" or \"fovy_deg\"/\"near\"/\"far\", not both");
  if (!has_frustum && !has_fovy)
    rd.fail("missing key \"frustum\" (or \"fovy_deg\", \"near\", \"far\")");

  Frustum& fr = c.frustum;
  if (has_frustum) {
    const json& jf = j["frustum"];
    if (!jf.is_object()) rd.fail("\"frustum\" must be an object, got " + show(jf));
    reject_unknown_keys(rd, jf, kFrustumKeys, "frustum.");
    fr.l = rd.single(rd.require(jf, "l", "frustum."), "frustum.l");
    fr.r = rd.single(rd.require(jf, "r", "frustum."), "frustum.r");
    fr.b = rd.single(rd.require(jf, "b", "frustum."), "frustum.b");
    fr.t = rd.single(rd.require(jf, "t", "frustum."), "frustum.t");
    fr.n = rd.single(rd.require(jf, "n", "frustum."), "frustum.n");
    fr.f = rd.single(rd.require(jf, "f", "frustum."), "frustum.f");
    if (!(fr.n > 0)) rd.fail("frustum needs n > 0, got n = " + shortest_text(fr.n));
    if (!(fr.f > fr.n))
      rd.fail("frustum needs f > n, got n = " + shortest_text(fr.n) +
              ", f = " + shortest_text(fr.f));
    if (!(fr.l < fr.r))
      rd.fail("frustum needs l < r, got l = " + shortest_text(fr.l) +
              ", r = " + shortest_text(fr.r));
    if (!(fr.b < fr.t))
      rd.fail("frustum needs b < t, got b = " + shortest_text(fr.b) +
              ", t = " + shortest_text(fr.t));
  } else {
    double fovy = rd.number(rd.require(j, "fovy_deg"), "fovy_deg");
    if (!(fovy > 0 && fovy < 180))
      rd.fail("\"fovy_deg\" must be in (0, 180), got " + shortest_text(fovy));
    fr.n = rd.single(rd.require(j, "near"), "near");
    fr.f = rd.single(rd.require(j, "far"), "far");
    if (!(fr.n > 0)) rd.fail("\"near\" must be > 0, got " + shortest_text(fr.n));
    if (!(fr.f > fr.n))
      rd.fail("\"far\" must be > near, got near = " + shortest_text(fr.n) +
              ", far = " + shortest_text(fr.f));
    c.fovy_deg = fovy;
    // glFrustum from gluPerspective: t = n tan(fovy / 2), r = t * aspect.
    const double half = fovy * (std::numbers::pi / 360.0);
    const double t = double(fr.n) * std::tan(half);
    const double aspect = double(c.width) / double(c.height);
    fr.t = static_cast<float>(t);
    fr.b = -fr.t;
    fr.r = static_cast<float>(t * aspect);
    fr.l = -fr.r;
    if (!(fr.b < fr.t) || !(fr.l < fr.r) || !std::isfinite(fr.r))
      rd.fail("\"fovy_deg\" " + shortest_text(fovy) + " with near " + shortest_text(fr.n) +
              " gives an empty or unbounded frustum in float");
  }
  // pixel_ray scales by r - l and t - b; both must exist in float.
  if (!std::isfinite(fr.r - fr.l) || !std::isfinite(fr.t - fr.b))
    rd.fail("frustum is too wide for float (r - l or t - b overflows)");
  return c;
}

ViewFrame view_frame_at(const CameraSpec& c, double tau) {
  if (!std::isfinite(tau))
    throw InputError("camera: time tau=" + shortest_text(tau) + " is not finite");
  if (!c.is_static && !(tau >= 0 && tau <= c.duration))
    throw InputError("camera: time tau=" + shortest_text(tau) + " is outside the animation [0, " +
                     shortest_text(c.duration) + "]");
  const double lam = c.is_static ? 0.0 : tau / c.duration;
  // lam in double: the interpolated points round once to float, and lam = 0 and 1 give
  // o0/a0 and o1/a1 exactly.
  auto lerp = [lam](const glm::vec3& p0, const glm::vec3& p1) {
    return glm::vec3(glm::dvec3(p0) * (1.0 - lam) + glm::dvec3(p1) * lam);
  };
  ViewFrame fr;
  fr.tau = tau;
  fr.eye = lerp(c.o0, c.o1);
  fr.at = lerp(c.a0, c.a1);
  glm::vec3 up = c.up;
  if (c.motion) {
    const CameraPose p = c.motion->pose_at(tau);
    fr.eye = glm::vec3(p.eye - c.origin);
    fr.at = glm::vec3(p.at - c.origin);
    up = glm::vec3(p.up);
  }

  const glm::vec3 n = fr.eye - fr.at;
  const float n_len = std::sqrt(glm::dot(n, n));
  if (!(n_len > 0))
    throw InputError("camera: at tau=" + shortest_text(tau) +
                     " the view is degenerate: the eye coincides with the look-at point");
  const glm::vec3 un = glm::cross(up, n);
  const float un_len = std::sqrt(glm::dot(un, un));
  if (!(un_len > 0))
    throw InputError("camera: at tau=" + shortest_text(tau) +
                     " the view is degenerate: the up vector is parallel to the view direction");
  if (!std::isfinite(n_len) || !std::isfinite(un_len))
    throw InputError("camera: at tau=" + shortest_text(tau) + " the view frame overflows float");
  fr.z = n / n_len;
  fr.x = un / un_len;
  fr.y = glm::cross(fr.z, fr.x);

  // glm is column-major: view[col][row]. Rows are x, y, z.
  fr.view = glm::mat4(1.0f);
  for (int i = 0; i < 3; ++i) {
    fr.view[i][0] = fr.x[i];
    fr.view[i][1] = fr.y[i];
    fr.view[i][2] = fr.z[i];
  }
  fr.view[3][0] = -glm::dot(fr.x, fr.eye);
  fr.view[3][1] = -glm::dot(fr.y, fr.eye);
  fr.view[3][2] = -glm::dot(fr.z, fr.eye);
  return fr;
}

gpu::View make_gpu_view(const ViewFrame& f, const CameraSpec& c) {
  gpu::View v;
  v.eye = glm::vec4(f.eye, 1.0f);
  v.x = glm::vec4(f.x, 0.0f);
  v.y = glm::vec4(f.y, 0.0f);
  v.z = glm::vec4(f.z, 0.0f);
  v.frustum = glm::vec4(c.frustum.l, c.frustum.r, c.frustum.b, c.frustum.t);
  v.depth = glm::vec4(c.frustum.n, c.frustum.f, 0.0f, 0.0f);
  v.size = glm::uvec4(c.width, c.height, 0u, 0u);
  return v;
}

json camera_to_json(const CameraSpec& c) {
  json j = json::object();
  if (c.motion) {
    j["gltf_camera"] = c.motion->describe();
    j["duration"] = c.duration;
  } else if (c.is_static) {
    j["eye"] = point_json(c.origin, c.o0);
    j["at"] = point_json(c.origin, c.a0);
    if (c.duration > 0) j["duration"] = c.duration;
  } else {
    j["o0"] = point_json(c.origin, c.o0);
    j["o1"] = point_json(c.origin, c.o1);
    j["a0"] = point_json(c.origin, c.a0);
    j["a1"] = point_json(c.origin, c.a1);
    j["duration"] = c.duration;
  }
  if (!c.motion) j["up"] = vec_json(c.up);
  j["width"] = c.width;
  j["height"] = c.height;
  const Frustum& f = c.frustum;
  if (c.fovy_deg) {
    j["fovy_deg"] = *c.fovy_deg;
    j["near"] = shortest(f.n);
    j["far"] = shortest(f.f);
  } else {
    j["frustum"] = {{"l", shortest(f.l)}, {"r", shortest(f.r)}, {"b", shortest(f.b)},
                    {"t", shortest(f.t)}, {"n", shortest(f.n)}, {"f", shortest(f.f)}};
  }
  return j;
}

CameraSpec default_camera(const Mesh& mesh) {
  const std::string origin = mesh.source + ": default camera";
  if (mesh.triangles.empty()) throw InputError(origin + ": the mesh has no triangles to frame");
  const Bounds b = mesh_bounds(mesh);
  const glm::dvec3 lo(b.lo), hi(b.hi);
  if (!std::isfinite(lo.x + lo.y + lo.z + hi.x + hi.y + hi.z))
    throw InputError(origin + ": the mesh bounds are not finite");
  const glm::dvec3 c = (lo + hi) / 2.0;
  const glm::dvec3 e = hi - lo;
  double r = std::sqrt(e.x * e.x + e.y * e.y + e.z * e.z) / 2.0;
  const double scale = std::max({1.0, std::fabs(c.x), std::fabs(c.y), std::fabs(c.z)});
  r = std::max(r, kDefaultCameraMinRadius * scale);
  const double d = 2.0 * r;  // r / sin(fovy / 2) for fovy = 60 degrees, exactly
  const glm::vec3 eye(glm::dvec3(c.x, c.y, c.z + d));
  const glm::vec3 at(c);
  const float near = static_cast<float>((d - r) / 2.0);
  const float far = static_cast<float>(2.0 * (d + r));
  const auto too_large = [&] {
    return InputError(origin + ": the mesh (bounding radius " + shortest_text(r) + ", centre (" +
                      shortest_text(c.x) + ", " + shortest_text(c.y) + ", " + shortest_text(c.z) +
                      ")) is too large for a camera in float; give --camera");
  };
  if (!(std::isfinite(eye.z) && std::isfinite(far) && near > 0 && far > near)) throw too_large();
  const json j = {{"eye", vec_json(eye)},
                  {"at", vec_json(at)},
                  {"up", {0, 1, 0}},
                  {"width", kDefaultCameraWidth},
                  {"height", kDefaultCameraHeight},
                  {"fovy_deg", kDefaultCameraFovyDeg},
                  {"near", shortest(near)},
                  {"far", shortest(far)}};
  CameraSpec camera = parse_camera(j, origin);
  if (mesh.origin != glm::dvec3(0.0)) {
    // Made about the mesh's offsets: the same camera about its origin.
    camera.origin = mesh.origin;
    camera.source = camera_to_json(camera);
  }
  // The view frame squares |eye - at| in float: beyond about 1.8e19 it overflows.
  try {
    view_frame_at(camera, 0.0);
  } catch (const InputError&) {
    throw too_large();
  }
  return camera;
}

std::string describe_default_camera(const CameraSpec& c) {
  return "static, eye " + point_text(c.origin, c.o0) + ", at " + point_text(c.origin, c.a0) +
         ", fovy " + shortest_text(c.fovy_deg.value_or(0.0)) + ", " + std::to_string(c.width) +
         "x" + std::to_string(c.height) + ", near " + shortest_text(c.frustum.n) + ", far " +
         shortest_text(c.frustum.f);
}

}  // namespace vkpick
