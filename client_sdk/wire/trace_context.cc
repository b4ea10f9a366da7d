#include "pointcull/trace_context.h"

#include <random>

namespace pointcull {
namespace {

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;  // upper case is not allowed either
}

template <std::size_t N>
bool ParseHex(std::string_view text, std::array<std::uint8_t, N>& out) {
  if (text.size() != 2 * N) return false;
  bool all_zero = true;
  for (std::size_t i = 0; i < N; ++i) {
    const int hi = HexDigit(text[2 * i]), lo = HexDigit(text[2 * i + 1]);
    if (hi < 0 || lo < 0) return false;
    out[i] = static_cast<std::uint8_t>(hi * 16 + lo);
    all_zero = all_zero && out[i] == 0;
  }
  return !all_zero;  // all zeros is the standard's "invalid"
}

template <std::size_t N>
std::string Hex(const std::array<std::uint8_t, N>& bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out(2 * N, '0');
  for (std::size_t i = 0; i < N; ++i) {
    out[2 * i] = kDigits[bytes[i] >> 4];
    out[2 * i + 1] = kDigits[bytes[i] & 15];
  }
  return out;
}

template <std::size_t N>
void FillRandom(std::array<std::uint8_t, N>& bytes) {
  // std::random_device reads the kernel's generator: ids of robots started at the same instant
  // must not collide, which a time-seeded engine cannot promise.
  thread_local std::random_device device;
  do {
    for (std::size_t i = 0; i < N; i += 4) {
      const std::uint32_t r = device();
      for (std::size_t k = 0; k < 4 && i + k < N; ++k) bytes[i + k] = static_cast<std::uint8_t>(r >> (8 * k));
    }
  } while ([&] {
    for (std::uint8_t b : bytes) if (b != 0) return false;
    return true;
  }());
}

}  // namespace

std::optional<TraceContext> TraceContext::Parse(std::string_view h) {
  // version "-" trace-id "-" parent-id "-" flags: 2 + 1 + 32 + 1 + 16 + 1 + 2 = 55.
  if (h.size() < 55 || h[2] != '-' || h[35] != '-' || h[52] != '-') return std::nullopt;
  const int v_hi = HexDigit(h[0]), v_lo = HexDigit(h[1]);
  if (v_hi < 0 || v_lo < 0) return std::nullopt;
  const int version = v_hi * 16 + v_lo;
  if (version == 0xff) return std::nullopt;
  if (version == 0 && h.size() != 55) return std::nullopt;
  if (version != 0 && h.size() > 55 && h[55] != '-') return std::nullopt;
  TraceContext t;
  if (!ParseHex(h.substr(3, 32), t.trace_id) || !ParseHex(h.substr(36, 16), t.span_id)) return std::nullopt;
  const int f_hi = HexDigit(h[53]), f_lo = HexDigit(h[54]);
  if (f_hi < 0 || f_lo < 0) return std::nullopt;
  t.flags = static_cast<std::uint8_t>(f_hi * 16 + f_lo);
  return t;
}

TraceContext TraceContext::New() {
  TraceContext t;
  FillRandom(t.trace_id);
  FillRandom(t.span_id);
  return t;
}

TraceContext TraceContext::Child() const {
  TraceContext t = *this;
  FillRandom(t.span_id);
  return t;
}

std::string TraceContext::ToHeader() const {
  const std::array<std::uint8_t, 1> f{flags};
  return "00-" + TraceIdHex() + "-" + SpanIdHex() + "-" + Hex(f);
}

std::string TraceContext::TraceIdHex() const { return Hex(trace_id); }
std::string TraceContext::SpanIdHex() const { return Hex(span_id); }

}  // namespace pointcull
