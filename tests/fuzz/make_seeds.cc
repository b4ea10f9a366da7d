// Writes the committed seed corpus of the codec fuzzers: small real encodings of synthetic and
// simulated clouds, in the fuzzers' input format ([u32 point count][body]).
//   make_seeds OUT_DIR
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "pointcull/codec.h"
#include "pointcull/payload_header.h"

namespace {

pointcull::PointCloud Cloud(int n, float spread, int seed) {
  pointcull::PointCloud c;
  std::uint32_t s = static_cast<std::uint32_t>(seed) * 2654435761u + 1;
  auto next = [&] {
    s = s * 1664525u + 1013904223u;
    return static_cast<float>(s >> 8) / static_cast<float>(1u << 24);
  };
  for (int i = 0; i < n; ++i) {
    c.points.push_back(pointcull::PointXYZRGB{spread * next(), spread * next(), 1.0F + spread * next(),
                                              static_cast<std::uint8_t>(255 * next()),
                                              static_cast<std::uint8_t>(255 * next()),
                                              static_cast<std::uint8_t>(255 * next()), 255});
  }
  c.width = static_cast<std::uint32_t>(c.points.size());
  c.height = 1;
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const std::string out = argv[1];
  const std::vector<std::pair<const char*, pointcull::Codec>> codecs = {
      {"voxel", pointcull::Codec::kVoxel}, {"raw", pointcull::Codec::kRaw},
      {"draco", pointcull::Codec::kDraco}, {"pcl_octree", pointcull::Codec::kPclOctree}};
  for (const auto& [name, codec] : codecs) {
    std::filesystem::create_directories(out + "/" + name);
    int k = 0;
    for (const int n : {1, 7, 60, 400}) {
      for (const float spread : {0.05F, 0.5F}) {
        pointcull::EncodeOptions options;
        options.codec = codec;
        auto payload = pointcull::EncodePayload(Cloud(n, spread, k), options);
        if (!payload.ok()) continue;
        const auto header = pointcull::ParsePayloadHeader(*payload, pointcull::DecodeLimits{});
        std::ofstream f(out + "/" + name + "/seed" + std::to_string(k++), std::ios::binary);
        const std::uint32_t points = header->point_count;
        f.write(reinterpret_cast<const char*>(&points), 4);
        f.write(reinterpret_cast<const char*>(payload->data() + pointcull::kPayloadHeaderBytes),
                static_cast<std::streamsize>(payload->size() - pointcull::kPayloadHeaderBytes));
      }
    }
    // The header fuzzer's seeds: whole payloads.
    std::filesystem::create_directories(out + "/payload_header");
    auto payload = pointcull::EncodePayload(Cloud(20, 0.2F, 99), pointcull::EncodeOptions{.codec = codec});
    if (payload.ok()) {
      std::ofstream(out + "/payload_header/" + name, std::ios::binary)
          .write(reinterpret_cast<const char*>(payload->data()), static_cast<std::streamsize>(payload->size()));
    }
  }
  return 0;
}
