// A deterministic frame and its payloads as this build of the C++ SDK makes them, for comparing byte
// for byte: the Python module's against C++ (tests/python), arm64's against x86-64's
// (tests/integration/cross_arm64_test.sh).
//   pointcull_payload_parity DIR [FRAME]  ->  DIR/frame.f32 (N x 6 float32: x y z r g b; FRAME's
//                                     points when given, so another machine encodes the same bits),
//                                     DIR/payload_<codec>.bin for each codec in this build,
//                                     DIR/culled.bin (the culler's payload: filter, voxels, entropy)
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "pointcull/codec.h"
#include "pointcull/culler.h"

int main(int argc, char** argv) {
  using namespace pointcull;
  if (argc != 2 && argc != 3) {
    std::fprintf(stderr, "usage: pointcull_payload_parity DIR [FRAME]\n");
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
  for (int a = 0; a < 100 && argc == 2; ++a) {
    for (int b = 0; b < 60; ++b) {
      const float t = 6.2831853F * static_cast<float>(a) / 100.0F, p = 3.14159265F * static_cast<float>(b) / 60.0F;
      cloud.points.push_back(PointXYZRGB{0.1F * std::sin(p) * std::cos(t), 0.2F + 0.1F * std::cos(p),
                                         1.2F + 0.1F * std::sin(p) * std::sin(t), 200,
                                         static_cast<std::uint8_t>(a * 2), static_cast<std::uint8_t>(b * 4), 255});
    }
  }
  if (argc == 3) {
    // libm's sin and cos differ in the last bit between machines: take the frame as given.
    cloud.points.clear();
    std::ifstream in(argv[2], std::ios::binary);
    for (float v[6]; in.read(reinterpret_cast<char*>(v), sizeof v);) {
      cloud.points.push_back(PointXYZRGB{v[0], v[1], v[2], static_cast<std::uint8_t>(v[3]),
                                         static_cast<std::uint8_t>(v[4]), static_cast<std::uint8_t>(v[5]), 255});
    }
  }
  std::ofstream frame(dir + "/frame.f32", std::ios::binary);
  for (const PointXYZRGB& p : cloud.points) {
    const float v[6] = {p.x, p.y, p.z, static_cast<float>(p.r), static_cast<float>(p.g), static_cast<float>(p.b)};
    frame.write(reinterpret_cast<const char*>(v), sizeof v);
  }
  for (Codec codec : {Codec::kRaw, Codec::kVoxel, Codec::kDraco}) {
    if (!CodecInThisBuild(codec)) continue;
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
  auto culler = Culler::Create(CullerOptions{});
  if (!culler.ok()) return 1;
  const CullResult culled = (*culler)->Process(cloud, std::chrono::steady_clock::now());
  if (culled.outcome != CullOutcome::kEncoded) {
    std::fprintf(stderr, "the culler did not encode the frame: %s\n", culled.error.ToString().c_str());
    return 1;
  }
  std::ofstream(dir + "/culled.bin", std::ios::binary)
      .write(reinterpret_cast<const char*>(culled.payload.data()), static_cast<std::streamsize>(culled.payload.size()));
  std::printf("%zu points, entropy %.17g\n", cloud.size(), culled.entropy);
  return 0;
}
