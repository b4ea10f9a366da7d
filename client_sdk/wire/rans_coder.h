#ifndef POINTCULL_CLIENT_SDK_WIRE_RANS_CODER_H_
#define POINTCULL_CLIENT_SDK_WIRE_RANS_CODER_H_

// A static-model range asymmetric numeral system (rANS) coder with 16-bit renormalisation.
//
// Why not the adaptive binary range coder the voxel codec started with: it spends one adaptive
// binary decision per bit of every symbol (8 for an octree mask, 4 per colour channel), ~20 a point,
// and on a 33k-point filtered frame that alone took 9-22 ms to encode and decode. Counting each
// model's symbols first and coding whole symbols against those counts takes one step per symbol
// (a table lookup to decode), at a cost of a few hundred bytes of tables per frame.
//
// The encoder codes in reverse (rANS is last-in first-out) so the decoder reads forward. Every
// model's table travels in the stream; the decoder faces the network, so every table and every
// state it reads is validated, and reading past the end is counted instead of performed.

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "uninitialized_vector.h"

namespace pointcull::detail {

inline constexpr int kRansScaleBits = 12;
inline constexpr std::uint32_t kRansScale = 1U << kRansScaleBits;
// The state lives in [kRansLow, 2^31) and is renormalised 16 bits at a time: one decoded symbol
// never needs more than one 16-bit word (the byte-wise variant needed up to two bytes a step, and
// its two branch-free refill checks were a third of decoding), and states below 2^31 keep the
// encoder's reciprocal division exact.
inline constexpr std::uint32_t kRansLow = 1U << 15;
inline constexpr int kRansWordBits = 16;
// Interleaved states: symbol j uses state j % kRansStates. One state's steps form a chain of
// dependent multiplies and loads; two chains cut decoding office1 from 1.6 to 1.3 ms here, four
// measured no better.
inline constexpr std::size_t kRansStates = 2;

/// One symbol distribution over an alphabet of up to 256 symbols, quantised to kRansScale.
class RansModel {
 public:
  /// Empty model (codes nothing) over `alphabet` symbols.
  explicit RansModel(int alphabet = 256) : alphabet_(alphabet) {}

  int alphabet() const { return alphabet_; }
  bool empty() const { return empty_; }

  /// Counts `n` occurrences (encoder's first pass).
  void AddCount(std::uint32_t symbol, std::uint32_t n) { counts_[symbol] += n; }

  /// Turns the counts into frequencies summing to kRansScale, every seen symbol at least 1, or into
  /// the flat distribution when that codes the counted symbols more cheaply (table included).
  /// The alphabet must be a power of two no larger than kRansScale.
  void Normalise();

  /// Appends the table: a kind byte (empty, flat, explicit), then for an explicit one the
  /// frequencies (runs of absent symbols take two bytes).
  void AppendTable(std::vector<std::uint8_t>& out) const;

  /// Reads a table written by AppendTable from `in` at `pos`; false if it is malformed (frequencies
  /// not summing to kRansScale, symbols beyond the alphabet, bytes missing).
  bool ParseTable(std::span<const std::uint8_t> in, std::size_t& pos);

  std::uint32_t freq(std::uint32_t s) const { return freq_[s]; }
  std::uint32_t start(std::uint32_t s) const { return start_[s]; }
  /// What the encoder needs of a symbol, in one load.
  struct EncodeEntry {
    std::uint32_t reciprocal;  // floor(x / freq) == (x * reciprocal) >> shift for x < 2^31
    std::uint32_t limit;       // states at or above it shed a word before coding the symbol
    std::uint16_t complement;  // kRansScale - freq: the step is state + start + q * complement
    std::uint16_t start;
    std::uint32_t shift;
  };
  const EncodeEntry& encode_entry(std::uint32_t s) const { return encode_[s]; }
  /// The symbol whose slot range holds `slot` (< kRansScale); only after ParseTable.
  std::uint8_t SymbolAt(std::uint32_t slot) const { return slot_symbol_[slot]; }

 private:
  void BuildStarts();

  static constexpr std::uint8_t kTableEmpty = 0, kTableUniform = 1, kTableExplicit = 2;

  int alphabet_;
  bool empty_ = true;
  bool uniform_ = false;
  std::array<std::uint32_t, 256> counts_{};
  // 16-bit (kRansScale fits) so that the decoders' 32-bit stores cannot alias them: the compiler
  // keeps them in registers across a decode loop instead of reloading after every store.
  std::array<std::uint16_t, 256> freq_{};
  std::array<std::uint16_t, 256> start_{};
  std::array<EncodeEntry, 256> encode_{};
  // Inline rather than a vector: a decode step finds its symbol at a fixed offset from the model,
  // one dependent load fewer than through the vector's pointer.
  std::array<std::uint8_t, kRansScale> slot_symbol_{};
};

/// Collects (model index, symbol) pairs in coding order, then writes them as one rANS stream.
class RansEncoder {
 public:
  /// Room for `capacity` symbols; adding beyond it is a programming error.
  explicit RansEncoder(std::size_t capacity) : pending_(capacity) {}

  /// Adds (model, symbol) pairs through a cursor that lives in the caller's frame (through the
  /// members, every byte a hot loop stores elsewhere, which may alias them, forced a reload).
  /// Release() records what was added; use the encoder again only after it.
  class Appender {
   public:
    explicit Appender(RansEncoder& e) : e_(e), at_(e.pending_.data() + e.size_) {}
    void Add(std::uint32_t model, std::uint32_t symbol) { *at_++ = static_cast<std::uint16_t>((model << 8) | symbol); }
    void Release() { e_.size_ = static_cast<std::size_t>(at_ - e_.pending_.data()); }

   private:
    RansEncoder& e_;
    std::uint16_t* at_;
  };

  /// Adds every symbol added so far to its model's counts. Four interleaved histograms: runs of one
  /// symbol (a flat colour patch) would otherwise chain every increment through one memory word.
  void CountInto(std::span<RansModel> models) const;

  /// Appends the stream: the kRansStates final states (4 bytes each) followed by the renormalisation
  /// words (16-bit, little-endian) in the order the decoder reads them. `models[i]` is model index i;
  /// each must be normalised and hold every symbol added for it.
  void Finish(std::span<const RansModel> models, std::vector<std::uint8_t>& out);

 private:
  UninitializedVector<std::uint16_t> pending_;  // model << 8 | symbol: 2 bytes a symbol, not a pointer
  std::size_t size_ = 0;
};

// kRansStates states take turns over one byte stream: a symbol's decode depends on its state's
// previous step, so taking turns overlaps the chains.
// Renormalisation is branch-free (a step needs a word or not, unpredictably): reads past the end
// repeat the last word and are only counted, so a hostile stream costs O(1) per symbol and is
// condemned by failed() / FinishedCleanly().
class RansDecoder {
 public:
  explicit RansDecoder(std::span<const std::uint8_t> in)
      : data_(in.size() < 2 ? kNoBytes.data() : in.data()),
        size_(in.size()),
        last_word_(in.size() < 2 ? 0 : in.size() - 2) {
    for (std::uint32_t& state : state_) {
      for (int i = 0; i < 4; ++i) {
        state = (state << 8) | (pos_ < size_ ? in[pos_] : 0U);
        ++pos_;
      }
      if (state < kRansLow || state >= (1U << 31)) bad_state_ = true;
    }
  }

  /// Decodes one symbol of `model`. A hostile stream can make the result garbage, never unsafe:
  /// callers check failed() before trusting the decoded data as a whole.
  [[gnu::always_inline]] std::uint32_t Decode(const RansModel& model) {
    std::uint32_t& state = state_[turn_];
    turn_ = (turn_ + 1) % kRansStates;
    return Step(state, pos_, bad_state_, model);
  }

  /// For hot loops that decode symbols two at a time (the first on the state whose turn it is, the
  /// second on the other; kRansStates == 2): the states and the read position live in the Pairs
  /// object, a local the loop's own stores cannot alias, so they stay in registers. Through the
  /// decoder's members every step reloaded them (a store to a decoded uint32/uint64 output may
  /// alias a state or the position), which made decoding office1's colours 40 % slower.
  /// Release() hands them back; use the decoder again only after it.
  class Pairs {
   public:
    explicit Pairs(RansDecoder& d)
        : d_(d), first_(d.state_[d.turn_]), second_(d.state_[(d.turn_ + 1) % kRansStates]), pos_(d.pos_) {}
    [[gnu::always_inline]] std::uint32_t First(const RansModel& m) { return d_.Step(first_, pos_, bad_, m); }
    [[gnu::always_inline]] std::uint32_t Second(const RansModel& m) { return d_.Step(second_, pos_, bad_, m); }
    /// `decoded` symbols were decoded through this object (First and Second in turn, so an odd
    /// count ended on First): the decoder's next turn follows from it.
    void Release(std::size_t decoded) {
      d_.state_[d_.turn_] = first_;
      d_.state_[(d_.turn_ + 1) % kRansStates] = second_;
      d_.turn_ = (d_.turn_ + decoded) % kRansStates;
      d_.pos_ = pos_;
      d_.bad_state_ = d_.bad_state_ || bad_;
    }

   private:
    RansDecoder& d_;
    std::uint32_t first_, second_;
    std::size_t pos_;
    bool bad_ = false;
  };
  static_assert(kRansStates == 2, "Pairs takes turns over exactly two states");

  bool failed() const { return bad_state_ || pos_ > size_; }
  /// True when the stream ended exactly where the encoder's did: every byte read and both states
  /// back at the encoder's initial value. Anything else is truncation, padding or corruption.
  bool FinishedCleanly() const {
    return !failed() && pos_ == size_ &&
           std::all_of(state_.begin(), state_.end(), [](std::uint32_t s) { return s == kRansLow; });
  }

 private:
  [[gnu::always_inline]] std::uint32_t Step(std::uint32_t& state, std::size_t& pos, bool& bad,
                                            const RansModel& model) const {
    if (model.empty()) {
      bad = true;
      return 0;
    }
    const std::uint32_t slot = state & (kRansScale - 1);
    const std::uint32_t s = model.SymbolAt(slot);
    state = model.freq(s) * (state >> kRansScaleBits) + slot - model.start(s);
    // After a step the state is >= 2^3, so one word always restores it to >= kRansLow = 2^15.
    const bool refill = state < kRansLow;
    const std::uint8_t* const word = data_ + std::min(pos, last_word_);
    const std::uint32_t bits = std::uint32_t{word[0]} | (std::uint32_t{word[1]} << 8);
    state = refill ? (state << kRansWordBits) | bits : state;
    pos += refill ? 2 : 0;
    return s;
  }

  static constexpr std::array<std::uint8_t, 2> kNoBytes{};  // what a stream under a word reads
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t last_word_;  // word reads are clamped here
  std::size_t pos_ = 0;
  std::array<std::uint32_t, kRansStates> state_{};
  std::size_t turn_ = 0;
  bool bad_state_ = false;
};

}  // namespace pointcull::detail

#endif  // POINTCULL_CLIENT_SDK_WIRE_RANS_CODER_H_
