#include "logging/event_log.h"

#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

namespace pointcull::service {
namespace {

std::string UtcMillis(std::int64_t unix_millis) {
  const std::time_t seconds = static_cast<std::time_t>(unix_millis / 1000);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char out[96];  // what the compiler allows for any int fields; a real time takes 24
  std::snprintf(out, sizeof out, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
                tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(unix_millis % 1000));
  return out;
}

// A text value: bare when it is one plain word, else quoted with JSON's escapes (so a value can
// never end a field early or start a new line).
std::string TextValue(std::string_view v) {
  bool plain = !v.empty();
  for (unsigned char c : v) {
    if (c <= ' ' || c >= 0x7f || c == '"' || c == '=' || c == '\\') {
      plain = false;
      break;
    }
  }
  return plain ? std::string(v) : JsonQuoted(v);
}

}  // namespace

const char* LogLevelName(LogLevel level) {
  switch (level) {
    case LogLevel::kDebug: return "debug";
    case LogLevel::kInfo: return "info";
    case LogLevel::kWarning: return "warning";
    case LogLevel::kError: return "error";
  }
  return "info";
}

std::optional<LogLevel> ParseLogLevel(std::string_view name) {
  for (LogLevel l : {LogLevel::kDebug, LogLevel::kInfo, LogLevel::kWarning, LogLevel::kError}) {
    if (name == LogLevelName(l)) return l;
  }
  return std::nullopt;
}

std::optional<LogFormat> ParseLogFormat(std::string_view name) {
  if (name == "text") return LogFormat::kText;
  if (name == "json") return LogFormat::kJson;
  return std::nullopt;
}

LogField::LogField(std::string_view k, double v) : key(k), bare(true) {
  if (!std::isfinite(v)) {
    text = std::isnan(v) ? "NaN" : v > 0 ? "Infinity" : "-Infinity";
    bare = false;  // JSON has no such numbers: a string says what it was
    return;
  }
  char out[32];
  std::snprintf(out, sizeof out, "%.6g", v);
  text = out;
}

std::string JsonQuoted(std::string_view s) {
  std::string out;
  out.reserve(s.size() + 2);
  out += '"';
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20 || c >= 0x7f) {
          char esc[8];
          std::snprintf(esc, sizeof esc, "\\u%04x", c);
          out += esc;
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  out += '"';
  return out;
}

EventLog::EventLog(LogFormat format, LogLevel min_level, int fd)
    : format_(format), min_level_(min_level), fd_(fd) {}

std::string EventLog::Format(LogLevel level, std::string_view event, const LogField* fields, std::size_t count,
                             std::int64_t unix_millis) const {
  std::string line;
  if (format_ == LogFormat::kJson) {
    line = "{\"time\":\"" + UtcMillis(unix_millis) + "\",\"level\":\"" + LogLevelName(level) +
           "\",\"event\":" + JsonQuoted(event);
    for (std::size_t i = 0; i < count; ++i) {
      const LogField& f = fields[i];
      line += "," + JsonQuoted(f.key) + ":";
      if (f.is_object) {
        line += '{';
        for (std::size_t j = 0; j < f.object.size(); ++j) {
          if (j > 0) line += ',';
          line += JsonQuoted(f.object[j].first) + ":" + JsonQuoted(f.object[j].second);
        }
        line += '}';
      } else {
        line += f.bare ? f.text : JsonQuoted(f.text);
      }
    }
    line += '}';
    return line;
  }
  line = UtcMillis(unix_millis) + " " + LogLevelName(level) + " " + std::string(event);
  for (std::size_t i = 0; i < count; ++i) {
    const LogField& f = fields[i];
    if (f.is_object) {
      for (const auto& [k, v] : f.object) line += " " + f.key + "." + k + "=" + TextValue(v);
    } else {
      line += " " + f.key + "=" + (f.bare ? f.text : TextValue(f.text));
    }
  }
  return line;
}

void EventLog::WriteFields(LogLevel level, std::string_view event, const LogField* fields,
                           std::size_t count) const {
  if (!Enabled(level)) return;
  const auto now = std::chrono::duration_cast<std::chrono::milliseconds>(
                       std::chrono::system_clock::now().time_since_epoch())
                       .count();
  std::string line = Format(level, event, fields, count, now);
  line += '\n';
  std::lock_guard<std::mutex> lock(mu_);
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // a closed log is not the server's failure
    done += static_cast<std::size_t>(n);
  }
}

void EventLog::Write(LogLevel level, std::string_view event, std::initializer_list<LogField> fields) const {
  WriteFields(level, event, fields.begin(), fields.size());
}

void EventLog::Write(LogLevel level, std::string_view event, const std::vector<LogField>& fields) const {
  WriteFields(level, event, fields.data(), fields.size());
}

}  // namespace pointcull::service
