#include "io/npy.h"

#include <bit>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>

#include "base/errors.h"

namespace vkpick::npy {

static_assert(std::endian::native == std::endian::little, "NPY files are written little-endian");
static_assert(sizeof(gpu::Hit) == 16 && offsetof(gpu::Hit, prim) == 4 &&
              offsetof(gpu::Hit, b) == 12);

namespace {

constexpr char kMagic[] = "\x93NUMPY";

std::string shape_tuple(std::span<const size_t> shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    s += std::to_string(shape[i]);
    if (shape.size() == 1 || i + 1 < shape.size()) s += ",";
    if (i + 1 < shape.size()) s += " ";
  }
  return s + ")";
}

size_t element_count(std::span<const size_t> shape) {
  size_t n = 1;
  for (size_t d : shape) n *= d;
  return n;
}

std::string errno_text() {
  return std::strerror(errno);
}

// The header of a C-order array of dtype `descr` (as NumPy writes it in the dict).
std::string array_header(const std::string& descr, std::span<const size_t> shape) {
  std::string dict =
      "{'descr': " + descr + ", 'fortran_order': False, 'shape': " + shape_tuple(shape) + ", }";
  // magic (6) + version (2) + header length (2) + dict + padding + '\n' = multiple of 64.
  const size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  std::string out(kMagic, 6);
  out += '\x01';
  out += '\x00';
  const uint16_t len = static_cast<uint16_t>(dict.size());
  out += static_cast<char>(len & 0xff);
  out += static_cast<char>(len >> 8);
  return out + dict;
}

}  // namespace

std::string hits_header(std::span<const size_t> shape) {
  return array_header("[('t', '<f4'), ('prim', '<i4'), ('a', '<f4'), ('b', '<f4')]", shape);
}

void write_uint8(const std::string& path, std::vector<size_t> shape,
                 std::span<const uint8_t> data) {
  if (data.size() != element_count(shape))
    throw std::logic_error("write_uint8: size and shape differ");
  AtomicFile file(path);
  file.write(array_header("'|u1'", shape));
  file.write(std::span(reinterpret_cast<const unsigned char*>(data.data()), data.size()));
  file.commit();
}

HitsWriter::HitsWriter(std::string path, std::vector<size_t> shape)
    : file_(std::move(path)), shape_(std::move(shape)) {
  expected_ = element_count(shape_);
  file_.write(hits_header(shape_));
}

void HitsWriter::append(std::span<const gpu::Hit> hits) {
  if (written_ + hits.size() > expected_)
    throw std::logic_error("HitsWriter: more hits than the shape holds");
  file_.write(std::span(reinterpret_cast<const unsigned char*>(hits.data()), hits.size_bytes()));
  written_ += hits.size();
}

void HitsWriter::commit() {
  if (written_ != expected_) throw std::logic_error("HitsWriter: fewer hits than the shape holds");
  file_.commit();
}

void write_hits(const std::string& path, std::vector<size_t> shape,
                std::span<const gpu::Hit> hits) {
  HitsWriter w(path, std::move(shape));
  w.append(hits);
  w.commit();
}

bool is_complete_hits_file(const std::string& path, std::span<const size_t> shape) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  const std::string header = hits_header(shape);
  if (ec || size != header.size() + element_count(shape) * sizeof(gpu::Hit)) return false;
  std::ifstream in(path, std::ios::binary);
  std::string head(header.size(), '\0');
  return bool(in.read(head.data(), static_cast<std::streamsize>(head.size()))) && head == header;
}

FloatArray read_floats(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read " + path + ": " + errno_text());
  auto bad = [&](const std::string& why) {
    return InputError(path + ": not a float32 or float64 NPY array: " + why);
  };
  char pre[10];
  if (!in.read(pre, 10) || std::memcmp(pre, kMagic, 6) != 0) throw bad("missing NPY magic");
  const int major = static_cast<unsigned char>(pre[6]);
  size_t header_len =
      static_cast<unsigned char>(pre[8]) | (static_cast<unsigned char>(pre[9]) << 8);
  if (major == 2 || major == 3) {
    char more[2];
    if (!in.read(more, 2)) throw bad("truncated header");
    header_len |= (size_t(static_cast<unsigned char>(more[0])) << 16) |
                  (size_t(static_cast<unsigned char>(more[1])) << 24);
  } else if (major != 1) {
    throw bad("unsupported NPY version " + std::to_string(major));
  }
  if (header_len > 65536) throw bad("header too long");
  std::string dict(header_len, '\0');
  if (!in.read(dict.data(), static_cast<std::streamsize>(header_len)))
    throw bad("truncated header");
  static const std::regex descr(R"('descr'\s*:\s*'([^']*)')");
  static const std::regex fortran(R"('fortran_order'\s*:\s*(True|False))");
  static const std::regex shape_re(R"('shape'\s*:\s*\(([^)]*)\))");
  std::smatch m;
  if (!std::regex_search(dict, m, descr)) throw bad("no descr");
  FloatArray arr;
  if (m[1] == "<f8")
    arr.float64 = true;
  else if (m[1] != "<f4")
    throw bad("dtype is '" + m[1].str() + "', expected '<f4' (float32) or '<f8' (float64)");
  if (!std::regex_search(dict, m, fortran) || m[1] != "False")
    throw bad("Fortran order is not supported");
  if (!std::regex_search(dict, m, shape_re)) throw bad("no shape");
  const std::string dims = m[1];
  static const std::regex num(R"(\d+)");
  for (auto it = std::sregex_iterator(dims.begin(), dims.end(), num); it != std::sregex_iterator();
       ++it) {
    const std::string d = it->str();
    if (d.size() > 12) throw bad("dimension too large");
    arr.shape.push_back(std::stoull(d));
  }
  const size_t n = element_count(arr.shape);
  if (n > (size_t(1) << 31)) throw bad("too many elements");
  (arr.float64 ? arr.data64.resize(n) : arr.data.resize(n));
  char* bytes = arr.float64 ? reinterpret_cast<char*>(arr.data64.data())
                            : reinterpret_cast<char*>(arr.data.data());
  const size_t item = arr.float64 ? sizeof(double) : sizeof(float);
  if (!in.read(bytes, static_cast<std::streamsize>(n * item)))
    throw bad("truncated data: the header promises " + std::to_string(n) + " numbers");
  return arr;
}

}  // namespace vkpick::npy
