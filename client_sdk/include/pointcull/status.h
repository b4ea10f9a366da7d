#ifndef POINTCULL_STATUS_H_
#define POINTCULL_STATUS_H_

/// \file
/// Errors as values for the SDK: every fallible call returns a Status or a Result<T>.
/// The SDK keeps absl and gRPC types out of its public headers, so it has its own small types.

#include <string>
#include <utility>
#include <variant>

#include "pointcull/export.h"

namespace pointcull {

/// What went wrong. The frame-level codes map one to one to the wire's FrameErrorCode.
enum class ErrorCode {
  kOk = 0,
  kInvalidArgument,     ///< A caller-supplied option or value is out of range.
  kTruncated,           ///< Payload shorter than its header says.
  kCorrupt,             ///< Bytes that do not decode (bad magic, checksum, codec failure).
  kUnsupportedVersion,  ///< Payload header version this build does not understand.
  kCodecMismatch,       ///< Codec unknown, not enabled here, or header and frame disagree.
  kTooManyPoints,       ///< More points than the configured limit.
  kPointCountMismatch,  ///< Decoded point count differs from the declared one.
  kNonFinitePoint,      ///< A NaN or infinite coordinate.
  kEmpty,               ///< No points.
  kSizeLimit,           ///< Declared sizes out of bounds (decompression bomb guard).
  kIo,                  ///< A file could not be read or written.
  kInternal,            ///< A bug or an exception from a dependency.
  kRateLimited,         ///< More frames per second than the session may send.
  /// The service refused the session for good (see Session::last_error()); nothing more is sent.
  kSessionFailed,
  /// The server was over capacity and did not process the frame (FRAME_ERROR_OVERLOADED).
  kOverloaded,
};

/// Stable, lower-case name of a code, e.g. "truncated".
POINTCULL_EXPORT const char* ErrorCodeName(ErrorCode code);

/// An error code and a message for humans. Default-constructed Status is OK.
/// [[nodiscard]]: a returned Status that nobody looks at is an error nobody handles; where
/// ignoring one is deliberate, say so with a (void) cast and a comment.
/// Thread-safety: a value type; distinct objects may be used from distinct threads freely.
class [[nodiscard]] POINTCULL_EXPORT Status {
 public:
  Status() = default;
  Status(ErrorCode code, std::string message) : code_(code), message_(std::move(message)) {}

  bool ok() const { return code_ == ErrorCode::kOk; }
  ErrorCode code() const { return code_; }
  const std::string& message() const { return message_; }
  /// "code_name: message", or "ok".
  std::string ToString() const;

 private:
  ErrorCode code_ = ErrorCode::kOk;
  std::string message_;
};

/// Either a T or a non-OK Status. [[nodiscard]] like Status.
/// Thread-safety: a value type, like Status.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : state_(std::move(value)) {}  // NOLINT(google-explicit-constructor)
  Result(Status status) : state_(std::move(status)) {  // NOLINT(google-explicit-constructor)
    if (std::get<Status>(state_).ok()) {
      state_ = Status(ErrorCode::kInternal, "Result constructed from an OK Status without a value");
    }
  }

  bool ok() const { return std::holds_alternative<T>(state_); }
  /// The error; an OK Status when a value is held.
  Status status() const { return ok() ? Status() : std::get<Status>(state_); }

  /// Precondition: ok().
  T& value() & { return std::get<T>(state_); }
  const T& value() const& { return std::get<T>(state_); }
  T&& value() && { return std::get<T>(std::move(state_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  std::variant<T, Status> state_;
};

}  // namespace pointcull

#endif  // POINTCULL_STATUS_H_
