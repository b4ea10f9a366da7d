#include "sim/png_writer.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <fstream>

namespace pointcull::sim {
namespace {

void PutU32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 3; i >= 0; --i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

void Chunk(std::vector<std::uint8_t>& png, const char* type, const std::vector<std::uint8_t>& data) {
  PutU32(png, static_cast<std::uint32_t>(data.size()));
  std::vector<std::uint8_t> body(type, type + 4);
  body.insert(body.end(), data.begin(), data.end());
  png.insert(png.end(), body.begin(), body.end());
  PutU32(png, static_cast<std::uint32_t>(crc32(0, body.data(), static_cast<uInt>(body.size()))));
}

}  // namespace

Status WritePng(const std::string& path, int width, int height, const std::vector<std::uint8_t>& rgb) {
  std::vector<std::uint8_t> raw;  // filter byte 0 per row, then the row
  for (int y = 0; y < height; ++y) {
    raw.push_back(0);
    const auto row = rgb.begin() + static_cast<std::ptrdiff_t>(y) * width * 3;
    raw.insert(raw.end(), row, row + width * 3);
  }
  // PNG's image data is a zlib stream: zlib writes it (compressed, with its Adler-32) and the
  // chunks' CRC-32.
  uLongf z_size = compressBound(static_cast<uLong>(raw.size()));
  std::vector<std::uint8_t> z(z_size);
  if (compress2(z.data(), &z_size, raw.data(), static_cast<uLong>(raw.size()), Z_BEST_SPEED) != Z_OK) {
    return Status(ErrorCode::kInternal, "zlib could not compress the image of " + path);
  }
  z.resize(z_size);
  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::vector<std::uint8_t> ihdr;
  PutU32(ihdr, static_cast<std::uint32_t>(width));
  PutU32(ihdr, static_cast<std::uint32_t>(height));
  ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});
  Chunk(png, "IHDR", ihdr);
  Chunk(png, "IDAT", z);
  Chunk(png, "IEND", {});
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  return out ? Status() : Status(ErrorCode::kIo, "cannot write " + path);
}

Status WriteFramePng(const std::string& path, const SimFrame& frame, int step) {
  step = std::max(1, step);
  const int fw = static_cast<int>(frame.cloud.width), fh = static_cast<int>(frame.cloud.height);
  const int w = fw / step, h = fh / step;
  static constexpr std::array<std::array<std::uint8_t, 3>, 7> kClassColours = {{
      {110, 110, 110},  // floor
      {230, 160, 40},   // box
      {220, 40, 40},    // coffee can
      {60, 120, 230},   // water heater
      {240, 240, 120},  // paper roll
      {150, 60, 200},   // shoe
      {40, 200, 120},   // shuttle
  }};
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(2 * w) * static_cast<std::size_t>(h) * 3, 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y * step) * static_cast<std::size_t>(fw) +
                            static_cast<std::size_t>(x * step);
      const PointXYZRGB& p = frame.cloud.points[i];
      std::uint8_t* left = &rgb[(static_cast<std::size_t>(y) * static_cast<std::size_t>(2 * w) +
                                 static_cast<std::size_t>(x)) * 3];
      if (p.IsFinite()) left[0] = p.r, left[1] = p.g, left[2] = p.b;
      std::uint8_t* right = left + static_cast<std::size_t>(w) * 3;
      if (frame.object_id[i] != kNoHit) {
        const auto& c = kClassColours[std::min<std::size_t>(frame.class_id[i], 6)];
        right[0] = c[0], right[1] = c[1], right[2] = c[2];
      }
    }
  }
  return WritePng(path, 2 * w, h, rgb);
}

}  // namespace pointcull::sim
