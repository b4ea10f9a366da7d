// Voxel codec: PointCull's own coder for filtered frames, whose points are (mostly) one centroid per
// occupied world-aligned voxel. Draco's kd-tree coder spends 16-20 bits a point on such frames and
// PCL's octree coder ~29; this one codes
//   geometry   the occupied voxels as an octree of child masks, breadth first (one model for the
//              leaves' parents, one for their parents, one for the few nodes above), plus a list
//              of the voxels holding more than one point (the filter's frames have a handful),
//   colour     each channel quantized to `color_bits`, as the residual from the previous point in
//              Morton order (neighbours in that order are neighbours in space): green's residual,
//              then red's and blue's difference from it, modelled by whether green's was zero,
//   offsets    each point's position inside its voxel, `offset_bits` per axis, stored as plain
//              bits: at 1 bit per axis they are uniform and an entropy coder gains nothing on them.
// Masks and colours go through one static-model rANS stream (rans_coder.h).
//
// Body layout: f32 voxel edge, i32 origin x y z (voxel units), u8 depth, u8 offset bits,
// u8 colour bits, u8 flags (bit 0: one point per voxel), the models' frequency tables, unless
// bit 0 is set the extra-point list, u32 length of the rANS stream, the stream, then the packed
// offset bits (exactly what the point count needs).
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <string>

#include "codec_bodies.h"
#include "morton.h"
#include "rans_coder.h"
#include "uninitialized_vector.h"

namespace pointcull::detail {
namespace {

constexpr std::size_t kBodyHeaderBytes = 20;
constexpr int kMaxOffsetBits = 4;
constexpr std::int64_t kMaxVoxelCoordinate = std::int64_t{1} << 30;
constexpr std::uint8_t kOnePointPerVoxel = 1;

// The models shared by encoder and decoder, in the order their tables travel.
// Masks: one model for the leaves' parents, one for every level above (few nodes; a table each
// would cost more than it saves). Colours, per point in Morton order: green's residual given the
// previous point's green residual was zero or not (flat and textured stretches differ), then red's
// and blue's residuals given this green residual was zero (k = 0) or not (k = 1) (a flat patch
// stays flat in all three channels), as one joint symbol when they fit a byte (colour bits <= 4:
// one rANS step fewer per point, and the pair's correlation is modelled), else red and blue apart.
constexpr std::uint32_t kMaskModels = 0;
constexpr std::uint32_t kGreenModels = 2;
constexpr std::uint32_t kRedModels = 4;   // the joint red-blue symbol when colour bits <= 4
constexpr std::uint32_t kBlueModels = 6;  // unused (empty) when joint
constexpr std::size_t kModelCount = 8;
constexpr int kMaxJointColourBits = 4;

struct Models {
  explicit Models(int color_bits) {
    const bool joint = color_bits <= kMaxJointColourBits;
    for (std::uint32_t k = 0; k < 2; ++k) {
      all[kGreenModels + k] = RansModel(1 << color_bits);
      all[kRedModels + k] = RansModel(1 << (joint ? 2 * color_bits : color_bits));
      all[kBlueModels + k] = RansModel(joint ? 1 : 1 << color_bits);
    }
  }
  static std::uint32_t MaskModel(int level) { return kMaskModels + (level == 0 ? 0U : 1U); }
  std::array<RansModel, kModelCount> all;
};

// Voxels holding more than one point are exceptions (the filter emits one centroid per voxel; a
// few land in a neighbour by rounding): listed as (voxel index delta, extra points) varints
// instead of a flag coded for every voxel.
void PutVarint(std::vector<std::uint8_t>& out, std::uint64_t v) {
  while (v >= 0x80) {
    out.push_back(static_cast<std::uint8_t>(v | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<std::uint8_t>(v));
}
bool GetVarint(std::span<const std::uint8_t> in, std::size_t& pos, std::uint64_t& v) {
  v = 0;
  for (int shift = 0; shift < 35; shift += 7) {
    if (pos >= in.size()) return false;
    const std::uint8_t b = in[pos++];
    v |= std::uint64_t{b & 0x7FU} << shift;
    if ((b & 0x80) == 0) return true;
  }
  return false;
}

void PutU32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
std::uint32_t GetU32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

std::uint8_t ExpandColour(std::uint32_t q, int bits) {
  const int shift = 8 - bits;
  if (shift == 0) return static_cast<std::uint8_t>(q);
  return static_cast<std::uint8_t>((q << shift) | (1U << (shift - 1)));
}

std::size_t OffsetBytes(std::size_t points, int offset_bits) {
  return (points * 3 * static_cast<std::size_t>(offset_bits) + 7) / 8;
}

// The colour residual model of one point, shared by both directions.
struct ColourSymbols {
  std::uint32_t green, red, blue;
  std::size_t green_moved;  // 0 when green's residual is zero, else 1 (picks red's and blue's model)
};

ColourSymbols ColourResidual(const std::array<std::uint32_t, 3>& rgb,
                             const std::array<std::uint32_t, 3>& previous, std::uint32_t mask) {
  // Green's step from the previous point predicts red's and blue's (a change of light or surface
  // moves all three): code green's residual, then the others' difference from it.
  const std::uint32_t green = (rgb[1] - previous[1]) & mask;
  return ColourSymbols{green, (rgb[0] - previous[0] - green) & mask,
                       (rgb[2] - previous[2] - green) & mask, green == 0 ? 0U : 1U};
}

// The decoder's octree: nodes breadth first, each held as its three coordinates packed 21 bits
// apart (a child doubles them and adds its octant's bits), so no Morton decoding is needed per
// voxel. Every node has a child and every voxel a point, so no level can hold more nodes than the
// declared points: that bounds the work a hostile stream causes.
constexpr int kField = 21;
constexpr std::uint64_t kFieldMask = (std::uint64_t{1} << kField) - 1;
constexpr std::array<std::uint64_t, 8> kOctant = [] {
  std::array<std::uint64_t, 8> t{};
  for (std::uint64_t c = 0; c < 8; ++c) {
    t[c] = (c & 1) | (((c >> 1) & 1) << kField) | (((c >> 2) & 1) << (2 * kField));
  }
  return t;
}();
// Per mask, its children's octant offsets: all eight are written and the cursor moves by the
// mask's population, so expanding a node has no data-dependent branch.
constexpr auto kExpansion = [] {
  std::array<std::array<std::uint64_t, 8>, 256> t{};
  for (std::uint32_t mask = 0; mask < 256; ++mask) {
    std::size_t k = 0;
    for (std::uint32_t c = 0; c < 8; ++c) {
      if ((mask >> c) & 1U) t[mask][k++] = kOctant[c];
    }
  }
  return t;
}();
constexpr auto kPopulation = [] {
  std::array<std::uint8_t, 256> t{};
  for (std::uint32_t mask = 0; mask < 256; ++mask) t[mask] = static_cast<std::uint8_t>(std::popcount(mask));
  return t;
}();

// The decoding stages are functions of their own (kept out of line): inside one large function
// the compiler spilled the rANS states of the hot loops, costing 10-20 % of each.
[[gnu::noinline]] Status DecodeOctree(RansDecoder& rans, const Models& models, int depth, std::size_t n,
                                      UninitializedVector<std::uint64_t>& voxels) {
  UninitializedVector<std::uint64_t> nodes(1, 0), children(n + 8);
  nodes.reserve(n + 8);
  const char* damage = nullptr;
  for (int level = depth - 1; level >= 0; --level) {
    const RansModel& model = models.all[Models::MaskModel(level)];
    std::size_t count = 0;
    auto expand = [&](std::uint64_t node, std::uint32_t mask) {
      if (mask == 0) {
        damage = "voxel octree has an empty node";
        return false;
      }
      const std::uint64_t doubled = node << 1;
      std::uint64_t* const to = children.data() + count;
      for (std::size_t k = 0; k < 8; ++k) to[k] = doubled | kExpansion[mask][k];
      count += kPopulation[mask];
      if (count > n) damage = "voxel octree holds more voxels than the header's points";
      return count <= n;
    };
    // Nodes two at a time, one per rANS state (see RansDecoder::Pairs).
    RansDecoder::Pairs pairs(rans);
    const std::size_t nodes_here = nodes.size();
    std::size_t j = 0;
    for (; j + 1 < nodes_here; j += 2) {
      const std::uint32_t first = pairs.First(model), second = pairs.Second(model);
      if (!expand(nodes[j], first) || !expand(nodes[j + 1], second)) return Status(ErrorCode::kCorrupt, damage);
    }
    if (j < nodes_here && !expand(nodes[j], pairs.First(model))) return Status(ErrorCode::kCorrupt, damage);
    pairs.Release(nodes_here);
    nodes.swap(children);
    nodes.resize(count);
    children.resize(n + 8);
    if (rans.failed()) return Status(ErrorCode::kTruncated, "voxel octree stream ends early");
  }
  voxels = std::move(nodes);
  return Status();
}

// Colours into 32-bit words (quantized r | g << 8 | b << 16): byte stores into the points would
// alias everything and make the compiler reload the models' tables after each one.
[[gnu::noinline]] void DecodeColours(RansDecoder& rans, const Models& models, int color_bits,
                                     UninitializedVector<std::uint32_t>& colours) {
  const std::uint32_t colour_mask = (1U << color_bits) - 1U;
  const RansModel* const models_of = models.all.data();
  const bool joint_colour = color_bits <= kMaxJointColourBits;
  std::size_t green_was_moving = 0;
  std::uint32_t red = 0, green = 0, blue = 0;
  auto decode_colours = [&](auto&& decode_green, auto&& decode_red_blue) {
    for (std::uint32_t& packed : colours) {
      const std::uint32_t green_step = decode_green(models_of[kGreenModels + green_was_moving]);
      const std::size_t green_moved = green_step == 0 ? 0 : 1;
      green_was_moving = green_moved;
      std::uint32_t red_step, blue_step;
      if (joint_colour) {
        const std::uint32_t pair = decode_red_blue(models_of[kRedModels + green_moved]);
        red_step = pair >> color_bits;
        blue_step = pair & colour_mask;
      } else {
        red_step = decode_red_blue(models_of[kRedModels + green_moved]);
        blue_step = decode_red_blue(models_of[kBlueModels + green_moved]);
      }
      red = (red + green_step + red_step) & colour_mask;
      green = (green + green_step) & colour_mask;
      blue = (blue + green_step + blue_step) & colour_mask;
      packed = red | (green << 8) | (blue << 16);
    }
  };
  if (joint_colour) {  // two symbols a point: green on one state, red-blue on the other
    RansDecoder::Pairs pairs(rans);
    decode_colours([&](const RansModel& m) { return pairs.First(m); },
                   [&](const RansModel& m) { return pairs.Second(m); });
    pairs.Release(2 * colours.size());
  } else {
    auto decode = [&](const RansModel& m) { return rans.Decode(m); };
    decode_colours(decode, decode);
  }
}

struct PointLayout {
  std::array<double, 3> origin_m;  // the grid's corner
  double voxel;
  int offset_bits, color_bits;
};

// Points from voxels, offsets and colours. Coordinates are origin + (fine + 0.5) * step, where fine
// is the voxel's cell in offset steps with the point's offset in its low bits: integer work first,
// one conversion per axis.
[[gnu::noinline]] void EmitPoints(const PointLayout& layout, const UninitializedVector<std::uint64_t>& voxels,
                                  const std::vector<std::uint32_t>& per_voxel,
                                  const UninitializedVector<std::uint32_t>& colours,
                                  std::span<const std::uint8_t> offset_data, PointCloud& out) {
  const int offset_bits = layout.offset_bits;
  const std::uint32_t axis_mask = (1U << offset_bits) - 1U;
  const double step = layout.voxel / (1 << offset_bits);
  const double base[3] = {layout.origin_m[0] + 0.5 * step, layout.origin_m[1] + 0.5 * step,
                          layout.origin_m[2] + 0.5 * step};
  // Offsets are read by position (point i's bits start at bit i * 3 * offset_bits) from a copy with
  // a word of slack, so a read is one unaligned load and no refill branch.
  const int point_offset_bits = 3 * offset_bits;
  std::vector<std::uint8_t> offsets(offset_data.size() + sizeof(std::uint64_t), 0);
  std::copy(offset_data.begin(), offset_data.end(), offsets.begin());
  const std::uint64_t point_offset_mask = (std::uint64_t{1} << point_offset_bits) - 1;
  std::array<std::uint32_t, 256> expanded{};
  for (std::uint32_t q = 0; q < (1U << layout.color_bits); ++q) expanded[q] = ExpandColour(q, layout.color_bits);
  static_assert(offsetof(PointXYZRGB, r) == 12 && offsetof(PointXYZRGB, a) == 15,
                "the colour is stored as one little-endian rgba word");
  const std::size_t n = colours.size();
  out.points.resize(n);
  PointXYZRGB* const to = out.points.data();
  auto emit = [&](std::size_t i, std::uint64_t cell) {
    const std::size_t bit = i * static_cast<std::size_t>(point_offset_bits);
    std::uint64_t word;
    std::memcpy(&word, offsets.data() + bit / 8, sizeof(word));
    const auto q = static_cast<std::uint32_t>((word >> (bit % 8)) & point_offset_mask);
    const auto fine = [&](int axis) {
      const auto c = static_cast<std::uint32_t>((cell >> (axis * kField)) & kFieldMask);
      return static_cast<std::int32_t>((c << offset_bits) | ((q >> (axis * offset_bits)) & axis_mask));
    };
    const std::uint32_t c = colours[i];
    const std::uint32_t rgba = expanded[c & 0xFF] | (expanded[(c >> 8) & 0xFF] << 8) |
                               (expanded[c >> 16] << 16) | 0xFF000000U;
    PointXYZRGB point;
    point.x = static_cast<float>(base[0] + fine(0) * step);
    point.y = static_cast<float>(base[1] + fine(1) * step);
    point.z = static_cast<float>(base[2] + fine(2) * step);
    std::memcpy(&point.r, &rgba, sizeof(rgba));
    to[i] = point;
  };
  if (per_voxel.empty()) {
    for (std::size_t i = 0; i < n; ++i) emit(i, voxels[i]);
  } else {
    std::size_t i = 0;
    for (std::size_t v = 0; v < voxels.size(); ++v) {
      for (std::uint32_t k = 0; k < per_voxel[v]; ++k) emit(i++, voxels[v]);
    }
  }
}

// The per-point pass of the encoder, in Morton order: colour residual symbols into `rans`, each
// point's offset bits into `words` (LSB first: on a little-endian host the words' first
// OffsetBytes() bytes are the body's offset section). `payloads` is empty when the payload is the
// key's low bits, else the key's low bits index it. Out of line and with its outputs written
// through locals (see RansEncoder::Appender): byte stores alias everything.
[[gnu::noinline]] void CodePoints(const UninitializedVector<std::uint64_t>& keys, const UninitializedVector<std::uint64_t>& payloads,
                                  int low_bits, int offset_bits, int color_bits, RansEncoder& rans,
                                  UninitializedVector<std::uint64_t>& words) {
  static_assert(std::endian::native == std::endian::little, "offset words are stored as bytes");
  const std::uint64_t low_mask = (std::uint64_t{1} << low_bits) - 1;
  const std::uint32_t colour_mask = (1U << color_bits) - 1U;
  const bool joint_colour = color_bits <= kMaxJointColourBits;
  const int point_bits = 3 * offset_bits;
  const std::uint64_t offset_mask = (std::uint64_t{1} << point_bits) - 1;
  words.assign((keys.size() * static_cast<std::size_t>(point_bits) + 63) / 64 + 1, 0);
  std::uint64_t* word = words.data();
  std::uint64_t acc = 0;
  int filled = 0;
  RansEncoder::Appender symbols(rans);
  std::array<std::uint32_t, 3> previous{0, 0, 0};
  std::uint32_t green_was_moving = 0;
  for (const std::uint64_t k : keys) {
    const std::uint64_t payload = payloads.empty() ? k & low_mask : payloads[k & low_mask];
    const std::uint64_t colour_word = payload >> point_bits;
    const std::array<std::uint32_t, 3> rgb{
        static_cast<std::uint32_t>(colour_word & colour_mask),
        static_cast<std::uint32_t>((colour_word >> color_bits) & colour_mask),
        static_cast<std::uint32_t>(colour_word >> (2 * color_bits))};
    const ColourSymbols c = ColourResidual(rgb, previous, colour_mask);
    symbols.Add(kGreenModels + green_was_moving, c.green);
    if (joint_colour) {
      symbols.Add(kRedModels + c.green_moved, (c.red << color_bits) | c.blue);
    } else {
      symbols.Add(kRedModels + c.green_moved, c.red);
      symbols.Add(kBlueModels + c.green_moved, c.blue);
    }
    green_was_moving = static_cast<std::uint32_t>(c.green_moved);
    previous = rgb;
    if (point_bits > 0) {
      const std::uint64_t bits = payload & offset_mask;
      acc |= bits << filled;
      filled += point_bits;
      if (filled >= 64) {
        *word++ = acc;
        filled -= 64;
        acc = filled > 0 ? bits >> (point_bits - filled) : 0;
      }
    }
  }
  symbols.Release();
  *word = acc;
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
  // Extent first (a pass the compiler vectorises): the voxel grid's origin and the octree's depth.
  std::array<float, 3> min_xyz{0, 0, 0}, max_xyz{0, 0, 0};
  if (n > 0) {
    const PointXYZRGB& first = cloud.points[0];
    min_xyz = max_xyz = {first.x, first.y, first.z};
    for (const PointXYZRGB& p : cloud.points) {
      min_xyz = {std::min(min_xyz[0], p.x), std::min(min_xyz[1], p.y), std::min(min_xyz[2], p.z)};
      max_xyz = {std::max(max_xyz[0], p.x), std::max(max_xyz[1], p.y), std::max(max_xyz[2], p.z)};
    }
  }
  const double inverse = 1.0 / voxel;
  const int steps = 1 << offset_bits;
  std::array<double, 3> lo{};
  std::int64_t extent = 0;
  for (std::size_t a = 0; a < 3; ++a) {
    const double low = std::floor(min_xyz[a] * inverse), high = std::floor(max_xyz[a] * inverse);
    if (!(std::abs(low) < static_cast<double>(kMaxVoxelCoordinate) &&
          std::abs(high) < static_cast<double>(kMaxVoxelCoordinate))) {
      return Status(ErrorCode::kInvalidArgument, "point too far from the origin for the voxel codec");
    }
    lo[a] = low;
    // The largest cell is computed by the very expression each point's cell is (make_keys below;
    // both are monotonic in the coordinate): floor(max * inverse) - low can be one less when
    // max * inverse lies a rounding step below a whole number and the subtraction rounds up,
    // and a cell past 2^depth - 1 wrapped into the Morton code of another place.
    const double top = max_xyz[a] * inverse - low;
    extent = std::max(extent, static_cast<std::int64_t>(top * steps) >> offset_bits);
  }
  int depth = 1;
  while (depth < kMortonMaxDepth && (std::int64_t{1} << depth) <= extent) ++depth;
  if ((std::int64_t{1} << depth) <= extent) {
    return Status(ErrorCode::kInvalidArgument, "cloud spans more than 2^21 voxels");
  }
  // Each point's sort key is its voxel's Morton code above the point's payload (offset bits, then
  // its quantized r g b): one 64-bit word to sort, and the colour pass reads the sorted words
  // instead of gathering points in Morton order. When code and payload do not fit one word, the
  // key holds the point's index and the payload is looked up.
  const int colour_shift = 8 - color_bits;
  const int payload_bits = 3 * offset_bits + 3 * color_bits;
  const int index_bits = n > 1 ? static_cast<int>(std::bit_width(n - 1)) : 1;
  const bool payload_in_key = 3 * depth + payload_bits <= 64;
  const int low_bits = payload_in_key ? payload_bits : index_bits;
  if (3 * depth + low_bits > 64) {
    return Status(ErrorCode::kInvalidArgument,
                  "voxel codec: " + std::to_string(n) + " points over 2^" + std::to_string(depth) +
                      " voxels exceed its 64-bit sort key; use a larger voxel_size_m or Draco");
  }
  std::uint32_t voxel_bits;
  const float voxel_f = static_cast<float>(voxel);
  std::memcpy(&voxel_bits, &voxel_f, sizeof(voxel_bits));
  PutU32(out, voxel_bits);
  for (std::size_t a = 0; a < 3; ++a) {
    PutU32(out, static_cast<std::uint32_t>(static_cast<std::int32_t>(lo[a])));
  }
  out.push_back(static_cast<std::uint8_t>(depth));
  out.push_back(static_cast<std::uint8_t>(offset_bits));
  out.push_back(static_cast<std::uint8_t>(color_bits));
  if (n == 0) {
    out.push_back(kOnePointPerVoxel);
    return Status();
  }

  // One pass: voxel, payload, sort key.
  UninitializedVector<std::uint64_t> keys(n);
  UninitializedVector<std::uint64_t> payloads(payload_in_key ? 0 : n);
  auto make_keys = [&](auto morton_code) {
    for (std::size_t i = 0; i < n; ++i) {
      const PointXYZRGB& p = cloud.points[i];
      // Non-negative by construction (lo is the floor of the minimum), so truncation is floor.
      const double c[3] = {p.x * inverse - lo[0], p.y * inverse - lo[1], p.z * inverse - lo[2]};
      std::uint32_t cell[3];
      std::uint64_t payload = 0;
      for (std::size_t a = 0; a < 3; ++a) {
        // In units of the offset step: the high bits are the voxel, the low bits the offset.
        // Through a signed conversion: one instruction, where double to unsigned 64-bit takes a
        // compare and two paths on x86. The value is below 2^25 (depth <= 21, offset bits <= 4).
        const auto fine = static_cast<std::uint64_t>(static_cast<std::int32_t>(c[a] * steps));
        cell[a] = static_cast<std::uint32_t>(fine >> offset_bits);
        payload |= (fine & static_cast<std::uint64_t>(steps - 1)) << (a * static_cast<std::size_t>(offset_bits));
      }
      const int at = 3 * offset_bits;
      payload |= (std::uint64_t{p.r} >> colour_shift) << at;
      payload |= (std::uint64_t{p.g} >> colour_shift) << (at + color_bits);
      payload |= (std::uint64_t{p.b} >> colour_shift) << (at + 2 * color_bits);
      const std::uint64_t code = morton_code(cell[0], cell[1], cell[2]) << low_bits;
      if (payload_in_key) {
        keys[i] = code | payload;
      } else {
        keys[i] = code | i;
        payloads[i] = payload;
      }
    }
  };
  // A sensor's frame spans under 2^10 voxels a side at any useful voxel size: one table lookup per
  // coordinate instead of three.
  if (depth <= kSmallMortonDepth) {
    make_keys([](std::uint32_t x, std::uint32_t y, std::uint32_t z) { return SmallMortonCode(x, y, z); });
  } else {
    make_keys([](std::uint32_t x, std::uint32_t y, std::uint32_t z) { return MortonCode(x, y, z); });
  }
  SortBitRange(keys, low_bits, 3 * depth);
  std::vector<std::uint64_t> voxels;
  std::vector<std::uint32_t> per_voxel;
  voxels.reserve(n);
  per_voxel.reserve(n);
  for (const std::uint64_t k : keys) {
    const std::uint64_t code = k >> low_bits;
    if (!voxels.empty() && voxels.back() == code) {
      ++per_voxel.back();
    } else {
      voxels.push_back(code);
      per_voxel.push_back(1);
    }
  }
  const bool one_per_voxel = voxels.size() == n;
  out.push_back(one_per_voxel ? kOnePointPerVoxel : 0);

  // Octree masks bottom-up; level l's masks are in the order the decoder meets its nodes. Branch
  // free: whether a code starts a new parent is a coin toss the predictor would lose.
  std::vector<std::vector<std::uint8_t>> masks(static_cast<std::size_t>(depth));
  std::size_t node_count = 0;
  {
    UninitializedVector<std::uint64_t> children(voxels.begin(), voxels.end()), parents(voxels.size());
    for (int level = 0; level < depth; ++level) {
      auto& level_masks = masks[static_cast<std::size_t>(level)];
      level_masks.assign(children.size(), 0);
      std::size_t at = 0;
      std::uint64_t current = children[0] >> 3;
      for (const std::uint64_t c : children) {
        const std::uint64_t parent = c >> 3;
        at += parent != current ? 1 : 0;
        current = parent;
        parents[at] = parent;
        level_masks[at] = static_cast<std::uint8_t>(level_masks[at] | (1U << (c & 7U)));
      }
      level_masks.resize(at + 1);
      node_count += at + 1;
      parents.resize(at + 1);
      children.swap(parents);
      parents.resize(children.size());
    }
  }

  Models models(color_bits);
  RansEncoder rans(node_count + 3 * n);
  {
    RansEncoder::Appender symbols(rans);
    for (int level = depth - 1; level >= 0; --level) {
      const std::uint32_t model = Models::MaskModel(level);
      for (const std::uint8_t m : masks[static_cast<std::size_t>(level)]) symbols.Add(model, m);
    }
    symbols.Release();
  }
  UninitializedVector<std::uint64_t> offset_words;
  CodePoints(keys, payloads, low_bits, offset_bits, color_bits, rans, offset_words);

  rans.CountInto(models.all);
  for (RansModel& m : models.all) {
    m.Normalise();
    m.AppendTable(out);
  }
  if (!one_per_voxel) {
    std::vector<std::uint8_t> extras;
    std::size_t count = 0, previous_voxel = 0;
    for (std::size_t v = 0; v < per_voxel.size(); ++v) {
      if (per_voxel[v] == 1) continue;
      PutVarint(extras, v - previous_voxel);
      PutVarint(extras, per_voxel[v] - 1);
      previous_voxel = v;
      ++count;
    }
    PutVarint(out, count);
    out.insert(out.end(), extras.begin(), extras.end());
  }
  const std::size_t length_at = out.size();
  PutU32(out, 0);
  rans.Finish(models.all, out);
  const auto stream_bytes = static_cast<std::uint32_t>(out.size() - length_at - 4);
  for (std::size_t i = 0; i < 4; ++i) out[length_at + i] = static_cast<std::uint8_t>(stream_bytes >> (8 * i));
  const auto* offset_bytes = reinterpret_cast<const std::uint8_t*>(offset_words.data());
  out.insert(out.end(), offset_bytes, offset_bytes + OffsetBytes(n, offset_bits));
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
  const double origin[3] = {static_cast<double>(static_cast<std::int32_t>(GetU32(p + 4))),
                            static_cast<double>(static_cast<std::int32_t>(GetU32(p + 8))),
                            static_cast<double>(static_cast<std::int32_t>(GetU32(p + 12)))};
  const int depth = p[16], offset_bits = p[17], color_bits = p[18];
  const std::uint8_t flags = p[19];
  // The limits as float32, the edge's type on the wire: the encoder's 1e-4 arrives as
  // 9.99999975e-05, which a double comparison refused.
  if (!(voxel_f >= 1e-4F && voxel_f <= 10.0F) || depth < 1 || depth > kMortonMaxDepth ||
      offset_bits > kMaxOffsetBits || color_bits < 1 || color_bits > 8 ||
      (flags & ~kOnePointPerVoxel) != 0) {
    return Status(ErrorCode::kCorrupt, "voxel body parameters out of range");
  }
  const std::size_t n = header.point_count;
  if (n == 0) {
    if (body.size() != kBodyHeaderBytes) return Status(ErrorCode::kCorrupt, "empty voxel frame with a body");
    out.points.clear();
    out.width = 0;
    out.height = 1;
    return Status();
  }
  Models models(color_bits);
  std::size_t pos = kBodyHeaderBytes;
  for (RansModel& m : models.all) {
    if (!m.ParseTable(body, pos)) return Status(ErrorCode::kCorrupt, "voxel frequency tables are malformed");
  }
  // Extra points: (voxel index, count) pairs, indices strictly increasing; checked against the
  // octree once it is decoded.
  std::vector<std::pair<std::uint64_t, std::uint64_t>> extras;
  std::uint64_t extra_points = 0;
  if ((flags & kOnePointPerVoxel) == 0) {
    std::uint64_t count = 0;
    if (!GetVarint(body, pos, count) || count == 0 || count > n) {
      return Status(ErrorCode::kCorrupt, "voxel extra-point list is malformed");
    }
    extras.reserve(count);
    std::uint64_t voxel_index = 0;
    for (std::uint64_t e = 0; e < count; ++e) {
      std::uint64_t delta = 0, extra = 0;
      if (!GetVarint(body, pos, delta) || !GetVarint(body, pos, extra) || (e > 0 && delta == 0) ||
          extra == 0 || extra > n || delta > n) {
        return Status(ErrorCode::kCorrupt, "voxel extra-point list is malformed");
      }
      voxel_index += delta;
      extra_points += extra;
      if (extra_points >= n) return Status(ErrorCode::kCorrupt, "voxel extra points exceed the header's");
      extras.emplace_back(voxel_index, extra);
    }
  }
  if (body.size() - pos < 4) return Status(ErrorCode::kTruncated, "voxel body ends in its tables");
  const std::uint32_t stream_bytes = GetU32(p + pos);
  pos += 4;
  const std::size_t offset_bytes = OffsetBytes(n, offset_bits);
  if (body.size() - pos != std::size_t{stream_bytes} + offset_bytes) {
    return Status(body.size() - pos < std::size_t{stream_bytes} + offset_bytes ? ErrorCode::kTruncated
                                                                              : ErrorCode::kCorrupt,
                  "voxel body holds " + std::to_string(body.size() - pos) + " bytes after its tables, " +
                      std::to_string(std::size_t{stream_bytes} + offset_bytes) + " expected");
  }
  RansDecoder rans(body.subspan(pos, stream_bytes));
  const std::uint8_t* offset_data = p + pos + stream_bytes;

  UninitializedVector<std::uint64_t> voxels;
  if (Status s = DecodeOctree(rans, models, depth, n, voxels); !s.ok()) return s;
  if (voxels.size() + extra_points != n) {
    return Status(ErrorCode::kPointCountMismatch,
                  "voxel stream holds " + std::to_string(voxels.size() + extra_points) +
                      " points, header declares " + std::to_string(n));
  }
  std::vector<std::uint32_t> per_voxel;
  if (!extras.empty()) {
    if (extras.back().first >= voxels.size()) {
      return Status(ErrorCode::kCorrupt, "voxel extra points name a voxel the octree lacks");
    }
    per_voxel.assign(voxels.size(), 1);
    for (const auto& [v, extra] : extras) per_voxel[v] += static_cast<std::uint32_t>(extra);
  }
  UninitializedVector<std::uint32_t> colours(n);
  DecodeColours(rans, models, color_bits, colours);
  if (!rans.FinishedCleanly()) {
    return Status(rans.failed() ? ErrorCode::kTruncated : ErrorCode::kCorrupt,
                  "voxel rANS stream does not end where its symbols do");
  }
  const PointLayout layout{{origin[0] * voxel, origin[1] * voxel, origin[2] * voxel}, voxel, offset_bits, color_bits};
  EmitPoints(layout, voxels, per_voxel, colours, std::span(offset_data, offset_bytes), out);
  out.width = static_cast<std::uint32_t>(out.points.size());
  out.height = 1;
  return Status();
}

}  // namespace pointcull::detail
