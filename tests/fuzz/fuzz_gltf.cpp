// libFuzzer target: the glTF reader (tinygltf plus the scene walk and accessor checks) on
// arbitrary bytes, as GLB when they start with the GLB magic and as glTF JSON otherwise.
// No base folder: a buffer naming an external file is an error, so nothing is read from
// disk.
#include "fuzz_support.h"
#include "load/mesh_readers.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes = vkpick::fuzz::as_text(data, size);
  const bool binary = bytes.substr(0, 4) == "glTF";
  try {
    vkpick::fuzz::check_mesh(vkpick::parse_gltf(bytes, "fuzz.gltf", binary, ""));
  } catch (const vkpick::InputError&) {
  }
  return 0;
}
