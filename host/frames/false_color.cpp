#include "frames/false_color.h"

namespace vkpick {

Rgb8 id_color(ColorFamily family, std::uint32_t id) {
  std::uint64_t z = (std::uint64_t(family) << 32 | id) + 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  Rgb8 c{};
  for (int i = 0; i < 3; ++i) {
    const auto byte = static_cast<std::uint32_t>((z >> (16 * i)) & 0xffu);
    c[i] = static_cast<std::uint8_t>(48 + byte * (255 - 48) / 255);
  }
  return c;
}

}  // namespace vkpick
