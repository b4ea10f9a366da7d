// The server's log lines: one event per line, text for people, JSON for collectors, and nothing a
// client sends can break a line.
#include "logging/event_log.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <limits>
#include <string>

#include "support/json_reader.h"

namespace pointcull::service {
namespace {

constexpr std::int64_t kNoon = 1797508800000;  // 2026-12-17T12:00:00.000Z

std::string Line(LogFormat format, std::initializer_list<LogField> fields) {
  const EventLog log(format, LogLevel::kInfo, -1);
  return log.Format(LogLevel::kWarning, "session_ended", fields.begin(), fields.size(), kNoon + 42);
}

using ::pointcull::testing::JsonValue;

JsonValue Parsed(const std::string& json) {
  auto v = ::pointcull::testing::ParseJson(json);
  EXPECT_TRUE(v.has_value() && v->kind == JsonValue::Kind::kObject) << "not a JSON object: " << json;
  return v.value_or(JsonValue{});
}

TEST(EventLogTest, TextLinesHaveTimeLevelEventThenTheFieldsInOrder) {
  EXPECT_EQ(Line(LogFormat::kText, {{"robot_id", "arm-3"}, {"frames", 12}, {"reason", "replica r1 is draining"}}),
            "2026-12-17T12:00:00.042Z warning session_ended robot_id=arm-3 frames=12 reason=\"replica r1 is draining\"");
}

TEST(EventLogTest, JsonLinesAreOneObjectWithTypedValues) {
  const std::string line = Line(LogFormat::kJson, {{"robot_id", "arm-3"}, {"frames", 12}, {"resumed", true},
                                                   {"threshold", 0.025}, {"config", {{{"listen", "0.0.0.0:50051"}}}}});
  EXPECT_EQ(line.find('\n'), std::string::npos);
  const JsonValue s = Parsed(line);
  EXPECT_EQ(s.Text("time"), "2026-12-17T12:00:00.042Z");
  EXPECT_EQ(s.Text("level"), "warning");
  EXPECT_EQ(s.Text("event"), "session_ended");
  EXPECT_EQ(s.Text("robot_id"), "arm-3");
  EXPECT_EQ(s.Number("frames"), 12);
  EXPECT_EQ(s.Field("resumed").kind, JsonValue::Kind::kBool);
  EXPECT_TRUE(s.Field("resumed").boolean);
  EXPECT_DOUBLE_EQ(s.Number("threshold"), 0.025);
  EXPECT_EQ(s.Field("config").Text("listen"), "0.0.0.0:50051");
}

TEST(EventLogTest, AHostileMessageStaysInsideItsField) {
  const std::string hostile = std::string("bad\n{\"level\":\"error\"}\t\"quoted\" \\ \x01\xff end", 35);
  const std::string json = Line(LogFormat::kJson, {{"reason", hostile}});
  EXPECT_EQ(json.find('\n'), std::string::npos);
  const JsonValue parsed = Parsed(json);
  EXPECT_EQ(parsed.Text("level"), "warning");
  // Every byte comes back: the ASCII ones as they were, 0xff as its Latin-1 code point U+00FF.
  EXPECT_EQ(parsed.Text("reason"), hostile.substr(0, 34) + "\xc3\xbf");
  const std::string text = Line(LogFormat::kText, {{"reason", hostile}});
  EXPECT_EQ(text.find('\n'), std::string::npos);
  EXPECT_NE(text.find("reason=\"bad\\n{"), std::string::npos) << text;
}

TEST(EventLogTest, NumbersJsonCannotHoldAreStrings) {
  const JsonValue s = Parsed(Line(LogFormat::kJson, {{"a", std::numeric_limits<double>::quiet_NaN()},
                                                      {"b", std::numeric_limits<double>::infinity()}}));
  EXPECT_EQ(s.Text("a"), "NaN");
  EXPECT_EQ(s.Text("b"), "Infinity");
}

TEST(EventLogTest, LevelsBelowTheMinimumAreNotWritten) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  {
    const EventLog log(LogFormat::kText, LogLevel::kInfo, fds[1]);
    EXPECT_FALSE(log.Enabled(LogLevel::kDebug));
    log.Write(LogLevel::kDebug, "frame", {{"sequence", 1}});
    log.Write(LogLevel::kInfo, "listening", {{"port", 50051}});
  }
  close(fds[1]);
  char buffer[512] = {};
  const ssize_t n = read(fds[0], buffer, sizeof buffer - 1);
  close(fds[0]);
  ASSERT_GT(n, 0);
  const std::string out(buffer, static_cast<std::size_t>(n));
  EXPECT_EQ(out.find("frame"), std::string::npos);
  EXPECT_NE(out.find(" info listening port=50051\n"), std::string::npos) << out;
}

TEST(EventLogTest, NamesParse) {
  EXPECT_EQ(ParseLogLevel("debug"), LogLevel::kDebug);
  EXPECT_EQ(ParseLogLevel("loud"), std::nullopt);
  EXPECT_EQ(ParseLogFormat("json"), LogFormat::kJson);
  EXPECT_EQ(ParseLogFormat("xml"), std::nullopt);
}

}  // namespace
}  // namespace pointcull::service
