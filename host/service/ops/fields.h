// The readers of a request's JSON fields, for the envelope (protocol.cpp) and the ops'
// bodies (ops/parse.cpp). Each throws ServiceError(bad_request) naming the field.
#ifndef VKPICK_SERVICE_OPS_FIELDS_H
#define VKPICK_SERVICE_OPS_FIELDS_H

#include <cstdint>
#include <initializer_list>
#include <string>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

namespace vkpick::service::fields {

[[noreturn]] void bad(const std::string& what);

std::string type_of(const nlohmann::json& j);

// A finite number.
double number(const nlohmann::json& j, const std::string& name);

// A float32 value; `allow_infinite` for tmin/tmax, where +-inf is meaningful.
float to_float(const nlohmann::json& j, const std::string& name, bool allow_infinite);

// [x, y, z] of finite float32 values.
glm::vec3 vec3(const nlohmann::json& j, const std::string& name);

// The object's keys must all be known: a typo must not pass silently.
void only_keys(const nlohmann::json& j, std::initializer_list<const char*> keys,
               const std::string& what);

// The key's value, or null when the object has no such key.
const nlohmann::json* find(const nlohmann::json& j, const char* key);

// The key's value; `what` (e.g. "a pick request") needs it.
const nlohmann::json& require(const nlohmann::json& j, const char* key, const std::string& what);

// A count field that must be an integer lo..hi.
std::uint32_t count_field(const nlohmann::json& j, const std::string& name, std::uint32_t lo,
                          std::uint32_t hi);

}  // namespace vkpick::service::fields

#endif  // VKPICK_SERVICE_OPS_FIELDS_H
