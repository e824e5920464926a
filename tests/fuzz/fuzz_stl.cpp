// libFuzzer target: the STL reader on arbitrary bytes.
#include "fuzz_support.h"
#include "load/mesh_readers.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    vkpick::fuzz::check_mesh(vkpick::parse_stl(vkpick::fuzz::as_text(data, size), "fuzz.stl"));
  } catch (const vkpick::InputError&) {
  }
  return 0;
}
