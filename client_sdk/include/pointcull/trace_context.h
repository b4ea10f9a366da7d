#ifndef POINTCULL_TRACE_CONTEXT_H_
#define POINTCULL_TRACE_CONTEXT_H_

/// \file
/// W3C Trace Context (https://www.w3.org/TR/trace-context/): the `traceparent` header a session
/// sends on its stream, so the server's log lines for that session carry the robot's trace id and
/// a tracing backend can join them with the robot's own spans.
///   traceparent: 00-<trace id, 32 hex>-<parent span id, 16 hex>-<flags, 2 hex>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "pointcull/export.h"

namespace pointcull {

/// One position in a trace. Thread-safety: a value type.
struct POINTCULL_EXPORT TraceContext {
  std::array<std::uint8_t, 16> trace_id{};
  std::array<std::uint8_t, 8> span_id{};
  std::uint8_t flags = 0x01;  ///< bit 0: sampled

  /// A `traceparent` value, or nothing when it is not one: version ff, a version 00 header not
  /// exactly 55 characters, upper-case or non-hex digits, an all-zero trace or span id. A later
  /// version's header is read by its first four fields, as the standard asks.
  static std::optional<TraceContext> Parse(std::string_view traceparent);
  /// A new trace (random trace and span ids, sampled). Thread-safety: any thread.
  static TraceContext New();
  /// The same trace, a new span id: what a service that continues the trace hands on.
  TraceContext Child() const;

  /// "00-<trace id>-<span id>-<flags>".
  std::string ToHeader() const;
  std::string TraceIdHex() const;
  std::string SpanIdHex() const;
};

}  // namespace pointcull

#endif  // POINTCULL_TRACE_CONTEXT_H_
