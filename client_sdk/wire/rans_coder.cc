#include "rans_coder.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>

namespace pointcull::detail {

void RansModel::Normalise() {
  std::uint64_t total = 0;
  for (int s = 0; s < alphabet_; ++s) total += counts_[static_cast<std::size_t>(s)];
  freq_.fill(0);
  uniform_ = false;
  empty_ = total == 0;
  if (empty_) {
    BuildStarts();
    return;
  }
  std::uint32_t sum = 0;
  int largest = 0;
  for (int s = 0; s < alphabet_; ++s) {
    const auto i = static_cast<std::size_t>(s);
    if (counts_[i] == 0) continue;
    freq_[i] = static_cast<std::uint16_t>(std::max<std::uint64_t>(1, std::uint64_t{counts_[i]} * kRansScale / total));
    sum += freq_[i];
    if (counts_[i] > counts_[static_cast<std::size_t>(largest)]) largest = s;
  }
  // Rounding down leaves slots over; raising rare symbols to 1 may overdraw. The most frequent
  // symbol absorbs a surplus (it changes its cost least); an overdraw is taken from whichever
  // symbol currently has the most slots, one at a time, never below 1.
  if (sum < kRansScale) {
    auto& f = freq_[static_cast<std::size_t>(largest)];
    f = static_cast<std::uint16_t>(f + kRansScale - sum);
  }
  while (sum > kRansScale) {
    auto widest = std::max_element(freq_.begin(), freq_.begin() + alphabet_);
    --*widest;
    --sum;
  }
  // A near-uniform distribution (colours of a textured scene) codes no better with its table than
  // with the flat one, and the table costs up to a byte a symbol: send whichever is cheaper.
  std::vector<std::uint8_t> table;
  AppendTable(table);
  double explicit_bits = 8.0 * static_cast<double>(table.size());
  for (int s = 0; s < alphabet_; ++s) {
    const auto i = static_cast<std::size_t>(s);
    if (counts_[i] != 0) explicit_bits += counts_[i] * (kRansScaleBits - std::log2(static_cast<double>(freq_[i])));
  }
  const double uniform_bits = static_cast<double>(total) * std::log2(static_cast<double>(alphabet_));
  uniform_ = uniform_bits < explicit_bits;
  if (uniform_) std::fill_n(freq_.begin(), alphabet_, static_cast<std::uint16_t>(kRansScale / alphabet_));
  BuildStarts();
}

void RansModel::BuildStarts() {
  std::uint32_t at = 0;
  for (int s = 0; s < alphabet_; ++s) {
    const auto i = static_cast<std::size_t>(s);
    start_[i] = static_cast<std::uint16_t>(at);
    at += freq_[i];
    // The encoder divides the state by a frequency for every symbol; a 32-bit division costs as
    // much as the rest of the step. With 2^(k-1) < f <= 2^k, m = ceil(2^(31+k) / f) fits 32 bits
    // and (x * m) >> (31 + k) == floor(x / f) for every x < 2^31: the error term x * (m*f - 2^(31+k))
    // stays below 2^(31+k), less than the 1/f gap to the next integer.
    const std::uint32_t f = freq_[i];
    if (f == 0) continue;
    int k = 0;
    while ((1U << k) < f) ++k;
    const std::uint64_t numerator = std::uint64_t{1} << (31 + k);
    encode_[i] = EncodeEntry{static_cast<std::uint32_t>((numerator + f - 1) / f),
                             ((kRansLow >> kRansScaleBits) << kRansWordBits) * f, static_cast<std::uint16_t>(kRansScale - f),
                             static_cast<std::uint16_t>(start_[i]), static_cast<std::uint32_t>(31 + k)};
  }
}

void RansModel::AppendTable(std::vector<std::uint8_t>& out) const {
  if (empty_ || uniform_) {
    out.push_back(empty_ ? kTableEmpty : kTableUniform);
    return;
  }
  out.push_back(kTableExplicit);
  int s = 0;
  while (s < alphabet_) {
    const std::uint32_t f = freq_[static_cast<std::size_t>(s)];
    if (f == 0) {
      int run = 1;
      while (s + run < alphabet_ && run < 256 && freq_[static_cast<std::size_t>(s + run)] == 0) ++run;
      out.push_back(0);
      out.push_back(static_cast<std::uint8_t>(run - 1));
      s += run;
    } else if (f < 0x80) {
      out.push_back(static_cast<std::uint8_t>(f));
      ++s;
    } else {
      out.push_back(static_cast<std::uint8_t>(0x80 | (f >> 8)));
      out.push_back(static_cast<std::uint8_t>(f & 0xFF));
      ++s;
    }
  }
}

bool RansModel::ParseTable(std::span<const std::uint8_t> in, std::size_t& pos) {
  freq_.fill(0);
  if (pos >= in.size()) return false;
  const std::uint8_t kind = in[pos++];
  std::uint32_t sum = 0;
  if (kind == kTableUniform) {
    std::fill_n(freq_.begin(), alphabet_, static_cast<std::uint16_t>(kRansScale / alphabet_));
    sum = kRansScale;
  } else if (kind != kTableEmpty && kind != kTableExplicit) {
    return false;
  }
  int s = kind == kTableExplicit ? 0 : alphabet_;
  while (s < alphabet_) {
    if (pos >= in.size()) return false;
    const std::uint8_t b = in[pos++];
    if (b == 0) {
      if (pos >= in.size()) return false;
      s += 1 + in[pos++];
      if (s > alphabet_) return false;
      continue;
    }
    std::uint32_t f = b;
    if (b >= 0x80) {
      if (pos >= in.size()) return false;
      f = ((b & 0x7FU) << 8) | in[pos++];
      if (f < 0x80 || f > kRansScale) return false;
    }
    freq_[static_cast<std::size_t>(s++)] = static_cast<std::uint16_t>(f);
    sum += f;
    if (sum > kRansScale) return false;
  }
  if (kind == kTableExplicit ? sum != kRansScale : (kind == kTableEmpty) != (sum == 0)) return false;
  empty_ = sum == 0;
  BuildStarts();
  if (!empty_) {
    for (int sym = 0; sym < alphabet_; ++sym) {
      const auto i = static_cast<std::size_t>(sym);
      std::fill_n(slot_symbol_.begin() + start_[i], freq_[i], static_cast<std::uint8_t>(sym));
    }
  }
  return true;
}

void RansEncoder::CountInto(std::span<RansModel> models) const {
  constexpr std::size_t kLanes = 4;
  const std::size_t entries = models.size() * 256;
  std::vector<std::uint32_t> histogram(kLanes * entries, 0);
  std::size_t j = 0;
  for (; j + kLanes <= size_; j += kLanes) {
    for (std::size_t lane = 0; lane < kLanes; ++lane) ++histogram[lane * entries + pending_[j + lane]];
  }
  for (; j < size_; ++j) ++histogram[pending_[j]];
  for (std::size_t e = 0; e < entries; ++e) {
    std::uint32_t total = 0;
    for (std::size_t lane = 0; lane < kLanes; ++lane) total += histogram[lane * entries + e];
    if (total != 0) models[e >> 8].AddCount(static_cast<std::uint32_t>(e & 0xFFU), total);
  }
}

void RansEncoder::Finish(std::span<const RansModel> models, std::vector<std::uint8_t>& out) {
  // Coded last symbol first, so the words come out in the reverse of the decoder's reading order:
  // they fill a buffer from its end. A step emits at most one word (the state is < 2^31 and the
  // limit >= 2^19), so 2 bytes per symbol bound the buffer. Symbol j uses state j % kRansStates, as
  // in decoding.
  // Emission is branch free: a word is always written below the cursor, the cursor moves only
  // when it was due.
  UninitializedVector<std::uint8_t> buffer(2 * size_ + 4 * kRansStates + 8);
  std::uint8_t* const end = buffer.data() + buffer.size();
  std::uint8_t* at = end;
  auto code = [&](std::uint32_t& state, std::uint16_t entry) {
    const RansModel::EncodeEntry& e = models[entry >> 8].encode_entry(entry & 0xFFU);
    const bool shed = state >= e.limit;
    at[-2] = static_cast<std::uint8_t>(state & 0xFF);
    at[-1] = static_cast<std::uint8_t>((state >> 8) & 0xFF);
    at -= shed ? 2 : 0;
    state = shed ? state >> kRansWordBits : state;
    const auto q = static_cast<std::uint32_t>((std::uint64_t{state} * e.reciprocal) >> e.shift);
    // (q << scale bits) + (state - q * freq) + start, with one multiply and no shift.
    state = state + e.start + q * e.complement;
  };
  // kRansStates symbols an iteration, one per state; a fixed-size local array the compiler keeps
  // in registers.
  std::array<std::uint32_t, kRansStates> states;
  states.fill(kRansLow);
  std::size_t j = size_;
  for (; j % kRansStates != 0; --j) code(states[(j - 1) % kRansStates], pending_[j - 1]);
  for (; j > 0; j -= kRansStates) {
    for (std::size_t k = kRansStates; k-- > 0;) code(states[k], pending_[j - kRansStates + k]);
  }
  for (std::size_t k = kRansStates; k-- > 0;) {
    for (int i = 0; i < 4; ++i) *--at = static_cast<std::uint8_t>(states[k] >> (8 * i));
  }
  out.insert(out.end(), at, end);
}
}  // namespace pointcull::detail
