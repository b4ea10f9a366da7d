#ifndef POINTCULL_SERVICE_LOGGING_EVENT_LOG_H_
#define POINTCULL_SERVICE_LOGGING_EVENT_LOG_H_

// The server's log: one line per event, for people (text) or for collectors (JSON, one object per
// line). Every line has the time (UTC, milliseconds), the level and the event's name; the fields
// follow in the order given. Session events carry robot_id, session_id, peer, trace_id and, when
// they end, the gRPC code and the reason.
//
//   text: 2026-12-17T17:36:00.123Z info session_ended replica=r1 robot_id=arm-3 code=OK reason="..."
//   json: {"time":"2026-12-17T17:36:00.123Z","level":"info","event":"session_ended","replica":"r1",...}

#include <cstdint>
#include <initializer_list>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace pointcull::service {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarning = 2, kError = 3 };
enum class LogFormat { kText, kJson };

/// "debug", "info", "warning", "error".
const char* LogLevelName(LogLevel level);
std::optional<LogLevel> ParseLogLevel(std::string_view name);
std::optional<LogFormat> ParseLogFormat(std::string_view name);

/// One key and its value. Numbers and booleans are written bare in JSON; strings quoted; an
/// `object` is a list of string pairs written as a nested JSON object (text: key.sub=value).
struct LogField {
  LogField(std::string_view k, std::string_view v) : key(k), text(v) {}
  LogField(std::string_view k, const std::string& v) : key(k), text(v) {}
  LogField(std::string_view k, const char* v) : key(k), text(v) {}
  LogField(std::string_view k, bool v) : key(k), text(v ? "true" : "false"), bare(true) {}
  LogField(std::string_view k, int v) : key(k), text(std::to_string(v)), bare(true) {}
  LogField(std::string_view k, unsigned v) : key(k), text(std::to_string(v)), bare(true) {}
  LogField(std::string_view k, long v) : key(k), text(std::to_string(v)), bare(true) {}
  LogField(std::string_view k, unsigned long v) : key(k), text(std::to_string(v)), bare(true) {}
  LogField(std::string_view k, long long v) : key(k), text(std::to_string(v)), bare(true) {}
  LogField(std::string_view k, unsigned long long v) : key(k), text(std::to_string(v)), bare(true) {}
  LogField(std::string_view k, double v);
  LogField(std::string_view k, std::vector<std::pair<std::string, std::string>> v)
      : key(k), object(std::move(v)), is_object(true) {}

  std::string key;
  std::string text;
  bool bare = false;
  std::vector<std::pair<std::string, std::string>> object;
  bool is_object = false;
};

/// Where and how lines go. Thread-safety: Write() from any thread; each line is one write(2), so
/// lines of concurrent events never interleave. Its lock is a leaf: nothing is called under it.
class EventLog {
 public:
  /// Writes to file descriptor `fd` (the server: standard error).
  EventLog(LogFormat format, LogLevel min_level, int fd = 2);

  bool Enabled(LogLevel level) const { return level >= min_level_; }
  void Write(LogLevel level, std::string_view event, std::initializer_list<LogField> fields) const;
  void Write(LogLevel level, std::string_view event, const std::vector<LogField>& fields) const;

  /// The line Write() would write (no newline), at `unix_millis`: for tests.
  std::string Format(LogLevel level, std::string_view event, const LogField* fields, std::size_t count,
                     std::int64_t unix_millis) const;

  LogFormat format() const { return format_; }
  LogLevel min_level() const { return min_level_; }

 private:
  void WriteFields(LogLevel level, std::string_view event, const LogField* fields, std::size_t count) const;

  LogFormat format_;
  LogLevel min_level_;
  int fd_;
  mutable std::mutex mu_;
};

/// A JSON string literal of `s` (quotes included). Bytes outside printable ASCII are escaped as
/// \u00XX, so a line stays valid JSON whatever a client put in a message.
std::string JsonQuoted(std::string_view s);

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_LOGGING_EVENT_LOG_H_
