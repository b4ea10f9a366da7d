// Voxel codec: PointCull's own coder for filtered frames, whose points are (mostly) one centroid per
// occupied world-aligned voxel. Draco's kd-tree coder spends 16-20 bits a point on such frames and
// PCL's octree coder ~29; this one codes
//   geometry   the occupied voxels as a depth-first octree of child masks (bit-tree contexts per
//              level), plus a flag per voxel for extra points in it,
//   offsets    each point's position inside its voxel, `offset_bits` per axis,
//   colour     each channel quantized to `color_bits`, as the residual from the previous point in
//              octree order (neighbours in that order are neighbours in space),
// all with one adaptive binary range coder.
//
// Body layout: f32 voxel edge, i32 origin x y z (voxel units), u8 depth, u8 offset bits,
// u8 colour bits, u8 reserved (0), then the range-coded stream.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>

#include "codec_bodies.h"
#include "range_coder.h"

namespace pointcull::detail {
namespace {

constexpr std::size_t kBodyHeaderBytes = 20;
constexpr int kMaxDepth = 21;  // 63-bit Morton codes
constexpr int kMaxOffsetBits = 4;
constexpr std::int64_t kMaxVoxelCoordinate = std::int64_t{1} << 30;

std::uint64_t Spread(std::uint64_t v) {
  // Inserts two zero bits between each of the low 21 bits.
  v &= 0x1FFFFF;
  v = (v | (v << 32)) & 0x1F00000000FFFFULL;
  v = (v | (v << 16)) & 0x1F0000FF0000FFULL;
  v = (v | (v << 8)) & 0x100F00F00F00F00FULL;
  v = (v | (v << 4)) & 0x10C30C30C30C30C3ULL;
  v = (v | (v << 2)) & 0x1249249249249249ULL;
  return v;
}

std::uint32_t Compact(std::uint64_t v) {
  v &= 0x1249249249249249ULL;
  v = (v ^ (v >> 2)) & 0x10C30C30C30C30C3ULL;
  v = (v ^ (v >> 4)) & 0x100F00F00F00F00FULL;
  v = (v ^ (v >> 8)) & 0x1F0000FF0000FFULL;
  v = (v ^ (v >> 16)) & 0x1F00000000FFFFULL;
  v = (v ^ (v >> 32)) & 0x1FFFFF;
  return static_cast<std::uint32_t>(v);
}

std::uint64_t Morton(std::uint64_t x, std::uint64_t y, std::uint64_t z) {
  return Spread(x) | (Spread(y) << 1) | (Spread(z) << 2);
}

// Adaptive contexts shared by encoder and decoder (they must evolve identically).
struct Contexts {
  std::array<std::array<Probability, 256>, kMaxDepth> masks;
  Probability more_points;
  std::array<std::array<Probability, 1 << kMaxOffsetBits>, 3> offsets;
  // colours[0]: green residual; [1 + k], [3 + k]: red, blue given green's residual was zero (k = 0)
  // or not (k = 1): a flat patch stays flat in all three channels.
  std::array<std::array<Probability, 256>, 5> colours;

  Contexts() {
    for (auto& level : masks) level.fill(kProbabilityHalf);
    more_points = kProbabilityHalf;
    for (auto& axis : offsets) axis.fill(kProbabilityHalf);
    for (auto& channel : colours) channel.fill(kProbabilityHalf);
  }
};

void PutU32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
std::uint32_t GetU32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

struct Coded {
  std::uint64_t code;
  std::uint32_t index;
};

// Depth-first: the child mask of the node covering codes[lo, hi) at `level`, then its children.
void EncodeNode(RangeEncoder& enc, Contexts& ctx, const std::vector<Coded>& codes, std::size_t lo,
                std::size_t hi, int level) {
  const int shift = 3 * level;
  std::uint32_t mask = 0;
  for (std::size_t i = lo; i < hi; ++i) mask |= 1U << ((codes[i].code >> shift) & 7U);
  enc.EncodeTree(ctx.masks[static_cast<std::size_t>(level)].data(), 8, mask);
  std::size_t start = lo;
  while (start < hi) {
    const std::uint64_t child = (codes[start].code >> shift) & 7U;
    std::size_t end = start + 1;
    while (end < hi && ((codes[end].code >> shift) & 7U) == child) ++end;
    if (level == 0) {
      for (std::size_t extra = start + 1; extra < end; ++extra) enc.EncodeBit(ctx.more_points, 1);
      enc.EncodeBit(ctx.more_points, 0);
    } else {
      EncodeNode(enc, ctx, codes, start, end, level - 1);
    }
    start = end;
  }
}

class Decoder {
 public:
  Decoder(RangeDecoder& dec, Contexts& ctx, std::uint32_t max_points)
      : dec_(dec), ctx_(ctx), max_points_(max_points) {}

  // Returns false as soon as the stream proves malformed: an empty mask (every internal node has a
  // child), more points than declared, or reading far past the end of the input.
  bool Node(std::uint64_t prefix, int level) {
    const std::uint32_t mask = dec_.DecodeTree(ctx_.masks[static_cast<std::size_t>(level)].data(), 8);
    if (mask == 0 || dec_.overrun() > 8) return false;
    for (std::uint32_t child = 0; child < 8; ++child) {
      if ((mask & (1U << child)) == 0) continue;
      const std::uint64_t code = (prefix << 3) | child;
      if (level == 0) {
        do {
          if (codes.size() >= max_points_) return false;
          codes.push_back(code);
        } while (dec_.DecodeBit(ctx_.more_points) == 1 && dec_.overrun() <= 8);
        if (dec_.overrun() > 8) return false;
      } else if (!Node(code, level - 1)) {
        return false;
      }
    }
    return true;
  }

  std::vector<std::uint64_t> codes;

 private:
  RangeDecoder& dec_;
  Contexts& ctx_;
  std::uint32_t max_points_;
};

std::uint8_t ExpandColour(std::uint32_t q, int bits) {
  const int shift = 8 - bits;
  if (shift == 0) return static_cast<std::uint8_t>(q);
  return static_cast<std::uint8_t>((q << shift) | (1U << (shift - 1)));
}

}  // namespace

Status AppendVoxelBody(const PointCloud& cloud, const EncodeOptions& options,
                       std::vector<std::uint8_t>& out) {
  const double voxel = options.voxel_size_m;
  const int offset_bits = options.voxel_offset_bits;
  const int color_bits = options.voxel_color_bits;
  if (!(voxel >= 1e-4 && voxel <= 10.0)) {
    return Status(ErrorCode::kInvalidArgument, "voxel_size_m must be 0.0001..10");
  }
  if (offset_bits < 0 || offset_bits > kMaxOffsetBits || color_bits < 1 || color_bits > 8) {
    return Status(ErrorCode::kInvalidArgument, "voxel_offset_bits 0..4, voxel_color_bits 1..8");
  }
  const std::size_t n = cloud.points.size();
  std::vector<std::array<std::int64_t, 3>> cells(n);
  std::array<std::int64_t, 3> lo{INT64_MAX, INT64_MAX, INT64_MAX};
  std::array<std::int64_t, 3> hi{INT64_MIN, INT64_MIN, INT64_MIN};
  for (std::size_t i = 0; i < n; ++i) {
    const PointXYZRGB& p = cloud.points[i];
    const double c[3] = {p.x / voxel, p.y / voxel, p.z / voxel};
    for (int a = 0; a < 3; ++a) {
      if (!(std::abs(c[a]) < static_cast<double>(kMaxVoxelCoordinate))) {
        return Status(ErrorCode::kInvalidArgument, "point too far from the origin for the voxel codec");
      }
      cells[i][a] = static_cast<std::int64_t>(std::floor(c[a]));
      lo[a] = std::min(lo[a], cells[i][a]);
      hi[a] = std::max(hi[a], cells[i][a]);
    }
  }
  int depth = 1;
  if (n > 0) {
    const std::int64_t extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
    while (depth < kMaxDepth && (std::int64_t{1} << depth) <= extent) ++depth;
    if ((std::int64_t{1} << depth) <= extent) {
      return Status(ErrorCode::kInvalidArgument, "cloud spans more than 2^21 voxels");
    }
  } else {
    lo = {0, 0, 0};
  }

  std::uint32_t voxel_bits;
  const float voxel_f = static_cast<float>(voxel);
  std::memcpy(&voxel_bits, &voxel_f, sizeof(voxel_bits));
  PutU32(out, voxel_bits);
  for (int a = 0; a < 3; ++a) PutU32(out, static_cast<std::uint32_t>(static_cast<std::int32_t>(lo[a])));
  out.push_back(static_cast<std::uint8_t>(depth));
  out.push_back(static_cast<std::uint8_t>(offset_bits));
  out.push_back(static_cast<std::uint8_t>(color_bits));
  out.push_back(0);
  if (n == 0) return Status();

  std::vector<Coded> codes(n);
  for (std::size_t i = 0; i < n; ++i) {
    codes[i] = Coded{Morton(static_cast<std::uint64_t>(cells[i][0] - lo[0]),
                            static_cast<std::uint64_t>(cells[i][1] - lo[1]),
                            static_cast<std::uint64_t>(cells[i][2] - lo[2])),
                     static_cast<std::uint32_t>(i)};
  }
  std::sort(codes.begin(), codes.end(),
            [](const Coded& a, const Coded& b) { return a.code < b.code; });

  auto ctx = std::make_unique<Contexts>();
  RangeEncoder enc(out);
  EncodeNode(enc, *ctx, codes, 0, n, depth - 1);
  const int steps = 1 << offset_bits;
  const int colour_shift = 8 - color_bits;
  std::array<std::uint32_t, 3> previous{0, 0, 0};
  for (const Coded& c : codes) {
    const PointXYZRGB& p = cloud.points[c.index];
    if (offset_bits > 0) {
      const double pos[3] = {p.x / voxel, p.y / voxel, p.z / voxel};
      for (int a = 0; a < 3; ++a) {
        const double frac = pos[a] - static_cast<double>(cells[c.index][a]);
        const int q = std::clamp(static_cast<int>(frac * steps), 0, steps - 1);
        enc.EncodeTree(ctx->offsets[static_cast<std::size_t>(a)].data(), offset_bits,
                       static_cast<std::uint32_t>(q));
      }
    }
    const std::uint32_t rgb[3] = {static_cast<std::uint32_t>(p.r >> colour_shift),
                                  static_cast<std::uint32_t>(p.g >> colour_shift),
                                  static_cast<std::uint32_t>(p.b >> colour_shift)};
    // Green's step from the previous point predicts red's and blue's (a change of light or
    // surface moves all three): code green's residual, then the others' difference from it.
    const std::uint32_t modulus_mask = (1U << color_bits) - 1U;
    const std::uint32_t green = (rgb[1] - previous[1]) & modulus_mask;
    const std::size_t k = green == 0 ? 0 : 1;
    enc.EncodeTree(ctx->colours[0].data(), color_bits, green);
    enc.EncodeTree(ctx->colours[1 + k].data(), color_bits, (rgb[0] - previous[0] - green) & modulus_mask);
    enc.EncodeTree(ctx->colours[3 + k].data(), color_bits, (rgb[2] - previous[2] - green) & modulus_mask);
    previous = {rgb[0], rgb[1], rgb[2]};
  }
  enc.Finish();
  return Status();
}

Status DecodeVoxelBody(std::span<const std::uint8_t> body, const PayloadHeader& header,
                       PointCloud& out) {
  if (body.size() < kBodyHeaderBytes) return Status(ErrorCode::kTruncated, "voxel body too short");
  const std::uint8_t* p = body.data();
  float voxel_f = 0;
  const std::uint32_t voxel_bits = GetU32(p);
  std::memcpy(&voxel_f, &voxel_bits, sizeof(voxel_f));
  const double voxel = voxel_f;
  const std::int64_t origin[3] = {static_cast<std::int32_t>(GetU32(p + 4)),
                                  static_cast<std::int32_t>(GetU32(p + 8)),
                                  static_cast<std::int32_t>(GetU32(p + 12))};
  const int depth = p[16], offset_bits = p[17], color_bits = p[18];
  if (!(voxel >= 1e-4 && voxel <= 10.0) || depth < 1 || depth > kMaxDepth || offset_bits > kMaxOffsetBits ||
      color_bits < 1 || color_bits > 8 || p[19] != 0) {
    return Status(ErrorCode::kCorrupt, "voxel body parameters out of range");
  }
  auto ctx = std::make_unique<Contexts>();
  RangeDecoder dec(body.subspan(kBodyHeaderBytes));
  Decoder tree(dec, *ctx, header.point_count);
  tree.codes.reserve(header.point_count);
  if (!tree.Node(0, depth - 1)) {
    return Status(ErrorCode::kCorrupt, "voxel octree stream is malformed");
  }
  if (tree.codes.size() != header.point_count) {
    return Status(ErrorCode::kPointCountMismatch,
                  "voxel stream holds " + std::to_string(tree.codes.size()) +
                      " points, header declares " + std::to_string(header.point_count));
  }
  const int steps = 1 << offset_bits;
  const std::uint32_t modulus_mask = (1U << color_bits) - 1U;
  std::array<std::uint32_t, 3> previous{0, 0, 0};
  out.points.resize(tree.codes.size());
  for (std::size_t i = 0; i < tree.codes.size(); ++i) {
    const std::uint64_t code = tree.codes[i];
    const std::int64_t cell[3] = {origin[0] + Compact(code), origin[1] + Compact(code >> 1),
                                  origin[2] + Compact(code >> 2)};
    double frac[3] = {0.5, 0.5, 0.5};
    if (offset_bits > 0) {
      for (int a = 0; a < 3; ++a) {
        const std::uint32_t q =
            dec.DecodeTree(ctx->offsets[static_cast<std::size_t>(a)].data(), offset_bits);
        frac[a] = (q + 0.5) / steps;
      }
    }
    PointXYZRGB& pt = out.points[i];
    pt.x = static_cast<float>((static_cast<double>(cell[0]) + frac[0]) * voxel);
    pt.y = static_cast<float>((static_cast<double>(cell[1]) + frac[1]) * voxel);
    pt.z = static_cast<float>((static_cast<double>(cell[2]) + frac[2]) * voxel);
    const std::uint32_t green = dec.DecodeTree(ctx->colours[0].data(), color_bits);
    const std::size_t k = green == 0 ? 0 : 1;
    const std::uint32_t red = dec.DecodeTree(ctx->colours[1 + k].data(), color_bits);
    const std::uint32_t blue = dec.DecodeTree(ctx->colours[3 + k].data(), color_bits);
    previous[0] = (previous[0] + green + red) & modulus_mask;
    previous[1] = (previous[1] + green) & modulus_mask;
    previous[2] = (previous[2] + green + blue) & modulus_mask;
    pt.r = ExpandColour(previous[0], color_bits);
    pt.g = ExpandColour(previous[1], color_bits);
    pt.b = ExpandColour(previous[2], color_bits);
    pt.a = 255;
  }
  if (dec.overrun() > 0) return Status(ErrorCode::kTruncated, "voxel stream ends early");
  if (!dec.ConsumedExactly()) {
    return Status(ErrorCode::kCorrupt, "voxel stream has bytes after its last symbol");
  }
  out.width = static_cast<std::uint32_t>(out.points.size());
  out.height = 1;
  return Status();
}

}  // namespace pointcull::detail
