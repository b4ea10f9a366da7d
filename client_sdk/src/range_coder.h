#ifndef POINTCULL_CLIENT_SDK_SRC_RANGE_CODER_H_
#define POINTCULL_CLIENT_SDK_SRC_RANGE_CODER_H_

// A binary adaptive range coder (the carry-propagating design popularised by LZMA): each bit is
// coded with an 11-bit probability that adapts after every use. Bit trees of such probabilities code
// small symbols (an octree child mask, a colour residual) in O(bits) per symbol.
//
// The decoder faces the network: reading past the end yields zero bytes and is counted, so a caller
// can bound the work a hostile stream causes and report it as corrupt.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace pointcull::detail {

inline constexpr int kProbabilityBits = 11;
inline constexpr std::uint16_t kProbabilityOne = 1U << kProbabilityBits;
inline constexpr int kAdaptShift = 5;
inline constexpr std::uint32_t kTopValue = 1U << 24;

using Probability = std::uint16_t;
inline constexpr Probability kProbabilityHalf = kProbabilityOne / 2;

class RangeEncoder {
 public:
  explicit RangeEncoder(std::vector<std::uint8_t>& out) : out_(out) {}

  void EncodeBit(Probability& p, unsigned bit) {
    const std::uint32_t bound = (range_ >> kProbabilityBits) * p;
    if (bit == 0) {
      range_ = bound;
      p = static_cast<Probability>(p + ((kProbabilityOne - p) >> kAdaptShift));
    } else {
      low_ += bound;
      range_ -= bound;
      p = static_cast<Probability>(p - (p >> kAdaptShift));
    }
    while (range_ < kTopValue) {
      range_ <<= 8;
      ShiftLow();
    }
  }

  /// Codes the low `bits` bits of `symbol`, most significant first, with the bit tree `tree`
  /// (1 << bits entries; entry 0 unused).
  void EncodeTree(Probability* tree, int bits, std::uint32_t symbol) {
    std::uint32_t node = 1;
    for (int i = bits - 1; i >= 0; --i) {
      const unsigned bit = (symbol >> i) & 1U;
      EncodeBit(tree[node], bit);
      node = (node << 1) | bit;
    }
  }

  void Finish() {
    for (int i = 0; i < 5; ++i) ShiftLow();
  }

 private:
  void ShiftLow() {
    if (static_cast<std::uint32_t>(low_) < 0xFF000000U || (low_ >> 32) != 0) {
      const auto carry = static_cast<std::uint8_t>(low_ >> 32);
      std::uint8_t pending = cache_;
      do {
        out_.push_back(static_cast<std::uint8_t>(pending + carry));
        pending = 0xFF;
      } while (--cache_size_ != 0);
      cache_ = static_cast<std::uint8_t>(low_ >> 24);
    }
    ++cache_size_;
    low_ = (low_ & 0x00FFFFFFU) << 8;
  }

  std::vector<std::uint8_t>& out_;
  std::uint64_t low_ = 0;
  std::uint32_t range_ = 0xFFFFFFFFU;
  std::uint8_t cache_ = 0;
  std::uint64_t cache_size_ = 1;
};

class RangeDecoder {
 public:
  explicit RangeDecoder(std::span<const std::uint8_t> in) : in_(in) {
    for (int i = 0; i < 5; ++i) code_ = (code_ << 8) | NextByte();
  }

  unsigned DecodeBit(Probability& p) {
    const std::uint32_t bound = (range_ >> kProbabilityBits) * p;
    unsigned bit;
    if (code_ < bound) {
      range_ = bound;
      p = static_cast<Probability>(p + ((kProbabilityOne - p) >> kAdaptShift));
      bit = 0;
    } else {
      code_ -= bound;
      range_ -= bound;
      p = static_cast<Probability>(p - (p >> kAdaptShift));
      bit = 1;
    }
    while (range_ < kTopValue) {
      range_ <<= 8;
      code_ = (code_ << 8) | NextByte();
    }
    return bit;
  }

  std::uint32_t DecodeTree(Probability* tree, int bits) {
    std::uint32_t node = 1;
    for (int i = 0; i < bits; ++i) node = (node << 1) | DecodeBit(tree[node]);
    return node - (1U << bits);
  }

  /// Bytes read beyond the end of the input (a well-formed stream needs none).
  std::size_t overrun() const { return overrun_; }
  /// True when decoding consumed the input exactly: the decoder reads one byte for each byte the
  /// encoder wrote, so anything else is a truncated or padded stream.
  bool ConsumedExactly() const { return overrun_ == 0 && pos_ == in_.size(); }

 private:
  std::uint32_t NextByte() {
    if (pos_ < in_.size()) return in_[pos_++];
    ++overrun_;
    return 0;
  }

  std::span<const std::uint8_t> in_;
  std::size_t pos_ = 0;
  std::size_t overrun_ = 0;
  std::uint32_t code_ = 0;
  std::uint32_t range_ = 0xFFFFFFFFU;
};

}  // namespace pointcull::detail

#endif  // POINTCULL_CLIENT_SDK_SRC_RANGE_CODER_H_
