// Camera files: a camera in the JSON schema of scene/camera.h, read by the JSON input rules
// of io/json_input.h, with every error naming the file.
#ifndef VKPICK_HOST_LOAD_CAMERA_FILE_H
#define VKPICK_HOST_LOAD_CAMERA_FILE_H

#include <string>

#include "scene/camera.h"

namespace vkpick {

// Reads and parses a camera file (parse_camera, about the scene origin `origin`); JSON
// syntax errors name the file too. Throws InputError.
CameraSpec load_camera_file(const std::string& path, const glm::dvec3& origin = glm::dvec3(0.0));

}  // namespace vkpick

#endif  // VKPICK_HOST_LOAD_CAMERA_FILE_H
