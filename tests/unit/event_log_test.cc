// The server's log lines: one event per line, text for people, JSON for collectors, and nothing a
// client sends can break a line.
#include "logging/event_log.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

namespace pointcull::service {
namespace {

constexpr std::int64_t kNoon = 1797508800000;  // 2026-12-17T12:00:00.000Z

std::string Line(LogFormat format, std::initializer_list<LogField> fields) {
  const EventLog log(format, LogLevel::kInfo, -1);
  return log.Format(LogLevel::kWarning, "session_ended", fields.begin(), fields.size(), kNoon + 42);
}

google::protobuf::Struct Parsed(const std::string& json) {
  google::protobuf::Struct s;
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(json, &s).ok()) << json;
  return s;
}

TEST(EventLogTest, TextLinesHaveTimeLevelEventThenTheFieldsInOrder) {
  EXPECT_EQ(Line(LogFormat::kText, {{"robot_id", "arm-3"}, {"frames", 12}, {"reason", "replica r1 is draining"}}),
            "2026-12-17T12:00:00.042Z warning session_ended robot_id=arm-3 frames=12 reason=\"replica r1 is draining\"");
}

TEST(EventLogTest, JsonLinesAreOneObjectWithTypedValues) {
  const std::string line = Line(LogFormat::kJson, {{"robot_id", "arm-3"}, {"frames", 12}, {"resumed", true},
                                                   {"threshold", 0.025}, {"config", {{{"listen", "0.0.0.0:50051"}}}}});
  EXPECT_EQ(line.find('\n'), std::string::npos);
  const auto s = Parsed(line);
  EXPECT_EQ(s.fields().at("time").string_value(), "2026-12-17T12:00:00.042Z");
  EXPECT_EQ(s.fields().at("level").string_value(), "warning");
  EXPECT_EQ(s.fields().at("event").string_value(), "session_ended");
  EXPECT_EQ(s.fields().at("robot_id").string_value(), "arm-3");
  EXPECT_EQ(s.fields().at("frames").number_value(), 12);
  EXPECT_TRUE(s.fields().at("resumed").bool_value());
  EXPECT_DOUBLE_EQ(s.fields().at("threshold").number_value(), 0.025);
  EXPECT_EQ(s.fields().at("config").struct_value().fields().at("listen").string_value(), "0.0.0.0:50051");
}

TEST(EventLogTest, AHostileMessageStaysInsideItsField) {
  const std::string hostile = std::string("bad\n{\"level\":\"error\"}\t\"quoted\" \\ \x01\xff end", 35);
  const std::string json = Line(LogFormat::kJson, {{"reason", hostile}});
  EXPECT_EQ(json.find('\n'), std::string::npos);
  EXPECT_EQ(Parsed(json).fields().at("level").string_value(), "warning");
  const std::string text = Line(LogFormat::kText, {{"reason", hostile}});
  EXPECT_EQ(text.find('\n'), std::string::npos);
  EXPECT_NE(text.find("reason=\"bad\\n{"), std::string::npos) << text;
}

TEST(EventLogTest, NumbersJsonCannotHoldAreStrings) {
  const auto s = Parsed(Line(LogFormat::kJson, {{"a", std::numeric_limits<double>::quiet_NaN()},
                                                {"b", std::numeric_limits<double>::infinity()}}));
  EXPECT_EQ(s.fields().at("a").string_value(), "NaN");
  EXPECT_EQ(s.fields().at("b").string_value(), "Infinity");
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
