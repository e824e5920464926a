#include "load/camera_file.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

#include "base/errors.h"
#include "io/json_input.h"

namespace vkpick {

CameraSpec load_camera_file(const std::string& path, const glm::dvec3& origin) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open camera file '" + path + "': " + std::strerror(errno));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError("cannot read camera file '" + path + "'");
  nlohmann::json j;
  try {
    j = parse_json_input(text);
  } catch (const JsonInputError& e) {
    switch (e.kind) {
      case JsonInputError::Kind::duplicate_key:
        throw InputError(path + ": camera: duplicate key \"" + e.detail + "\"");
      case JsonInputError::Kind::too_deep: throw InputError(path + ": " + e.detail);
      case JsonInputError::Kind::not_json:
      case JsonInputError::Kind::number_range:
        throw InputError(path + ": invalid JSON: " + e.detail);
    }
    throw;
  }
  return parse_camera(j, path, origin);
}

}  // namespace vkpick
