// The streaming PNG writer: signature, chunk CRCs, IHDR, and rows that inflate back to
// what was written, for pictures spanning many IDAT chunks.
#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>

#include "io/atomic_file.h"
#include "frames/false_color.h"
#include "io/png_writer.h"

namespace vkpick {
namespace {

namespace fs = std::filesystem;

struct Decoded {
  std::uint32_t width = 0, height = 0;
  int depth = 0, color = 0, idat_chunks = 0;
  std::vector<std::uint8_t> raw;  // filter byte + row, per row
};

std::uint32_t be32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 | p[3];
}

Decoded decode(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
  const std::uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  EXPECT_TRUE(bytes.size() > 8 && std::equal(sig, sig + 8, bytes.begin()));
  Decoded d;
  std::vector<std::uint8_t> z;
  std::size_t at = 8;
  bool end = false;
  while (at + 12 <= bytes.size()) {
    const std::uint32_t len = be32(&bytes[at]);
    const std::string type(bytes.begin() + at + 4, bytes.begin() + at + 8);
    const std::uint8_t* data = &bytes[at + 8];
    const uLong crc = crc32(crc32(0, Z_NULL, 0), &bytes[at + 4], len + 4);
    EXPECT_EQ(crc, be32(data + len)) << type;
    if (type == "IHDR") {
      d.width = be32(data);
      d.height = be32(data + 4);
      d.depth = data[8];
      d.color = data[9];
    } else if (type == "IDAT") {
      z.insert(z.end(), data, data + len);
      ++d.idat_chunks;
    } else if (type == "IEND") {
      end = true;
    }
    at += 12 + len;
  }
  EXPECT_TRUE(end);
  EXPECT_EQ(at, bytes.size());
  d.raw.resize(64 << 20);
  uLongf n = d.raw.size();
  EXPECT_EQ(uncompress(d.raw.data(), &n, z.data(), z.size()), Z_OK);
  d.raw.resize(n);
  return d;
}

class PngWriterTest : public ::testing::Test {
 protected:
  fs::path dir = fs::temp_directory_path() / ("vkpick_png_" + std::to_string(::getpid()));
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }
};

TEST_F(PngWriterTest, RowsRoundTripOverManyChunks) {
  const std::uint32_t w = 301, h = 257;  // noise: does not compress, so many IDAT chunks
  std::vector<std::uint8_t> expect;
  {
    PngWriter png((dir / "a.png").string(), w, h, PngFormat::rgb8, 6);
    std::uint32_t x = 12345;
    std::vector<std::uint8_t> row(w * 3);
    for (std::uint32_t y = 0; y < h; ++y) {
      for (auto& b : row) b = static_cast<std::uint8_t>((x = x * 1664525u + 1013904223u) >> 24);
      png.write_row(row);
      expect.push_back(0);
      expect.insert(expect.end(), row.begin(), row.end());
    }
    png.commit();
  }
  const Decoded d = decode(dir / "a.png");
  EXPECT_EQ(d.width, w);
  EXPECT_EQ(d.height, h);
  EXPECT_EQ(d.depth, 8);
  EXPECT_EQ(d.color, 2);
  EXPECT_GT(d.idat_chunks, 1);
  EXPECT_EQ(d.raw, expect);
}

TEST_F(PngWriterTest, Gray16Header) {
  {
    PngWriter png((dir / "g.png").string(), 3, 2, PngFormat::gray16);
    const std::uint8_t row[6] = {0xff, 0xff, 0x00, 0x01, 0x80, 0x00};
    png.write_row(row);
    png.write_row(row);
    png.commit();
  }
  const Decoded d = decode(dir / "g.png");
  EXPECT_EQ(d.depth, 16);
  EXPECT_EQ(d.color, 0);
  EXPECT_EQ(d.raw.size(), 2u * 7);
}

TEST_F(PngWriterTest, NothingAppearsUntilCommitted) {
  {
    PngWriter png((dir / "b.png").string(), 2, 2, PngFormat::gray8);
    const std::uint8_t row[2] = {1, 2};
    png.write_row(row);
  }  // destroyed with a row missing: no file, no temporary left behind
  EXPECT_TRUE(fs::is_empty(dir));
  PngWriter png((dir / "c.png").string(), 2, 2, PngFormat::gray8);
  const std::uint8_t row[2] = {1, 2};
  png.write_row(row);
  EXPECT_THROW(png.commit(), std::logic_error);  // a row short
  EXPECT_FALSE(fs::exists(dir / "c.png"));
}

TEST_F(PngWriterTest, MemoryHoldsTheFilesBytes) {
  // The service's GET /v1/image answers these bytes for what `vkpick frames` writes.
  const std::uint32_t w = 97, h = 300;
  std::vector<std::uint8_t> memory;
  {
    PngWriter file((dir / "m.png").string(), w, h, PngFormat::rgb8);
    PngWriter mem(memory, w, h, PngFormat::rgb8);
    std::uint32_t x = 777;
    std::vector<std::uint8_t> row(w * 3);
    for (std::uint32_t y = 0; y < h; ++y) {
      for (auto& b : row) b = static_cast<std::uint8_t>((x = x * 1664525u + 1013904223u) >> 24);
      file.write_row(row);
      mem.write_row(row);
    }
    file.commit();
    mem.commit();
  }
  std::ifstream in(dir / "m.png", std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                        std::istreambuf_iterator<char>());
  EXPECT_EQ(memory, bytes);
  EXPECT_GT(decode(dir / "m.png").idat_chunks, 1);
}

TEST(AtomicFileNames, TemporaryNames) {
  long pid = 0;
  EXPECT_TRUE(is_temporary_name("frame_00001.npy.tmp.123", &pid));
  EXPECT_EQ(pid, 123);
  EXPECT_FALSE(is_temporary_name("frame_00001.npy"));
  EXPECT_FALSE(is_temporary_name("frame.tmp.x"));
  EXPECT_FALSE(is_temporary_name(".tmp.12"));
}

TEST(FalseColor, StableDistinctAndNeverTheMissColour) {
  EXPECT_EQ(id_color(ColorFamily::triangle, 7), id_color(ColorFamily::triangle, 7));
  EXPECT_NE(id_color(ColorFamily::triangle, 7), id_color(ColorFamily::object, 7));
  std::set<Rgb8> seen;
  for (std::uint32_t id = 0; id < 1000; ++id) {
    const Rgb8 c = id_color(ColorFamily::triangle, id);
    EXPECT_NE(c, kMissColor);
    for (auto ch : c) EXPECT_GE(ch, 48);
    seen.insert(c);
  }
  EXPECT_GT(seen.size(), 990u);
}

}  // namespace
}  // namespace vkpick
