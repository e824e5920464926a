#include "service/ops/fields.h"

#include <cmath>

#include "base/errors.h"
#include "service/protocol.h"

namespace vkpick::service::fields {

using nlohmann::json;

void bad(const std::string& what) {
  throw ServiceError(ErrorCode::bad_request, what);
}

std::string type_of(const json& j) {
  return j.type_name();
}

double number(const json& j, const std::string& name) {
  if (!j.is_number()) bad(name + " must be a number, not " + type_of(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) bad(name + " must be finite");
  return v;
}

float to_float(const json& j, const std::string& name, bool allow_infinite) {
  if (!j.is_number()) bad(name + " must be a number, not " + type_of(j));
  const double v = j.get<double>();
  const float f = static_cast<float>(v);
  if (!allow_infinite && !std::isfinite(f))
    bad(name + " must be finite (and within float32 range)");
  return f;
}

glm::vec3 vec3(const json& j, const std::string& name) {
  if (!j.is_array() || j.size() != 3) bad(name + " must be an array of 3 numbers");
  return {to_float(j[0], name + "[0]", false), to_float(j[1], name + "[1]", false),
          to_float(j[2], name + "[2]", false)};
}

void only_keys(const json& j, std::initializer_list<const char*> keys, const std::string& what) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = false;
    for (const char* k : keys) known = known || it.key() == k;
    if (!known) bad("unknown key '" + printable(it.key()) + "' in " + what);
  }
}

const json* find(const json& j, const char* key) {
  auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

const json& require(const json& j, const char* key, const std::string& what) {
  const json* v = find(j, key);
  if (!v) bad(what + " needs \"" + key + "\"");
  return *v;
}

std::uint32_t count_field(const json& j, const std::string& name, std::uint32_t lo,
                          std::uint32_t hi) {
  if (!j.is_number_integer()) bad(name + " must be an integer, not " + type_of(j));
  const bool in_range =
      j.is_number_unsigned()
          ? j.get<std::uint64_t>() >= lo && j.get<std::uint64_t>() <= hi
          : j.get<std::int64_t>() >= std::int64_t{lo} && j.get<std::int64_t>() <= std::int64_t{hi};
  if (!in_range)
    bad(name + " is " + j.dump() + "; give a count of " + std::to_string(lo) + " to " +
        std::to_string(hi));
  return static_cast<std::uint32_t>(j.get<std::uint64_t>());
}

}  // namespace vkpick::service::fields
