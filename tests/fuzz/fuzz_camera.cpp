// libFuzzer target: the camera file (load_camera_file: JSON syntax, duplicate keys, the
// schema), then the view frame at the start, middle and end of the animation and the
// camera's JSON round trip.
#include <sys/mman.h>
#include <unistd.h>

#include <string>

#include "fuzz_support.h"
#include "load/camera_file.h"
#include "scene/camera.h"

namespace {

// The bytes go through a memory file so the target exercises the real file entry point.
int memory_file() {
  static const int fd = memfd_create("vkpick-fuzz-camera", 0);
  return fd;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = memory_file();
  if (fd < 0 || ftruncate(fd, 0) != 0 || pwrite(fd, data, size, 0) != static_cast<ssize_t>(size))
    std::abort();
  const std::string path = "/proc/self/fd/" + std::to_string(fd);
  try {
    const vkpick::CameraSpec cam = vkpick::load_camera_file(path);
    const vkpick::CameraSpec again =
        vkpick::parse_camera(vkpick::camera_to_json(cam), "round trip");
    if (again.width != cam.width || again.height != cam.height) std::abort();
    for (double tau : {0.0, 0.5 * cam.duration, cam.duration}) {
      try {
        const vkpick::ViewFrame frame = vkpick::view_frame_at(cam, tau);
        (void)vkpick::make_gpu_view(frame, cam);
      } catch (const vkpick::InputError&) {
        // A degenerate frame at this time: an error for the user, not a crash.
      }
    }
  } catch (const vkpick::InputError&) {
  }
  return 0;
}
