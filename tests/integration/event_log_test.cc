// pointcull-server's log as a collector reads it (--log-format=json): every line parses; the
// configuration comes first with its secrets redacted; session events name the robot, session,
// peer and trace; a wrong token leaves exactly one UNAUTHENTICATED line and its count; frames
// have lines only at the debug level.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "grpc/robot_auth.h"
#include "pointcull/session.h"
#include "pointcull/trace_context.h"
#include "sim/simulation.h"
#include "support/child_process.h"
#include "support/http_client.h"
#include "support/json_reader.h"

namespace pointcull::testing {
namespace {

using namespace std::chrono_literals;
using Struct = JsonValue;

constexpr const char* kSessionKey = "00112233445566778899aabbccddeeff";

std::string Text(const Struct& s, const std::string& key) { return s.Text(key); }

class EventLogProcessTest : public ::testing::Test {
 protected:
  void Run(const std::string& level, int frames) {
    dir_ = TempPath("pointcull-event-log");
    std::filesystem::create_directories(dir_);
    server_ = std::make_unique<ChildProcess>(
        POINTCULL_SERVER_BINARY,
        std::vector<std::string>{"--listen=127.0.0.1:0", "--metrics-listen=127.0.0.1:0", "--port-file=" + dir_ + "/port",
                                 "--replica-id=log-test", "--log-format=json", "--log-level=" + level,
                                 "--auth-tokens-inline=" + service::RobotAuthenticator::TokenFileLine("robot-log", "secret"),
                                 "--session-key=" + std::string(kSessionKey)},
        dir_ + "/server.log");
    const int port = WaitForPortFile(dir_ + "/port");
    ASSERT_GT(port, 0) << ReadFile(dir_ + "/server.log");
    const std::string ports = ReadFile(dir_ + "/port");
    const int metrics_port = std::atoi(ports.substr(ports.find("metrics ") + 8).c_str());

    SessionOptions options;
    options.target = "127.0.0.1:" + std::to_string(port);
    options.robot_id = "robot-log";
    options.bearer_token = "secret";
    options.culler.policy.mode = CullMode::kSendAll;
    robot_trace_ = TraceContext::New();
    options.traceparent = robot_trace_.ToHeader();
    {
      auto session = Session::Start(options);
      ASSERT_TRUE(session.ok()) << session.status().ToString();
      EXPECT_EQ((*session)->trace_id(), robot_trace_.TraceIdHex());
      const sim::Capture lap = sim::TestRunCapture(sim::ObjectSet::kA, 1, frames);
      sim::Renderer renderer;
      sim::SimFrame frame;
      for (int k = 0; k < frames; ++k) {
        sim::RenderCaptureFrame(renderer, lap, static_cast<std::size_t>(k), 1, frame);
        EXPECT_EQ((*session)->Submit(frame.cloud), SubmitOutcome::kQueued);
      }
      ASSERT_TRUE((*session)->Flush(20s));
      session_id_ = (*session)->session_id();
      server_traceparent_ = (*session)->server_traceparent();
      (*session)->Stop();
    }
    {
      options.bearer_token = "not-the-token";
      options.traceparent.clear();
      auto wrong = Session::Start(options);
      ASSERT_TRUE(wrong.ok());
      for (int i = 0; i < 500 && !(*wrong)->failed(); ++i) std::this_thread::sleep_for(10ms);
      EXPECT_TRUE((*wrong)->failed());
      (*wrong)->Stop();
    }
    for (int i = 0; i < 200; ++i) {  // the refused stream's OnDone runs just after the robot sees its end
      metrics_ = HttpGet(metrics_port, "/metrics").body;
      if (metrics_.find("pointcull_sessions_ended_total{code=\"UNAUTHENTICATED\"} 1") != std::string::npos) break;
      std::this_thread::sleep_for(10ms);
    }
    server_->Signal(SIGTERM);
    ASSERT_EQ(server_->WaitExit(20s), 0);
    // Python's json module, an independent reader, takes every line as it comes.
    std::string out;
    FILE* py = popen(("python3 -c 'import json, sys\nfor n, l in enumerate(open(sys.argv[1]), 1): json.loads(l)\n"
                      "print(\"ok\", n)' " + dir_ + "/server.log 2>&1").c_str(), "r");
    ASSERT_NE(py, nullptr);
    char buffer[512];
    while (std::fgets(buffer, sizeof buffer, py) != nullptr) out += buffer;
    EXPECT_EQ(pclose(py), 0) << out;
    EXPECT_EQ(out.rfind("ok ", 0), 0U) << out;
    std::istringstream log(ReadFile(dir_ + "/server.log"));
    for (std::string line; std::getline(log, line);) {
      auto event = ParseJson(line);
      ASSERT_TRUE(event.has_value() && event->kind == JsonValue::Kind::kObject) << "not a JSON object: " << line;
      EXPECT_FALSE(Text(*event, "time").empty()) << line;
      EXPECT_FALSE(Text(*event, "level").empty()) << line;
      events_.push_back(*event);
    }
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::vector<Struct> Events(const std::string& name) const {
    std::vector<Struct> out;
    for (const Struct& e : events_) {
      if (Text(e, "event") == name) out.push_back(e);
    }
    return out;
  }

  std::string dir_, session_id_, server_traceparent_, metrics_;
  TraceContext robot_trace_;
  std::unique_ptr<ChildProcess> server_;
  std::vector<Struct> events_;
};

TEST_F(EventLogProcessTest, JsonLinesParseAndNameEverySession) {
  Run("info", 3);
  ASSERT_FALSE(events_.empty());
  EXPECT_EQ(Text(events_.front(), "event"), "configuration");
  const JsonValue& config = events_.front().Field("config");
  EXPECT_EQ(config.Text("log-format"), "json");
  EXPECT_EQ(config.Text("session-key"), "<redacted>");
  EXPECT_EQ(config.Text("auth-tokens-inline"), "<redacted>");
  EXPECT_EQ(ReadFile(dir_ + "/server.log").find(kSessionKey), std::string::npos) << "a secret reached the log";
  for (const Struct& e : events_) EXPECT_EQ(Text(e, "replica"), "log-test") << Text(e, "event");

  const auto accepted = Events("session_accepted");
  ASSERT_EQ(accepted.size(), 1U);
  EXPECT_EQ(Text(accepted[0], "robot_id"), "robot-log");
  EXPECT_EQ(Text(accepted[0], "session_id"), session_id_);
  EXPECT_EQ(Text(accepted[0], "peer").rfind("ipv4:127.0.0.1:", 0), 0U) << Text(accepted[0], "peer");
  EXPECT_EQ(Text(accepted[0], "trace_id"), robot_trace_.TraceIdHex()) << "the robot's trace is continued";
  EXPECT_EQ(Text(accepted[0], "model_id"), "default-sim6");

  // The replica's span of the robot's trace comes back in the initial metadata.
  const auto server_trace = TraceContext::Parse(server_traceparent_);
  ASSERT_TRUE(server_trace.has_value()) << server_traceparent_;
  EXPECT_EQ(server_trace->TraceIdHex(), robot_trace_.TraceIdHex());
  EXPECT_EQ(server_trace->SpanIdHex(), Text(accepted[0], "span_id"));

  const auto ended = Events("session_ended");
  ASSERT_EQ(ended.size(), 1U);
  EXPECT_EQ(Text(ended[0], "code"), "OK") << "Session::Stop() with nothing unanswered half-closes its stream";
  EXPECT_EQ(Text(ended[0], "level"), "info");
  EXPECT_EQ(Text(ended[0], "session_id"), session_id_);
  EXPECT_EQ(Text(ended[0], "trace_id"), robot_trace_.TraceIdHex());
  EXPECT_EQ(ended[0].Number("frames"), 3);

  const auto refused = Events("session_refused");
  ASSERT_EQ(refused.size(), 1U) << "one line per refused stream";
  EXPECT_EQ(Text(refused[0], "code"), "UNAUTHENTICATED");
  EXPECT_EQ(Text(refused[0], "level"), "warning");
  EXPECT_EQ(Text(refused[0], "robot_id"), "robot-log");
  EXPECT_FALSE(Text(refused[0], "reason").empty());
  EXPECT_EQ(Text(refused[0], "trace_id").size(), 32U) << "a stream without a traceparent gets a trace of its own";
  EXPECT_NE(metrics_.find("pointcull_sessions_ended_total{code=\"UNAUTHENTICATED\"} 1"), std::string::npos) << metrics_;

  EXPECT_TRUE(Events("frame").empty()) << "no per-frame lines at the default level";
  EXPECT_EQ(Events("listening").size(), 1U);
  EXPECT_EQ(Events("stopped").size(), 1U);
}

TEST_F(EventLogProcessTest, TheDebugLevelHasALinePerFrame) {
  Run("debug", 4);
  const auto frames = Events("frame");
  ASSERT_EQ(frames.size(), 4U);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    EXPECT_EQ(frames[k].Number("sequence"), static_cast<double>(k + 1));
    EXPECT_EQ(Text(frames[k], "session_id"), session_id_);
    EXPECT_EQ(Text(frames[k], "codec"), "voxel");
    EXPECT_GT(frames[k].Number("points"), 0);
  }
}

}  // namespace
}  // namespace pointcull::testing
