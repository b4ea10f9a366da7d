// The simulator's PNG files decode to the pixels written: signature, chunk CRCs and the zlib
// stream checked with zlib itself.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "sim/png_writer.h"

namespace pointcull::sim {
namespace {

std::uint32_t U32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) | (std::uint32_t{b[at + 2]} << 8) | b[at + 3];
}

TEST(PngWriterTest, AnImageDecodesToItsPixelsWithValidChunks) {
  const int width = 300, height = 250;  // rows over 64 kB in all: more than one deflate block
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width) * height * 3);
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<std::uint8_t>((i * 7) ^ (i >> 9));
  const std::string path = (std::filesystem::temp_directory_path() / "pointcull_png_writer_test.png").string();
  ASSERT_TRUE(WritePng(path, width, height, rgb).ok());
  std::ifstream in(path, std::ios::binary);
  const std::vector<std::uint8_t> png((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::remove(path.c_str());
  ASSERT_GT(png.size(), 8U);
  EXPECT_EQ(std::string(png.begin() + 1, png.begin() + 4), "PNG");

  std::vector<std::uint8_t> idat;
  std::vector<std::string> types;
  for (std::size_t at = 8; at + 12 <= png.size();) {
    const std::uint32_t length = U32(png, at);
    ASSERT_LE(at + 12 + length, png.size());
    const std::string type(png.begin() + static_cast<std::ptrdiff_t>(at + 4), png.begin() + static_cast<std::ptrdiff_t>(at + 8));
    types.push_back(type);
    const std::uint32_t crc = static_cast<std::uint32_t>(crc32(0, png.data() + at + 4, length + 4));
    EXPECT_EQ(U32(png, at + 8 + length), crc) << type;
    if (type == "IHDR") {
      EXPECT_EQ(U32(png, at + 8), static_cast<std::uint32_t>(width));
      EXPECT_EQ(U32(png, at + 12), static_cast<std::uint32_t>(height));
    }
    if (type == "IDAT") idat.insert(idat.end(), png.begin() + static_cast<std::ptrdiff_t>(at + 8),
                                    png.begin() + static_cast<std::ptrdiff_t>(at + 8 + length));
    at += 12 + length;
  }
  EXPECT_EQ(types, (std::vector<std::string>{"IHDR", "IDAT", "IEND"}));

  uLongf raw_size = static_cast<uLongf>(height) * (1 + width * 3);
  std::vector<std::uint8_t> raw(raw_size);
  ASSERT_EQ(uncompress(raw.data(), &raw_size, idat.data(), static_cast<uLong>(idat.size())), Z_OK);
  ASSERT_EQ(raw_size, raw.size());
  for (int y = 0; y < height; ++y) {
    const std::size_t row = static_cast<std::size_t>(y) * (1 + width * 3);
    ASSERT_EQ(raw[row], 0) << "filter type of row " << y;
    ASSERT_TRUE(std::equal(raw.begin() + static_cast<std::ptrdiff_t>(row + 1),
                           raw.begin() + static_cast<std::ptrdiff_t>(row + 1 + width * 3),
                           rgb.begin() + static_cast<std::ptrdiff_t>(y) * width * 3))
        << "row " << y;
  }
  EXPECT_LT(idat.size(), rgb.size()) << "compressed";
}

}  // namespace
}  // namespace pointcull::sim
