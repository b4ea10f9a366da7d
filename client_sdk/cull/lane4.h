#ifndef POINTCULL_CLIENT_SDK_CULL_LANE4_H_
#define POINTCULL_CLIENT_SDK_CULL_LANE4_H_

// Four-lane vectors for the binning's per-point work, written once with GCC/Clang vector extensions
// (SSE2 on x86-64, NEON on arm64, plain code elsewhere). A point of PointXYZRGB is exactly one
// vector [x, y, z, colour bits], so its voxel key, validity and a run's running sums take a handful
// of vector operations and no branch. The few operations the extensions lack (a mask's lanes as
// bits, bytes to lanes) are spelled per instruction set below.

#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#elif defined(__aarch64__)
#include <arm_neon.h>
#endif

namespace pointcull::detail {

using F4 = float __attribute__((vector_size(16)));
using I4 = std::int32_t __attribute__((vector_size(16)));
using D2 = double __attribute__((vector_size(16)));
using L2 = std::int64_t __attribute__((vector_size(16)));
// 32-byte vectors (four doubles; two points side by side): one register where AVX is on (the AVX2
// clones), two elsewhere. Used inside functions only: passed or returned, they would change the ABI
// between the clones.
using D4 = double __attribute__((vector_size(32)));
using F8 = float __attribute__((vector_size(32)));
using I8 = std::int32_t __attribute__((vector_size(32)));

inline I4 Broadcast(std::int32_t v) { return I4{} + v; }

/// Four lanes from any address (a point of PointXYZRGB is only 4-byte aligned): one unaligned
/// vector load (a memcpy into a vector went through two general registers on arm64).
inline I4 LoadLanes(const void* p) {
  using Unaligned = std::int32_t __attribute__((vector_size(16), aligned(4), may_alias));
  return *static_cast<const Unaligned*>(p);
}

/// Bit l set when lane l of a comparison's mask (0 or -1 a lane) is set.
inline int LaneBits(I4 mask) {
#if defined(__SSE2__)
  return _mm_movemask_ps(_mm_castsi128_ps(reinterpret_cast<__m128i>(mask)));
#elif defined(__aarch64__)
  const uint32x4_t bits = {1, 2, 4, 8};
  return static_cast<int>(vaddvq_u32(vandq_u32(reinterpret_cast<uint32x4_t>(mask), bits)));
#else
  return (mask[0] & 1) | (mask[1] & 2) | (mask[2] & 4) | (mask[3] & 8);
#endif
}

/// All ones in every lane when a and b are equal in every lane, else zeros (without leaving the
/// vector registers): compared as two 64-bit halves, then the halves' results and-ed.
inline I4 AllLanesEqual(I4 a, I4 b) {
  const L2 halves = reinterpret_cast<L2>(a) == reinterpret_cast<L2>(b);
  return reinterpret_cast<I4>(halves & __builtin_shufflevector(halves, halves, 1, 0));  // GCC 12 and Clang
}

/// A point's four colour bytes (the vector's last lane, little-endian r, g, b, a) as four lanes.
inline I4 ColourLanes(I4 point) {
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  const __m128i bytes = _mm_srli_si128(reinterpret_cast<__m128i>(point), 12);
  return reinterpret_cast<I4>(_mm_unpacklo_epi16(_mm_unpacklo_epi8(bytes, zero), zero));
#elif defined(__aarch64__)
  const uint8x8_t bytes = vreinterpret_u8_u32(vdup_n_u32(vgetq_lane_u32(reinterpret_cast<uint32x4_t>(point), 3)));
  return reinterpret_cast<I4>(vmovl_u16(vget_low_u16(vmovl_u8(bytes))));
#else
  const auto c = static_cast<std::uint32_t>(point[3]);
  return I4{static_cast<std::int32_t>(c & 0xFFU), static_cast<std::int32_t>((c >> 8) & 0xFFU),
            static_cast<std::int32_t>((c >> 16) & 0xFFU), static_cast<std::int32_t>(c >> 24)};
#endif
}

}  // namespace pointcull::detail

#endif  // POINTCULL_CLIENT_SDK_CULL_LANE4_H_
