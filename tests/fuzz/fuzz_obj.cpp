// libFuzzer target: the OBJ reader on arbitrary bytes.
#include "fuzz_support.h"
#include "load/mesh_readers.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    vkpick::fuzz::check_mesh(vkpick::parse_obj(vkpick::fuzz::as_text(data, size), "fuzz.obj"));
  } catch (const vkpick::InputError&) {
  }
  return 0;
}
