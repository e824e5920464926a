#include "base/json_text.h"

#include <charconv>
#include <cmath>

namespace vkpick {
namespace {

template <class T>
std::string to_text(T v) {
  char buf[64];  // the longest shortest form of a double is 24 characters
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

}  // namespace

std::string shortest_text(double v) {
  return to_text(v);
}
std::string shortest_text(float v) {
  return to_text(v);
}

double shortest(float value) {
  if (!std::isfinite(value)) return static_cast<double>(value);
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, value);
  double d = 0;
  std::from_chars(buf, res.ptr, d);
  // Rounding the decimal to double and then to float could in principle land on the other
  // side of a float midpoint; the float's exact value is then the faithful answer.
  return static_cast<float>(d) == value ? d : static_cast<double>(value);
}

nlohmann::json vec_json(glm::vec3 v) {
  return nlohmann::json::array({shortest(v.x), shortest(v.y), shortest(v.z)});
}

nlohmann::json point_json(const glm::dvec3& origin, glm::vec3 offset) {
  if (origin == glm::dvec3(0.0)) return vec_json(offset);
  const glm::dvec3 p = origin + glm::dvec3(offset);
  return nlohmann::json::array({p.x, p.y, p.z});
}

std::string point_text(const glm::dvec3& origin, glm::vec3 offset) {
  if (origin == glm::dvec3(0.0))
    return "(" + shortest_text(offset.x) + ", " + shortest_text(offset.y) + ", " +
           shortest_text(offset.z) + ")";
  const glm::dvec3 p = origin + glm::dvec3(offset);
  return "(" + shortest_text(p.x) + ", " + shortest_text(p.y) + ", " + shortest_text(p.z) + ")";
}

}  // namespace vkpick
