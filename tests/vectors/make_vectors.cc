// Writes the wire-format conformance vectors (tests/vectors/NAME.pcul + NAME.expect) that
// docs/wire-format.md describes and tests/unit/wire_vectors_test.cc checks.
//
//   make_vectors OUT_DIR
//
// Every input is made from fixed numbers and a fixed integer generator (no std:: distributions,
// whose output differs between standard libraries), so a rerun writes the same bytes as long as
// the SDK's encoders (and the Draco and PCL they wrap) do. Each expectation is what DecodePayload
// gives for the payload; for a vector meant to be refused, the generator stops unless the SDK
// refuses it with the intended error, so a vector cannot silently record a different behaviour.
//
// Needs a full SDK build (Draco and PCL in): the pcl_octree and draco vectors come from them, and
// a few Draco streams are written with Draco's own encoder in layouts the SDK's encoder never
// uses (no colour, RGBA, float and 16-bit colour), as other programs send them.
#include <draco/compression/encode.h>
#include <draco/point_cloud/point_cloud_builder.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <tuple>
#include <vector>

#include "pointcull/codec.h"
#include "pointcull/payload_header.h"

namespace {

using pointcull::Codec;
using pointcull::EncodeOptions;
using pointcull::ErrorCode;
using pointcull::PointCloud;
using pointcull::PointXYZRGB;
using Bytes = std::vector<std::uint8_t>;

[[noreturn]] void Die(const std::string& what) {
  std::fprintf(stderr, "make_vectors: %s\n", what.c_str());
  std::exit(1);
}

// splitmix64: a fixed, portable sequence.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed) {}
  std::uint64_t Next() {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  // An integer in [lo, hi].
  int Int(int lo, int hi) { return lo + static_cast<int>(Next() % static_cast<std::uint64_t>(hi - lo + 1)); }
  // A coordinate on a 0.1 mm grid in [lo, hi] metres: built from an integer so that it is the
  // same float everywhere.
  float Metres(double lo, double hi) {
    const auto steps = static_cast<int>(std::lround((hi - lo) * 10000.0));
    return static_cast<float>(lo + Int(0, steps) * 1e-4);
  }
  std::uint8_t Byte() { return static_cast<std::uint8_t>(Next() & 0xFF); }

 private:
  std::uint64_t s_;
};

PointXYZRGB P(float x, float y, float z, int r, int g, int b, int a = 255) {
  return PointXYZRGB{x, y, z, static_cast<std::uint8_t>(r), static_cast<std::uint8_t>(g),
                     static_cast<std::uint8_t>(b), static_cast<std::uint8_t>(a)};
}

PointCloud Unorganized(std::vector<PointXYZRGB> points) {
  PointCloud cloud;
  cloud.points = std::move(points);
  cloud.width = static_cast<std::uint32_t>(cloud.points.size());
  cloud.height = 1;
  return cloud;
}

// A sensor-like patch: a tilted plane with a bump, random colours.
PointCloud Surface(int n, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<PointXYZRGB> points;
  for (int i = 0; i < n; ++i) {
    const float x = rng.Metres(-0.6, 0.6), y = rng.Metres(-0.4, 0.4);
    const float z = static_cast<float>(1.5 + 0.2 * x - 0.1 * y + rng.Int(0, 50) * 1e-4);
    points.push_back(P(x, y, z, rng.Byte(), rng.Byte(), rng.Byte()));
  }
  return Unorganized(std::move(points));
}

// The same kind of patch with slowly varying colour, as a real surface has.
PointCloud SmoothSurface(int n, std::uint64_t seed) {
  PointCloud cloud = Surface(n, seed);
  for (PointXYZRGB& p : cloud.points) {
    p.r = static_cast<std::uint8_t>(std::clamp(128.0 + 150.0 * p.x, 0.0, 255.0));
    p.g = static_cast<std::uint8_t>(std::clamp(100.0 + 150.0 * p.y, 0.0, 255.0));
    p.b = 60;
  }
  return cloud;
}

// ---- Payload surgery: header fields are at fixed offsets (docs/wire-format.md). ----

void PutU16(Bytes& b, std::size_t at, std::uint16_t v) {
  b[at] = static_cast<std::uint8_t>(v);
  b[at + 1] = static_cast<std::uint8_t>(v >> 8);
}
void PutU32(Bytes& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t GetU32(const Bytes& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t{b[at + i]} << (8 * i);
  return v;
}
constexpr std::size_t kFlagsAt = 6, kPointsAt = 8, kBodyBytesAt = 12, kCrcAt = 16, kWidthAt = 20, kHeightAt = 22;

// A header around `body`, as an outside encoder would write it.
Bytes Wrap(Codec codec, std::uint32_t points, const Bytes& body, std::uint16_t flags = 0, std::uint16_t width = 0,
           std::uint16_t height = 0) {
  Bytes payload(pointcull::kPayloadHeaderBytes + body.size());
  std::copy(body.begin(), body.end(), payload.begin() + pointcull::kPayloadHeaderBytes);
  pointcull::PayloadHeader h;
  h.codec = codec;
  h.flags = flags;
  h.point_count = points;
  h.body_bytes = static_cast<std::uint32_t>(body.size());
  h.body_crc32 = pointcull::Crc32(body);
  h.width = width;
  h.height = height;
  pointcull::WritePayloadHeader(h, payload);
  return payload;
}

Bytes Body(const Bytes& payload) { return Bytes(payload.begin() + pointcull::kPayloadHeaderBytes, payload.end()); }

// After editing a body: the header's length and checksum made right again, so that the decoder
// gets past them to the edit.
void Reseal(Bytes& payload) {
  const Bytes body = Body(payload);
  PutU32(payload, kBodyBytesAt, static_cast<std::uint32_t>(body.size()));
  PutU32(payload, kCrcAt, pointcull::Crc32(body));
}

Bytes Encode(const PointCloud& cloud, const EncodeOptions& options) {
  auto payload = pointcull::EncodePayload(cloud, options);
  if (!payload.ok()) Die("EncodePayload: " + payload.status().ToString());
  return *payload;
}

// ---- Draco's own encoder, in the layouts other programs use. ----

enum class DracoColour { kNone, kRgbaUint8, kRgbFloat, kRgbUint16 };

Bytes DracoStream(const PointCloud& cloud, DracoColour colour, int position_bits, int speed) {
  const auto n = static_cast<draco::PointIndex::ValueType>(cloud.size());
  std::vector<float> xyz, rgbf;
  std::vector<std::uint8_t> rgba;
  std::vector<std::uint16_t> rgb16;
  for (const PointXYZRGB& p : cloud.points) {
    xyz.insert(xyz.end(), {p.x, p.y, p.z});
    rgba.insert(rgba.end(), {p.r, p.g, p.b, p.a});
    rgbf.insert(rgbf.end(), {p.r / 255.0F, p.g / 255.0F, p.b / 255.0F});
    // 16-bit colour as a 16-bit sensor has it: the 8-bit value in the high byte, noise below.
    rgb16.insert(rgb16.end(), {static_cast<std::uint16_t>(p.r * 257), static_cast<std::uint16_t>(p.g * 256 + 17),
                               static_cast<std::uint16_t>(p.b * 256 + 255)});
  }
  draco::PointCloudBuilder builder;
  builder.Start(n);
  const int pos = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  builder.SetAttributeValuesForAllPoints(pos, xyz.data(), 3 * sizeof(float));
  if (colour == DracoColour::kRgbaUint8) {
    const int col = builder.AddAttribute(draco::GeometryAttribute::COLOR, 4, draco::DT_UINT8);
    builder.SetAttributeValuesForAllPoints(col, rgba.data(), 4);
  } else if (colour == DracoColour::kRgbFloat) {
    const int col = builder.AddAttribute(draco::GeometryAttribute::COLOR, 3, draco::DT_FLOAT32);
    builder.SetAttributeValuesForAllPoints(col, rgbf.data(), 3 * sizeof(float));
  } else if (colour == DracoColour::kRgbUint16) {
    const int col = builder.AddAttribute(draco::GeometryAttribute::COLOR, 3, draco::DT_UINT16);
    builder.SetAttributeValuesForAllPoints(col, rgb16.data(), 3 * sizeof(std::uint16_t));
  }
  std::unique_ptr<draco::PointCloud> pc = builder.Finalize(false);
  if (!pc) Die("draco builder failed");
  draco::Encoder encoder;
  encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, position_bits);
  encoder.SetSpeedOptions(speed, speed);
  draco::EncoderBuffer buffer;
  if (!encoder.EncodePointCloudToBuffer(*pc, &buffer).ok()) Die("draco encoder failed");
  return Bytes(buffer.data(), buffer.data() + buffer.size());
}

// ---- Writing vectors. ----

std::string g_out_dir;
int g_written = 0;

void WriteFile(const std::string& path, const void* data, std::size_t size) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr || std::fwrite(data, 1, size, f) != size || std::fclose(f) != 0) Die("cannot write " + path);
}

// %.9g round-trips every float; NaN is written as "nan" whatever its sign and payload bits.
std::string Coordinate(float v) {
  if (std::isnan(v)) return "nan";
  char text[32];
  std::snprintf(text, sizeof(text), "%.9g", static_cast<double>(v));
  return text;
}

std::string PointLine(const PointXYZRGB& p) {
  return Coordinate(p.x) + " " + Coordinate(p.y) + " " + Coordinate(p.z) + " " + std::to_string(p.r) + " " +
         std::to_string(p.g) + " " + std::to_string(p.b) + "\n";
}

// Value first, then bits (which sets -0 before 0): a total order for the sorted Draco listings.
auto SortKey(const PointXYZRGB& p) {
  auto bits = [](float v) {
    std::uint32_t u = 0;
    std::memcpy(&u, &v, 4);
    return u;
  };
  return std::make_tuple(p.x, bits(p.x), p.y, bits(p.y), p.z, bits(p.z), p.r, p.g, p.b);
}

// `comment` says what the vector is for; it heads the .expect file. A vector whose payload must be
// refused names the error; otherwise the decoded points are written, in the decoder's order or,
// with `any_order`, sorted (Draco's decoder orders points its own way).
void Emit(const std::string& name, const Bytes& payload, const std::string& comment, ErrorCode want_error,
          bool any_order = false) {
  std::string expect = "# " + name + ": " + comment + "\n";
  auto decoded = pointcull::DecodePayload(payload, pointcull::DecodeLimits{});
  if (want_error != ErrorCode::kOk) {
    if (decoded.ok()) Die(name + ": decoded, expected " + pointcull::ErrorCodeName(want_error));
    if (decoded.status().code() != want_error) {
      Die(name + ": " + decoded.status().ToString() + ", expected " + pointcull::ErrorCodeName(want_error));
    }
    expect += "# SDK message: " + decoded.status().message() + "\n";
    expect += std::string("error ") + pointcull::ErrorCodeName(want_error) + "\n";
  } else {
    if (!decoded.ok()) Die(name + ": " + decoded.status().ToString());
    const PointCloud& cloud = *decoded;
    std::vector<PointXYZRGB> points = cloud.points;
    if (any_order) {
      expect += "# Draco reorders points: compare as sorted multisets.\n";
      std::sort(points.begin(), points.end(),
                [](const PointXYZRGB& a, const PointXYZRGB& b) { return SortKey(a) < SortKey(b); });
    }
    expect += "points " + std::to_string(points.size()) + "\n";
    expect += any_order ? "order any\n" : "order significant\n";
    if (cloud.height > 1) expect += "organized " + std::to_string(cloud.width) + " " + std::to_string(cloud.height) + "\n";
    for (const PointXYZRGB& p : points) expect += PointLine(p);
  }
  WriteFile(g_out_dir + "/" + name + ".pcul", payload.data(), payload.size());
  WriteFile(g_out_dir + "/" + name + ".expect", expect.data(), expect.size());
  ++g_written;
}

void Decodes(const std::string& name, const Bytes& payload, const std::string& comment, bool any_order = false) {
  Emit(name, payload, comment, ErrorCode::kOk, any_order);
}
void Refused(const std::string& name, const Bytes& payload, const std::string& comment, ErrorCode error) {
  Emit(name, payload, comment, error);
}

// The three refusals every codec gets: nothing in it, cut short, altered body.
void CommonRefusals(const std::string& codec, const Bytes& good, const EncodeOptions& options) {
  Refused(codec + "_empty", Encode(PointCloud{}, options), "a zero-point frame (what EncodePayload writes for an empty cloud)",
          ErrorCode::kEmpty);
  Bytes cut(good.begin(), good.end() - 5);
  Refused(codec + "_truncated", cut, "a valid payload with its last 5 bytes missing", ErrorCode::kTruncated);
  Bytes flipped = good;
  flipped[pointcull::kPayloadHeaderBytes + (good.size() - pointcull::kPayloadHeaderBytes) / 2] ^= 0x10;
  Refused(codec + "_bad_crc", flipped, "one body bit flipped; the header's CRC-32 no longer matches", ErrorCode::kCorrupt);
}

// ---- The vectors, codec by codec. ----

void HeaderVectors() {
  const Bytes one = Encode(Unorganized({P(1, 2, 3, 4, 5, 6)}), EncodeOptions{.codec = Codec::kRaw});
  Refused("header_short", Bytes(one.begin(), one.begin() + 10), "10 bytes: shorter than the 24-byte header",
          ErrorCode::kTruncated);
  Bytes magic = one;
  magic[3] = 'X';
  Refused("header_bad_magic", magic, "magic \"PCUX\" instead of \"PCUL\"", ErrorCode::kCorrupt);
  Bytes version = one;
  version[4] = 2;
  Refused("header_version_2", version, "header version 2 (this format is version 1)", ErrorCode::kUnsupportedVersion);
  Bytes codec = one;
  codec[5] = 5;
  Refused("header_unknown_codec", codec, "codec byte 5 (only 1..4 exist)", ErrorCode::kCodecMismatch);
  Bytes codec0 = one;
  codec0[5] = 0;
  Refused("header_codec_zero", codec0, "codec byte 0 (CODEC_UNSPECIFIED is never valid)", ErrorCode::kCodecMismatch);
  Bytes flag = one;
  PutU16(flag, kFlagsAt, 1U << 1);
  Refused("header_unknown_flag", flag, "flag bit 1 set (unknown flags are refused)", ErrorCode::kUnsupportedVersion);
  Bytes flag15 = one;
  PutU16(flag15, kFlagsAt, 0x8000);
  Refused("header_unknown_flag_15", flag15, "flag bit 15 set", ErrorCode::kUnsupportedVersion);
  Bytes trailing = one;
  trailing.push_back(0);
  Refused("header_trailing_bytes", trailing, "one byte after the declared body", ErrorCode::kCorrupt);
  Refused("header_too_many_points", Wrap(Codec::kRaw, (1U << 20) + 1, Bytes(16, 0)),
          "declares 2^20+1 points: over DecodeLimits::max_points", ErrorCode::kTooManyPoints);
  Refused("header_expansion_limit", Wrap(Codec::kVoxel, 1000, Bytes(32, 0)),
          "1000 points (16000 decoded bytes) from a 32-byte body: over the 256x expansion limit",
          ErrorCode::kSizeLimit);
  Refused("header_width_without_height", Wrap(Codec::kRaw, 1, Body(one), 0, 1, 0),
          "width 1, height 0 (both or neither must be set)", ErrorCode::kCorrupt);
  Bytes two = Encode(Unorganized({P(1, 2, 3, 4, 5, 6), P(2, 3, 4, 5, 6, 7), P(3, 4, 5, 6, 7, 8)}),
                     EncodeOptions{.codec = Codec::kRaw});
  Refused("header_organization_mismatch", Wrap(Codec::kRaw, 3, Body(two), 0, 2, 2),
          "width x height = 2 x 2 for 3 points", ErrorCode::kCorrupt);
  Refused("header_zero_points_with_body", Wrap(Codec::kRaw, 0, Body(one)),
          "declares 0 points but carries a 16-byte body (valid CRC): empty wins", ErrorCode::kEmpty);
}

void RawVectors() {
  const EncodeOptions raw{.codec = Codec::kRaw};
  Decodes("raw_one_point", Encode(Unorganized({P(0.5F, -1.25F, 2.0F, 12, 34, 56)}), raw), "one point");
  const float tiny = std::numeric_limits<float>::denorm_min(), huge = std::numeric_limits<float>::max();
  Decodes("raw_colour_extremes",
          Encode(Unorganized({P(0.0F, -0.0F, 1.0F, 0, 0, 0, 0), P(-0.0F, 0.0F, -1.0F, 255, 255, 255, 255),
                              P(tiny, -tiny, 1e-30F, 255, 0, 0, 128), P(huge, -huge, 3.0e38F, 0, 255, 0, 1),
                              P(0.1F, 0.2F, 0.3F, 0, 0, 255, 77), P(-7.5F, 1e7F, -1e-7F, 1, 254, 128, 255)}),
                 raw),
          "colour channels 0 and 255, alpha 0..255 (carried, not compared), -0, denormal and FLT_MAX coordinates");
  const PointCloud many = Surface(160, 1);
  const Bytes many_payload = Encode(many, raw);
  Decodes("raw_many", many_payload, "160 points in their order");

  // Organized 4 x 3 frames, rows first.
  PointCloud organized;
  organized.width = 4;
  organized.height = 3;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 4; ++col) {
      organized.points.push_back(P(-0.3F + 0.2F * col, -0.2F + 0.2F * row, 1.0F + 0.01F * (row * 4 + col),
                                   20 * col, 60 * row, 200));
    }
  }
  Decodes("raw_organized", Encode(organized, raw), "organized 4 x 3 frame, no invalid pixels: width/height kept, no flag");
  PointCloud with_nan = organized;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i : {0, 5, 11}) with_nan.points[static_cast<std::size_t>(i)] = P(nan, nan, nan, 0, 0, 0);
  with_nan.points[7].z = nan;  // one NaN coordinate is enough to make an invalid pixel
  const Bytes nan_payload = Encode(with_nan, raw);
  if ((nan_payload[kFlagsAt] & 1U) == 0) Die("EncodePayload did not set the invalid-points flag");
  Decodes("raw_organized_nan", nan_payload, "organized 4 x 3 frame with NaN pixels kept in place: flag bit 0 set");
  Bytes unflagged = nan_payload;
  PutU16(unflagged, kFlagsAt, 0);
  Refused("raw_nan_without_flag", unflagged, "the same frame with flag bit 0 cleared", ErrorCode::kNonFinitePoint);
  Bytes inf_body = Body(Encode(organized, raw));
  const float inf = std::numeric_limits<float>::infinity();
  std::memcpy(inf_body.data() + 16 * 6, &inf, sizeof(inf));  // pixel 6's x
  Refused("raw_infinity_with_flag", Wrap(Codec::kRaw, 12, inf_body, pointcull::kPayloadFlagInvalidPoints, 4, 3),
          "organized frame, flag bit 0 set, one +inf coordinate: infinities are never valid", ErrorCode::kNonFinitePoint);
  Refused("raw_nan_unorganized", Wrap(Codec::kRaw, 12, Body(nan_payload)),
          "the NaN frame's body sent unorganized (width/height 0, no flag)", ErrorCode::kNonFinitePoint);
  Refused("raw_flag_unorganized", Wrap(Codec::kRaw, 12, Body(nan_payload), pointcull::kPayloadFlagInvalidPoints),
          "flag bit 0 without width/height", ErrorCode::kCorrupt);
  Bytes two_body = Body(Encode(Unorganized({P(1, 1, 1, 1, 1, 1), P(2, 2, 2, 2, 2, 2)}), raw));
  Refused("raw_body_short", Wrap(Codec::kRaw, 3, two_body), "3 points declared, 32 body bytes (48 needed)",
          ErrorCode::kTruncated);
  Bytes long_body = two_body;
  long_body.resize(48, 0);
  Refused("raw_body_long", Wrap(Codec::kRaw, 2, long_body), "2 points declared, 48 body bytes (32 needed)",
          ErrorCode::kCorrupt);
  CommonRefusals("raw", many_payload, raw);
}

// Where a voxel body's rANS stream length field is: past the 20-byte parameters, the eight
// frequency tables and (when flag bit 0 is clear) the extra-point list.
std::size_t VoxelStreamLengthAt(const Bytes& body) {
  const int colour_bits = body[18];
  const bool joint = colour_bits <= 4;
  const int alphabets[8] = {256, 256, 1 << colour_bits, 1 << colour_bits,
                            1 << (joint ? 2 * colour_bits : colour_bits), 1 << (joint ? 2 * colour_bits : colour_bits),
                            joint ? 1 : 1 << colour_bits, joint ? 1 : 1 << colour_bits};
  std::size_t at = 20;
  for (int alphabet : alphabets) {
    if (body[at++] != 2) continue;  // empty or uniform: the kind byte only
    for (int s = 0; s < alphabet;) {
      const std::uint8_t b = body[at++];
      if (b == 0) {
        s += 1 + body[at++];
      } else {
        at += b >= 0x80 ? 1 : 0;
        ++s;
      }
    }
  }
  if ((body[19] & 1U) == 0) {
    auto skip_varint = [&] {
      while (body[at++] & 0x80U) {
      }
    };
    std::uint64_t count = 0;
    for (int shift = 0;; shift += 7) {
      const std::uint8_t b = body[at++];
      count |= std::uint64_t{b & 0x7FU} << shift;
      if ((b & 0x80U) == 0) break;
    }
    for (std::uint64_t e = 0; e < 2 * count; ++e) skip_varint();
  }
  return at;
}

EncodeOptions Voxel(double voxel, int offset_bits, int colour_bits) {
  EncodeOptions o{.codec = Codec::kVoxel};
  o.voxel_size_m = voxel;
  o.voxel_offset_bits = offset_bits;
  o.voxel_color_bits = colour_bits;
  return o;
}

void VoxelVectors() {
  const EncodeOptions defaults{.codec = Codec::kVoxel};  // 1 cm, 1 offset bit, 4 colour bits
  Decodes("voxel_one_point", Encode(Unorganized({P(0.123F, -0.456F, 1.789F, 200, 100, 50)}), defaults),
          "one point, default options (1 cm voxels, 1 offset bit, 4 colour bits)");
  Decodes("voxel_one_point_negative",
          Encode(Unorganized({P(-0.005F, -1.234F, -0.0001F, 1, 2, 3)}), Voxel(0.01, 0, 8)),
          "one point with negative coordinates, 0 offset bits (voxel centre), 8 colour bits");
  {
    // A 0.25 m grid is exact in binary: these points sit exactly on voxel faces and on the
    // half-voxel offset boundaries.
    std::vector<PointXYZRGB> points;
    int i = 0;
    for (float x : {-0.5F, -0.25F, 0.0F, 0.125F, 0.25F}) {
      for (float y : {-0.25F, 0.0F, 0.375F}) {
        for (float z : {0.0F, 0.25F, -0.125F}) {
          points.push_back(P(x, y, z, (i * 37) & 0xFF, (i * 91) & 0xFF, (i * 13) & 0xFF));
          ++i;
        }
      }
    }
    Decodes("voxel_boundaries", Encode(Unorganized(points), Voxel(0.25, 2, 8)),
            "points exactly on voxel faces (0.25 m voxels), negative and zero coordinates, 2 offset bits");
  }
  const std::vector<PointXYZRGB> extremes = {P(0, 0, 0, 0, 0, 0),       P(0.02F, 0, 0, 255, 255, 255),
                                             P(0, 0.02F, 0, 255, 0, 0), P(0, 0, 0.02F, 0, 255, 0),
                                             P(0.02F, 0.02F, 0, 0, 0, 255), P(0.02F, 0, 0.02F, 255, 255, 0),
                                             P(0, 0.02F, 0.02F, 0, 255, 255), P(0.02F, 0.02F, 0.02F, 128, 127, 1)};
  Decodes("voxel_colour_extremes_8bit", Encode(Unorganized(extremes), Voxel(0.01, 1, 8)),
          "colour channels 0 and 255 at 8 colour bits: returned exactly");
  Decodes("voxel_colour_extremes_4bit", Encode(Unorganized(extremes), Voxel(0.01, 1, 4)),
          "the same at 4 colour bits: 0 -> 8, 255 -> 248 (bin centres)");
  const PointCloud many = Surface(200, 2);
  const Bytes many_payload = Encode(many, defaults);
  Decodes("voxel_many", many_payload, "200 points with random colour, default options (joint red-blue symbols)");
  Decodes("voxel_smooth_colour", Encode(SmoothSurface(200, 3), defaults),
          "200 points with slowly varying colour (explicit frequency tables)");
  {
    PointCloud flat = Surface(100, 4);
    for (PointXYZRGB& p : flat.points) p.r = 90, p.g = 140, p.b = 30;
    Decodes("voxel_flat_colour", Encode(flat, defaults), "100 points of one colour (single-symbol tables)");
  }
  Decodes("voxel_separate_channels", Encode(SmoothSurface(150, 5), Voxel(0.02, 2, 6)),
          "6 colour bits: red and blue coded as separate symbols; 2 offset bits, 2 cm voxels");
  Decodes("voxel_offsets4_colour8", Encode(Surface(120, 6), Voxel(0.05, 4, 8)),
          "4 offset bits (the most), 8 colour bits, 5 cm voxels");
  Decodes("voxel_offsets0_colour3", Encode(Surface(120, 7), Voxel(0.01, 0, 3)),
          "0 offset bits (voxel centres, no offset section), 3 colour bits");
  {
    // Clusters of 1..5 points in one voxel each: the extra-point list.
    Rng rng(8);
    std::vector<PointXYZRGB> points;
    for (int v = 0; v < 40; ++v) {
      const int cx = rng.Int(-20, 20), cy = rng.Int(-20, 20), cz = rng.Int(50, 90);
      const int count = 1 + (v % 5 == 0 ? 4 : v % 3);
      for (int k = 0; k < count; ++k) {
        points.push_back(P(static_cast<float>((cx + 0.1 + 0.2 * k) * 0.01), static_cast<float>((cy + 0.5) * 0.01),
                           static_cast<float>((cz + 0.9 - 0.2 * k) * 0.01), rng.Byte(), rng.Byte(), rng.Byte()));
      }
    }
    Decodes("voxel_multi_per_voxel", Encode(Unorganized(points), defaults),
            "40 occupied voxels holding 1..5 points each (extra-point list, one-point-per-voxel flag clear)");
  }
  {
    Rng rng(9);
    std::vector<PointXYZRGB> points;
    for (int i = 0; i < 100; ++i) {
      points.push_back(P(rng.Metres(-5, 5), rng.Metres(-3, 3), rng.Metres(0.2, 8), rng.Byte(), rng.Byte(), rng.Byte()));
    }
    Decodes("voxel_deep", Encode(Unorganized(points), Voxel(0.001, 1, 5)),
            "1 mm voxels over a 10 m span: a 14-level octree");
  }
  {
    Rng rng(10);
    std::vector<PointXYZRGB> points;
    for (int i = 0; i < 60; ++i) {
      points.push_back(P(1000.0F + rng.Metres(0, 1), -2000.0F + rng.Metres(0, 1), 3000.0F + rng.Metres(0, 1),
                         rng.Byte(), rng.Byte(), rng.Byte()));
    }
    Decodes("voxel_far_from_origin", Encode(Unorganized(points), Voxel(0.05, 2, 4)),
            "points a few km from the origin: large grid origin, 5 cm voxels");
  }
  {
    const PointCloud twelve = Surface(12, 11);
    Bytes shaped = Encode(twelve, defaults);
    PutU16(shaped, kWidthAt, 4);
    PutU16(shaped, kHeightAt, 3);
    Decodes("voxel_header_organization_ignored", shaped,
            "a voxel payload whose header says 4 x 3: consistent, so accepted; the decoded cloud is unorganized");
  }
  CommonRefusals("voxel", many_payload, defaults);
  Bytes flagged = many_payload;
  PutU16(flagged, kFlagsAt, pointcull::kPayloadFlagInvalidPoints);
  Refused("voxel_invalid_points_flag", flagged, "flag bit 0 on a voxel payload (RAW only)", ErrorCode::kCorrupt);

  constexpr std::size_t kBody = pointcull::kPayloadHeaderBytes;
  Bytes colour9 = many_payload;
  colour9[kBody + 18] = 9;
  Reseal(colour9);
  Refused("voxel_bad_parameters", colour9, "colour bits 9 in the voxel body header", ErrorCode::kCorrupt);
  {
    Bytes small_edge = many_payload;
    const float edge = 9e-5F;  // below the limit, float32(1e-4) (the limit itself decodes)
    std::uint32_t bits = 0;
    std::memcpy(&bits, &edge, 4);
    PutU32(small_edge, kBody, bits);
    Reseal(small_edge);
    Refused("voxel_edge_below_limit", small_edge, "voxel edge float32(9e-5), below the limit float32(1e-4)",
            ErrorCode::kCorrupt);
  }
  {
    const Bytes body = Body(many_payload);
    const std::size_t length_at = VoxelStreamLengthAt(body);
    const std::uint32_t stream_bytes = GetU32(body, length_at);
    const std::size_t stream_end = length_at + 4 + stream_bytes;
    if (stream_end + (many.size() * 3 + 7) / 8 != body.size()) Die("voxel body layout not as documented");

    Bytes padded = body;
    padded.insert(padded.begin() + static_cast<std::ptrdiff_t>(stream_end), {0x00, 0x00});
    PutU32(padded, length_at, stream_bytes + 2);
    Refused("voxel_stream_trailing_word", Wrap(Codec::kVoxel, static_cast<std::uint32_t>(many.size()), padded),
            "a 16-bit word appended to the rANS stream (length field adjusted): the stream must end where its "
            "symbols do",
            ErrorCode::kCorrupt);
    Bytes cut = body;
    cut.erase(cut.begin() + static_cast<std::ptrdiff_t>(stream_end - 2), cut.begin() + static_cast<std::ptrdiff_t>(stream_end));
    PutU32(cut, length_at, stream_bytes - 2);
    Refused("voxel_stream_cut", Wrap(Codec::kVoxel, static_cast<std::uint32_t>(many.size()), cut),
            "the rANS stream's last word removed (length field adjusted): the decoder runs out of words",
            ErrorCode::kTruncated);
  }
  {
    // With 0 offset bits the point count changes no byte count, so the octree itself disagrees.
    Bytes more = Encode(Surface(50, 12), Voxel(0.01, 0, 4));
    PutU32(more, kPointsAt, 51);
    Refused("voxel_declares_more_points", more, "header declares 51 points, the octree holds 50 voxels",
            ErrorCode::kPointCountMismatch);
  }
}

EncodeOptions Draco(int position_bits = 11, int colour_bits = 8, int speed = 7) {
  EncodeOptions o{.codec = Codec::kDraco};
  o.draco_position_bits = position_bits;
  o.draco_color_bits = colour_bits;
  o.draco_encode_speed = speed;
  o.draco_decode_speed = speed;
  return o;
}

void DracoVectors() {
  Decodes("draco_one_point", Encode(Unorganized({P(0.25F, -0.5F, 1.75F, 10, 200, 30)}), Draco()), "one point",
          true);
  const PointCloud many = Surface(200, 20);
  const Bytes many_payload = Encode(many, Draco());
  Decodes("draco_many", many_payload, "200 points, SDK defaults (11 position bits, kd-tree method, 8-bit colour)",
          true);
  Decodes("draco_sequential", Encode(Surface(80, 21), Draco(14, 8, 10)),
          "speed 10: Draco's sequential method (header method byte 0), 14 position bits", true);
  Decodes("draco_colour_bits_3", Encode(SmoothSurface(100, 22), Draco(11, 3)),
          "draco_color_bits 3: channels sent as 3-bit bin centres on the 8-bit scale", true);
  {
    PointCloud extremes = Unorganized({P(-1, -1, 0.5F, 0, 0, 0), P(1, 1, 2.5F, 255, 255, 255), P(-1, 1, 1, 255, 0, 0),
                                       P(1, -1, 1, 0, 255, 0), P(0, 0, 1.5F, 0, 0, 255)});
    EncodeOptions step = Draco();
    step.draco_position_step_m = 0.001;
    Decodes("draco_colour_extremes", Encode(extremes, step),
            "colour 0/255, negative coordinates, position bits chosen for a 1 mm step", true);
  }
  {
    // SDK 0.1 bodies: a colour-bits byte, then a stream whose colours were pre-shifted.
    PointCloud legacy = SmoothSurface(60, 23);
    for (PointXYZRGB& p : legacy.points) p.r >>= 3, p.g >>= 3, p.b >>= 3;
    Bytes body = Body(Encode(legacy, Draco()));
    body.insert(body.begin(), 5);
    Decodes("draco_legacy_prefix_5", Wrap(Codec::kDraco, 60, body),
            "SDK 0.1 form: byte 5 (colour bits) before the Draco stream; channels v in 0..31 decode as v*8+4", true);
    Bytes body8 = Body(Encode(SmoothSurface(30, 24), Draco()));
    body8.insert(body8.begin(), 8);
    Decodes("draco_legacy_prefix_8", Wrap(Codec::kDraco, 30, body8), "SDK 0.1 form with colour bits 8: colours as sent",
            true);
    Bytes bad = body8;
    bad[0] = 9;
    Refused("draco_bad_legacy_prefix", Wrap(Codec::kDraco, 30, bad), "prefix byte 9 (legacy colour bits are 1..8)",
            ErrorCode::kCorrupt);
  }
  const PointCloud plain = Surface(80, 25);
  Decodes("draco_plain_no_colour", Wrap(Codec::kDraco, 80, DracoStream(plain, DracoColour::kNone, 12, 5)),
          "Draco's own encoder, POSITION only: colour decodes as 0 0 0", true);
  Decodes("draco_plain_rgba_uint8", Wrap(Codec::kDraco, 80, DracoStream(plain, DracoColour::kRgbaUint8, 12, 5)),
          "Draco's own encoder, 4-component uint8 COLOR (alpha ignored)", true);
  Decodes("draco_plain_rgb_float", Wrap(Codec::kDraco, 80, DracoStream(plain, DracoColour::kRgbFloat, 12, 5)),
          "Draco's own encoder, float COLOR in 0..1: round(v * 255)", true);
  Decodes("draco_plain_rgb_uint16", Wrap(Codec::kDraco, 80, DracoStream(plain, DracoColour::kRgbUint16, 12, 10)),
          "Draco's own encoder (sequential), uint16 COLOR: the high byte", true);
  CommonRefusals("draco", many_payload, Draco());
  {
    Bytes more = many_payload;
    PutU32(more, kPointsAt, 201);
    Refused("draco_count_mismatch", more, "header declares 201 points, the Draco header 200", ErrorCode::kPointCountMismatch);
    Bytes mesh = Body(many_payload);
    mesh[7] = 1;  // encoder type: triangular mesh
    Refused("draco_not_point_cloud", Wrap(Codec::kDraco, 200, mesh), "Draco header encoder type 1 (mesh)",
            ErrorCode::kCorrupt);
    Bytes metadata = Body(many_payload);
    metadata[10] = 0x80;  // flags 0x8000: metadata present
    Refused("draco_metadata_flag", Wrap(Codec::kDraco, 200, metadata), "Draco header flags 0x8000 (metadata)",
            ErrorCode::kCorrupt);
    Bytes v1 = Body(many_payload);
    v1[5] = 1;
    Refused("draco_bitstream_1", Wrap(Codec::kDraco, 200, v1), "Draco bitstream major version 1", ErrorCode::kCorrupt);
    Refused("draco_short_body", Wrap(Codec::kDraco, 1, Bytes{'D', 'R', 'A', 'C'}), "a 4-byte body",
            ErrorCode::kTruncated);
    Refused("draco_garbage", Wrap(Codec::kDraco, 10, Bytes(40, 0x5A)), "40 bytes that are no Draco stream",
            ErrorCode::kCorrupt);
  }
}

EncodeOptions Pcl(pointcull::PclOctreeProfile profile) {
  EncodeOptions o{.codec = Codec::kPclOctree};
  o.pcl_octree_profile = profile;
  return o;
}

void PclOctreeVectors() {
  using pointcull::PclOctreeProfile;
  const EncodeOptions med = Pcl(PclOctreeProfile::kMedRes);
  Decodes("pcl_octree_one_point", Encode(Unorganized({P(0.123F, -0.456F, 1.789F, 200, 100, 50)}), med),
          "one point, MED_RES_ONLINE_COMPRESSION_WITH_COLOR");
  const PointCloud many = Surface(150, 30);
  const Bytes many_payload = Encode(many, med);
  Decodes("pcl_octree_med_many", many_payload, "150 points, MED_RES_ONLINE_COMPRESSION_WITH_COLOR (the SDK default)");
  Decodes("pcl_octree_high_many", Encode(SmoothSurface(120, 31), Pcl(PclOctreeProfile::kHighRes)),
          "120 points, HIGH_RES_ONLINE_COMPRESSION_WITH_COLOR");
  {
    std::vector<PointXYZRGB> points;
    Rng rng(32);
    for (int v = 0; v < 20; ++v) {
      const float x = 0.01F * rng.Int(-30, 30), y = 0.01F * rng.Int(-30, 30), z = 1.0F + 0.01F * rng.Int(0, 30);
      for (int k = 0; k < 4; ++k) points.push_back(P(x + 0.002F * k, y + 0.0015F * k, z + 0.001F * k, rng.Byte(), 0, 255));
    }
    Decodes("pcl_octree_shared_voxels", Encode(Unorganized(points), med),
            "20 occupied 1 cm voxels of 4 points each, colour channels 0 and 255");
  }
  {
    // LOW_RES keeps one point per voxel, so it decodes to as many points only when every point has
    // a voxel of its own.
    std::vector<PointXYZRGB> points;
    for (int i = 0; i < 30; ++i) points.push_back(P(0.03F * (i % 6), 0.03F * (i / 6), 1.0F, 8 * i, 255 - 8 * i, 100));
    Decodes("pcl_octree_low_res_distinct_voxels", Encode(Unorganized(points), Pcl(PclOctreeProfile::kLowRes)),
            "LOW_RES_ONLINE_COMPRESSION_WITH_COLOR, every point in its own voxel: voxel centres come back");
    // Points sharing voxels: the SDK's header declares the voxels PCL kept, and a header that
    // declares the input's points instead (as SDK 0.1 wrote it) is refused.
    std::vector<PointXYZRGB> shared;
    for (int i = 0; i < 30; ++i) shared.push_back(P(0.001F * i, 0.0F, 1.0F, 10, 20, 30));
    const Bytes low = Encode(Unorganized(shared), Pcl(PclOctreeProfile::kLowRes));
    Decodes("pcl_octree_low_res_voxel_count", low,
            "LOW_RES profile, 30 points in 3 voxels: the header declares the 3 points PCL's frame holds");
    Bytes declared_input = low;
    PutU32(declared_input, kPointsAt, 30);
    Refused("pcl_octree_low_res_shared_voxels", declared_input,
            "LOW_RES profile, 30 points in 3 voxels, the header declaring 30: PCL's frame says 3",
            ErrorCode::kPointCountMismatch);
  }
  CommonRefusals("pcl_octree", many_payload, med);
  {
    Bytes body = Body(many_payload);
    Bytes p_frame = body;
    p_frame[24] = 0;
    Refused("pcl_octree_p_frame", Wrap(Codec::kPclOctree, 150, p_frame), "PCL frame header i_frame = 0 (P-frame)",
            ErrorCode::kCorrupt);
    Bytes identifier = body;
    identifier[1] = 'X';
    Refused("pcl_octree_bad_identifier", Wrap(Codec::kPclOctree, 150, identifier),
            "body does not start with \"<PCL-OCT-COMPRESSED>\"", ErrorCode::kCorrupt);
    Bytes count = many_payload;
    PutU32(count, kPointsAt, 149);
    Refused("pcl_octree_count_mismatch", count, "header declares 149 points, PCL's frame header 150",
            ErrorCode::kPointCountMismatch);
    Bytes cut = body;
    cut.erase(cut.end() - 40, cut.end());  // (resize(size - 40) reads to GCC 12 -O2 as a huge memset)
    Refused("pcl_octree_stream_cut", Wrap(Codec::kPclOctree, 150, cut),
            "the PCL stream's last 40 bytes removed, header length and CRC consistent", ErrorCode::kTruncated);
    Refused("pcl_octree_short_frame_header", Wrap(Codec::kPclOctree, 150, Bytes(body.begin(), body.begin() + 60)),
            "only 60 bytes of PCL's 108-byte frame header", ErrorCode::kTruncated);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) Die("usage: make_vectors OUT_DIR");
  g_out_dir = argv[1];
  for (Codec codec : {Codec::kDraco, Codec::kPclOctree}) {
    if (!pointcull::CodecInThisBuild(codec)) Die(std::string("this SDK build lacks ") + pointcull::CodecName(codec));
  }
  HeaderVectors();
  RawVectors();
  VoxelVectors();
  DracoVectors();
  PclOctreeVectors();
  std::printf("wrote %d vectors to %s\n", g_written, g_out_dir.c_str());
  return 0;
}
