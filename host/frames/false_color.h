// Colours for looking at pick results: a stable colour per id (a triangle, an object), so
// the same triangle has the same colour in every frame, every run and every shard.
#ifndef VKPICK_HOST_FALSE_COLOR_H
#define VKPICK_HOST_FALSE_COLOR_H

#include <array>
#include <cstdint>

namespace vkpick {

using Rgb8 = std::array<std::uint8_t, 3>;

// What a pixel without a hit shows.
inline constexpr Rgb8 kMissColor{0, 0, 0};

// Which family of ids a colour is for: triangles and objects with the same number get
// unrelated colours.
enum class ColorFamily : std::uint32_t { triangle = 0x7472u, object = 0x6f62u };

// A colour that depends on (family, id) only: a 64-bit integer hash (the SplitMix64
// finaliser, Steele, Lea and Flood 2014) spread over [48, 255] per channel, so no id is
// drawn as black, the miss colour.
Rgb8 id_color(ColorFamily family, std::uint32_t id);

}  // namespace vkpick

#endif  // VKPICK_HOST_FALSE_COLOR_H
