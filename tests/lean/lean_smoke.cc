// What a robot does with the lean SDK, offline: cull a synthetic frame, encode it with the codecs
// the build has and decode it back, and hear a clear error for the codec it does not have.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "pointcull/codec.h"
#include "pointcull/culler.h"

namespace {

int Fail(const char* what, const pointcull::Status& s) {
  std::printf("lean smoke: FAIL %s: %s\n", what, s.ToString().c_str());
  return 1;
}

}  // namespace

int main() {
  using namespace pointcull;
  // A 40 x 30 cm box face at 1.5 m above a floor plane, 1 cm apart.
  PointCloud frame;
  for (int i = 0; i < 160; ++i) {
    for (int j = 0; j < 160; ++j) {
      const float x = -0.8F + 0.01F * static_cast<float>(i), z = 0.8F + 0.01F * static_cast<float>(j);
      frame.points.push_back(PointXYZRGB{x, 0.5F, z, 90, 90, 90, 255});
    }
  }
  for (int i = 0; i < 40; ++i) {
    for (int j = 0; j < 30; ++j) {
      frame.points.push_back(PointXYZRGB{-0.2F + 0.01F * static_cast<float>(i), 0.5F - 0.01F * static_cast<float>(j),
                                         1.5F, 200, 120, 40, 255});
    }
  }
  frame.width = static_cast<std::uint32_t>(frame.points.size());
  auto culler = Culler::Create(CullerOptions{});
  if (!culler.ok()) return Fail("culler", culler.status());
  const CullResult r = (*culler)->Process(frame, std::chrono::steady_clock::now());
  if (r.outcome != CullOutcome::kEncoded) return Fail("first frame not encoded", r.error);
  auto decoded = DecodePayload(r.payload, DecodeLimits{});
  if (!decoded.ok()) return Fail("decode the culler's payload", decoded.status());
  std::printf("lean smoke: culled frame of %zu points -> %u voxels, %zu payload bytes, decoded %zu\n",
              frame.size(), r.point_count, r.payload.size(), decoded->size());
  for (Codec codec : {Codec::kRaw, Codec::kVoxel, Codec::kDraco, Codec::kPclOctree}) {
    EncodeOptions options;
    options.codec = codec;
    auto payload = EncodePayload(*decoded, options);
    if (CodecInThisBuild(codec)) {
      if (!payload.ok()) return Fail(CodecName(codec), payload.status());
      auto back = DecodePayload(*payload, DecodeLimits{});
      if (!back.ok()) return Fail(CodecName(codec), back.status());
      std::printf("lean smoke: %s round trip %zu -> %zu points\n", CodecName(codec), decoded->size(), back->size());
    } else {
      if (payload.ok() || payload.status().code() != ErrorCode::kCodecMismatch) {
        return Fail("an absent codec must say so", payload.status());
      }
      std::printf("lean smoke: %s absent: %s\n", CodecName(codec), payload.status().message().c_str());
    }
  }
  std::printf("lean smoke: ok\n");
  return 0;
}
