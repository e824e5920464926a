// NumPy .npy files (format version 1.0): the hit arrays vkpick writes, with the structured
// little-endian dtype [('t','<f4'),('prim','<i4'),('a','<f4'),('b','<f4')] (the byte
// layout of gpu::Hit) and uint8 arrays, and the float32 or float64 ray arrays `vkpick
// cast` reads.
#ifndef VKPICK_HOST_NPY_H
#define VKPICK_HOST_NPY_H

#include <span>
#include <string>
#include <vector>

#include "io/atomic_file.h"
#include "shared/types.h"

namespace vkpick::npy {

// The complete header (magic, version, length, dict, padding to a multiple of 64 bytes)
// of a C-order hit array of the given shape.
std::string hits_header(std::span<const size_t> shape);

// Streams a hit array to `path` through an AtomicFile: the file appears complete (on
// commit) or not at all. Throws RuntimeFailure on I/O errors.
class HitsWriter {
 public:
  HitsWriter(std::string path, std::vector<size_t> shape);
  void append(std::span<const gpu::Hit> hits);
  void commit();  // checks the element count, then commits the file

 private:
  AtomicFile file_;
  std::vector<size_t> shape_;
  size_t expected_ = 0, written_ = 0;
};

void write_hits(const std::string& path, std::vector<size_t> shape, std::span<const gpu::Hit> hits);

// A uint8 ('|u1') array, e.g. `vkpick cast --query any`'s answers; atomically, as
// write_hits.
void write_uint8(const std::string& path, std::vector<size_t> shape, std::span<const uint8_t> data);

// Whether `path` is a complete hit file of exactly this shape (header and size): what
// --resume trusts.
bool is_complete_hits_file(const std::string& path, std::span<const size_t> shape);

struct FloatArray {
  std::vector<size_t> shape;
  bool float64 = false;
  std::vector<float> data;     // C order, float32
  std::vector<double> data64;  // C order, float64
  double at(size_t i) const { return float64 ? data64[i] : static_cast<double>(data[i]); }
};
// Reads a little-endian float32 ('<f4') or float64 ('<f8') C-order array (the values in
// data or data64); InputError naming the file on anything else (other dtypes, Fortran
// order, truncated data, malformed header).
FloatArray read_floats(const std::string& path);

}  // namespace vkpick::npy

#endif  // VKPICK_HOST_NPY_H
