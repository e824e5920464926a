#include "io/png_writer.h"

#include <array>
#include <cstring>
#include <stdexcept>

#include "base/errors.h"

namespace vkpick {

namespace {

constexpr std::size_t kOutBuffer = 1 << 16;

void put_u32(std::vector<std::uint8_t>& v, std::uint32_t x) {
  v.push_back(static_cast<std::uint8_t>(x >> 24));
  v.push_back(static_cast<std::uint8_t>(x >> 16));
  v.push_back(static_cast<std::uint8_t>(x >> 8));
  v.push_back(static_cast<std::uint8_t>(x));
}

}  // namespace

std::size_t png_bytes_per_pixel(PngFormat format) {
  switch (format) {
    case PngFormat::gray8: return 1;
    case PngFormat::gray16: return 2;
    case PngFormat::rgb8: return 3;
  }
  return 0;
}

PngWriter::PngWriter(std::string path, std::uint32_t width, std::uint32_t height, PngFormat format,
                     int level)
    : PngWriter(std::optional<std::string>(std::move(path)), nullptr, width, height, format,
                level) {}

PngWriter::PngWriter(std::vector<std::uint8_t>& memory, std::uint32_t width, std::uint32_t height,
                     PngFormat format, int level)
    : PngWriter(std::nullopt, &memory, width, height, format, level) {}

PngWriter::PngWriter(std::optional<std::string> path, std::vector<std::uint8_t>* memory,
                     std::uint32_t width, std::uint32_t height, PngFormat format, int level)
    : memory_(memory),
      width_(width),
      height_(height),
      row_bytes_(std::size_t(width) * png_bytes_per_pixel(format)) {
  if (width == 0 || height == 0) throw std::logic_error("PngWriter: empty picture");
  if (path) file_.emplace(std::move(*path));
  static constexpr std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  put(std::span(kSignature));
  std::vector<std::uint8_t> ihdr;
  put_u32(ihdr, width);
  put_u32(ihdr, height);
  ihdr.push_back(format == PngFormat::gray16 ? 16 : 8);  // bit depth
  ihdr.push_back(format == PngFormat::rgb8 ? 2 : 0);     // colour type
  ihdr.push_back(0);                                     // compression: deflate
  ihdr.push_back(0);                                     // filter method 0
  ihdr.push_back(0);                                     // no interlace
  chunk("IHDR", ihdr);
  if (deflateInit(&z_, level) != Z_OK) throw RuntimeFailure("zlib: deflateInit failed");
  z_open_ = true;
  out_.resize(kOutBuffer);
  z_.next_out = out_.data();
  z_.avail_out = static_cast<uInt>(out_.size());
}

PngWriter::~PngWriter() {
  if (z_open_) deflateEnd(&z_);
}

void PngWriter::put(std::span<const std::uint8_t> bytes) {
  if (memory_) {
    memory_->insert(memory_->end(), bytes.begin(), bytes.end());
  } else {
    file_->write(bytes);
  }
}

void PngWriter::chunk(const char type[4], std::span<const std::uint8_t> data) {
  std::vector<std::uint8_t> head;
  put_u32(head, static_cast<std::uint32_t>(data.size()));
  head.insert(head.end(), type, type + 4);
  uLong crc = crc32(0L, Z_NULL, 0);
  crc = crc32(crc, head.data() + 4, 4);
  if (!data.empty()) crc = crc32(crc, data.data(), static_cast<uInt>(data.size()));
  std::vector<std::uint8_t> tail;
  put_u32(tail, static_cast<std::uint32_t>(crc));
  put(head);
  put(data);
  put(tail);
}

// Runs deflate until it has consumed its input (and, for Z_FINISH, ended the stream),
// emitting an IDAT chunk whenever the output buffer fills.
void PngWriter::deflate_some(int flush) {
  for (;;) {
    const int rc = deflate(&z_, flush);
    if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR)
      throw RuntimeFailure("zlib: deflate failed (" + std::to_string(rc) + ")");
    const bool full = z_.avail_out == 0;
    if (full || (rc == Z_STREAM_END && z_.avail_out < out_.size())) {
      chunk("IDAT", std::span(out_.data(), out_.size() - z_.avail_out));
      z_.next_out = out_.data();
      z_.avail_out = static_cast<uInt>(out_.size());
    }
    if (rc == Z_STREAM_END) return;
    if (flush == Z_NO_FLUSH && z_.avail_in == 0 && !full) return;
  }
}

void PngWriter::write_row(std::span<const std::uint8_t> row) {
  if (row.size() != row_bytes_) throw std::logic_error("PngWriter: wrong row size");
  if (rows_ == height_) throw std::logic_error("PngWriter: more rows than the height");
  static constexpr std::uint8_t kFilterNone = 0;
  z_.next_in = const_cast<Bytef*>(&kFilterNone);
  z_.avail_in = 1;
  deflate_some(Z_NO_FLUSH);
  z_.next_in = const_cast<Bytef*>(row.data());
  z_.avail_in = static_cast<uInt>(row.size());
  deflate_some(Z_NO_FLUSH);
  ++rows_;
}

void PngWriter::commit() {
  if (rows_ != height_) throw std::logic_error("PngWriter: fewer rows than the height");
  z_.next_in = nullptr;
  z_.avail_in = 0;
  deflate_some(Z_FINISH);
  deflateEnd(&z_);
  z_open_ = false;
  chunk("IEND", {});
  if (file_) file_->commit();
}

}  // namespace vkpick
