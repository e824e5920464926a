// Streams a PNG picture row by row to a file that appears complete or not at all
// (AtomicFile), or into memory (the service's images): rows go through zlib's deflate as they come,
// so memory stays one row and one output buffer whatever the picture's size. Each full output
// buffer becomes an IDAT chunk. Rows use filter type 0 (none); the same rows and zlib give the same
// bytes.
#ifndef VKPICK_HOST_PNG_WRITER_H
#define VKPICK_HOST_PNG_WRITER_H

#include <zlib.h>

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "io/atomic_file.h"

namespace vkpick {

enum class PngFormat {
  gray8,   // colour type 0, 8 bits: 1 byte per pixel
  gray16,  // colour type 0, 16 bits: 2 bytes per pixel, big-endian (as PNG stores them)
  rgb8,    // colour type 2, 8 bits: 3 bytes per pixel
};

std::size_t png_bytes_per_pixel(PngFormat format);

class PngWriter {
 public:
  // level: zlib's compression level (1 = fastest, 9 = smallest).
  PngWriter(std::string path, std::uint32_t width, std::uint32_t height, PngFormat format,
            int level = 1);
  // The same bytes appended to `memory` instead (complete once commit returns).
  PngWriter(std::vector<std::uint8_t>& memory, std::uint32_t width, std::uint32_t height,
            PngFormat format, int level = 1);
  ~PngWriter();
  PngWriter(const PngWriter&) = delete;
  PngWriter& operator=(const PngWriter&) = delete;

  // One row of width * png_bytes_per_pixel(format) bytes, top row first.
  void write_row(std::span<const std::uint8_t> row);
  // Every row written: ends the stream and renames the file into place.
  void commit();

 private:
  PngWriter(std::optional<std::string> path, std::vector<std::uint8_t>* memory, std::uint32_t width,
            std::uint32_t height, PngFormat format, int level);
  void put(std::span<const std::uint8_t> bytes);
  void deflate_some(int flush);
  void chunk(const char type[4], std::span<const std::uint8_t> data);

  std::optional<AtomicFile> file_;               // a file, or
  std::vector<std::uint8_t>* memory_ = nullptr;  // memory
  std::uint32_t width_, height_, rows_ = 0;
  std::size_t row_bytes_;
  z_stream z_{};
  bool z_open_ = false;
  std::vector<std::uint8_t> out_;
};

}  // namespace vkpick

#endif  // VKPICK_HOST_PNG_WRITER_H
