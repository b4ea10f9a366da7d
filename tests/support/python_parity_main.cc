// For the Python tests (tests/python): a deterministic frame and its payloads as the C++ SDK
// encodes them, so the module's payloads can be compared byte for byte.
//   pointcull_python_parity DIR  ->  DIR/frame.f32 (N x 6 float32: x y z r g b), DIR/payload_<codec>.bin
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "pointcull/codec.h"

int main(int argc, char** argv) {
  using namespace pointcull;
  if (argc != 2) {
    std::fprintf(stderr, "usage: pointcull_python_parity DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  // A ball on a table seen from 1.2 m, 1 cm apart: 20,000-odd points with smooth colours.
  PointCloud cloud;
  for (int i = 0; i < 120; ++i) {
    for (int j = 0; j < 120; ++j) {
      const float x = -0.6F + 0.01F * static_cast<float>(i), z = 0.8F + 0.01F * static_cast<float>(j);
      cloud.points.push_back(PointXYZRGB{x, 0.3F, z, static_cast<std::uint8_t>(i), 90, static_cast<std::uint8_t>(j), 255});
    }
  }
  for (int a = 0; a < 100; ++a) {
    for (int b = 0; b < 60; ++b) {
      const float t = 6.2831853F * static_cast<float>(a) / 100.0F, p = 3.14159265F * static_cast<float>(b) / 60.0F;
      cloud.points.push_back(PointXYZRGB{0.1F * std::sin(p) * std::cos(t), 0.2F + 0.1F * std::cos(p),
                                         1.2F + 0.1F * std::sin(p) * std::sin(t), 200,
                                         static_cast<std::uint8_t>(a * 2), static_cast<std::uint8_t>(b * 4), 255});
    }
  }
  std::ofstream frame(dir + "/frame.f32", std::ios::binary);
  for (const PointXYZRGB& p : cloud.points) {
    const float v[6] = {p.x, p.y, p.z, static_cast<float>(p.r), static_cast<float>(p.g), static_cast<float>(p.b)};
    frame.write(reinterpret_cast<const char*>(v), sizeof v);
  }
  for (Codec codec : {Codec::kRaw, Codec::kVoxel, Codec::kDraco}) {
    EncodeOptions options;
    options.codec = codec;
    const auto payload = EncodePayload(cloud, options);
    if (!payload.ok()) {
      std::fprintf(stderr, "%s: %s\n", CodecName(codec), payload.status().ToString().c_str());
      return 1;
    }
    std::ofstream(dir + "/payload_" + CodecName(codec) + ".bin", std::ios::binary)
        .write(reinterpret_cast<const char*>(payload->data()), static_cast<std::streamsize>(payload->size()));
  }
  std::printf("%zu points\n", cloud.size());
  return 0;
}
