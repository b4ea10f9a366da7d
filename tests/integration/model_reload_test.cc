// The model lifecycle on a real pointcull-server process: SIGHUP (and --model-watch) reload the
// model while robots stream; every frame is answered; sessions keep the model they were accepted
// with, new ones get the new one; a truncated file is refused while the old model serves.
#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "models/default_model.h"
#include "pointcull/session.h"
#include "sim/simulation.h"
#include "support/child_process.h"
#include "support/http_client.h"

namespace pointcull::testing {
namespace {

using namespace std::chrono_literals;

// The built-in model's text under another model_id: a second model that classifies the same way
// (so the two can only be told apart by what the server says answered).
std::string ModelText(const std::string& model_id) {
  std::string text = service::DefaultModelText();
  const std::string key = "model_id ";
  const std::size_t at = text.find(key);
  const std::size_t end = text.find('\n', at);
  return text.substr(0, at + key.size()) + model_id + text.substr(end);
}

// As an operator should install a model: written beside it, then renamed over it.
void InstallModel(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  std::ofstream(tmp, std::ios::binary) << text;
  std::filesystem::rename(tmp, path);
}

// The simulator's set A, rendered once and submitted again and again.
const std::vector<PointCloud>& Frames() {
  static const std::vector<PointCloud> frames = [] {
    const sim::Capture lap = sim::TestRunCapture(sim::ObjectSet::kA, 1, 8);
    sim::Renderer renderer;
    sim::SimFrame frame;
    std::vector<PointCloud> out;
    for (std::size_t k = 0; k < lap.poses.size(); ++k) {
      sim::RenderCaptureFrame(renderer, lap, k, 1, frame);
      out.push_back(frame.cloud);
    }
    return out;
  }();
  return frames;
}

// A robot streaming frames from its own thread (every frame sent: no culling) until stopped.
class Robot {
 public:
  Robot(const std::string& target, const std::string& robot_id) {
    SessionOptions options;
    options.target = target;
    options.robot_id = robot_id;
    options.culler.policy.mode = CullMode::kSendAll;
    auto session = Session::Start(options);
    EXPECT_TRUE(session.ok()) << session.status().ToString();
    if (!session.ok()) return;
    session_ = std::move(session).value();
    session_->OnResult([this](const FrameResultInfo& r) {
      std::lock_guard<std::mutex> lock(mu_);
      if (!r.error.ok()) errors_.push_back(r.error.ToString());
      ++by_model_[r.model_id];
    });
    thread_ = std::thread([this] {
      for (std::size_t k = 0; !stop_; ++k) {
        (void)session_->Submit(Frames()[k % Frames().size()]);
        std::this_thread::sleep_for(15ms);
      }
    });
  }
  ~Robot() { Stop(); }

  // Results so far, by the model that answered.
  std::map<std::string, int> ByModel() {
    std::lock_guard<std::mutex> lock(mu_);
    return by_model_;
  }
  int Results(const std::string& model_id) { return ByModel()[model_id]; }
  bool WaitForResults(const std::string& model_id, int at_least) {
    for (int i = 0; i < 600 && Results(model_id) < at_least; ++i) std::this_thread::sleep_for(10ms);
    return Results(model_id) >= at_least;
  }
  // Stops submitting, waits for every answer, and ends the session.
  void Stop() {
    if (session_ == nullptr || stopped_) return;
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    EXPECT_TRUE(session_->Flush(20s));
    session_->Stop();
    stopped_ = true;
  }
  Session& session() { return *session_; }
  std::vector<std::string> errors() {
    std::lock_guard<std::mutex> lock(mu_);
    return errors_;
  }

 private:
  std::unique_ptr<Session> session_;
  std::atomic<bool> stop_{false};
  bool stopped_ = false;
  std::thread thread_;
  std::mutex mu_;
  std::map<std::string, int> by_model_;
  std::vector<std::string> errors_;
};

class ModelReloadTest : public ::testing::Test {
 protected:
  void StartServer(std::vector<std::string> extra = {}) {
    dir_ = TempPath("pointcull-model-reload");
    std::filesystem::create_directories(dir_);
    model_ = dir_ + "/classifier.model";
    InstallModel(model_, ModelText("model-a"));
    std::vector<std::string> args = {"--listen=127.0.0.1:0", "--metrics-listen=127.0.0.1:0", "--port-file=" + dir_ + "/port",
                                     "--replica-id=reload-test", "--log-format=json", "--model=" + model_};
    args.insert(args.end(), extra.begin(), extra.end());
    server_ = std::make_unique<ChildProcess>(POINTCULL_SERVER_BINARY, args, dir_ + "/server.log");
    const int port = WaitForPortFile(dir_ + "/port");
    ASSERT_GT(port, 0) << ReadFile(dir_ + "/server.log");
    target_ = "127.0.0.1:" + std::to_string(port);
    const std::string ports = ReadFile(dir_ + "/port");
    metrics_port_ = std::atoi(ports.substr(ports.find("metrics ") + 8).c_str());
    ASSERT_GT(metrics_port_, 0) << ports;
  }
  void TearDown() override {
    if (server_ != nullptr) {
      server_->Signal(SIGTERM);
      EXPECT_EQ(server_->WaitExit(20s), 0) << ReadFile(dir_ + "/server.log");
    }
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  // Lines of the server's log with "event":"<event>".
  int LogEvents(const std::string& event) {
    const std::string log = ReadFile(dir_ + "/server.log");
    const std::string needle = "\"event\":\"" + event + "\"";
    int n = 0;
    for (std::size_t at = log.find(needle); at != std::string::npos; at = log.find(needle, at + 1)) ++n;
    return n;
  }
  bool WaitForLogEvents(const std::string& event, int count) {
    for (int i = 0; i < 500 && LogEvents(event) < count; ++i) std::this_thread::sleep_for(10ms);
    return LogEvents(event) >= count;
  }
  double Metric(const std::string& sample) {
    const std::string body = HttpGet(metrics_port_, "/metrics").body;
    const std::size_t at = body.find("\n" + sample + " ");
    return at == std::string::npos ? -1 : std::atof(body.c_str() + at + sample.size() + 2);
  }

  std::string dir_, model_, target_;
  int metrics_port_ = 0;
  std::unique_ptr<ChildProcess> server_;
};

TEST_F(ModelReloadTest, SighupSwapsTheModelForNewSessionsUnderLoadAndRefusesACutFile) {
  StartServer();
  Robot first(target_, "robot-first");
  ASSERT_TRUE(first.WaitForResults("model-a", 5));
  EXPECT_EQ(first.session().model_id(), "model-a");

  // A half-copied file: refused, model A goes on serving old and new sessions.
  const std::string b = ModelText("model-b");
  InstallModel(model_, b.substr(0, b.size() / 2));
  server_->Signal(SIGHUP);
  ASSERT_TRUE(WaitForLogEvents("model_reload_failed", 1)) << ReadFile(dir_ + "/server.log");
  EXPECT_EQ(Metric("pointcull_model_reloads_total{result=\"failed\"}"), 1);
  EXPECT_EQ(Metric("pointcull_model_reloads_total{result=\"ok\"}"), 0);
  EXPECT_NE(ReadFile(dir_ + "/server.log").find("cut short"), std::string::npos) << "the log says why";
  Robot second(target_, "robot-second");
  ASSERT_TRUE(second.WaitForResults("model-a", 3)) << "a refused reload must leave model A serving";
  const int first_before = first.Results("model-a");

  // The whole file: new sessions get B, open ones keep A, and frames keep being answered.
  InstallModel(model_, b);
  server_->Signal(SIGHUP);
  ASSERT_TRUE(WaitForLogEvents("model_reloaded", 1)) << ReadFile(dir_ + "/server.log");
  Robot third(target_, "robot-third");
  ASSERT_TRUE(third.WaitForResults("model-b", 5));
  EXPECT_EQ(third.session().model_id(), "model-b");
  ASSERT_TRUE(first.WaitForResults("model-a", first_before + 10)) << "the open session stopped being answered";
  EXPECT_EQ(Metric("pointcull_model_reloads_total{result=\"ok\"}"), 1);
  EXPECT_EQ(Metric("pointcull_model_info{model_id=\"model-b\",version=\"3 (pointcull-train --sim 36 --scenes 12 --seed 1)\"}"), 1);
  EXPECT_EQ(Metric("pointcull_model_info{model_id=\"model-a\",version=\"3 (pointcull-train --sim 36 --scenes 12 --seed 1)\"}"), -1)
      << "only the model new sessions get has a series";

  for (Robot* r : {&first, &second, &third}) r->Stop();
  EXPECT_EQ(first.ByModel(), (std::map<std::string, int>{{"model-a", first.Results("model-a")}}))
      << "a session keeps the model it was accepted with";
  EXPECT_EQ(second.ByModel().count("model-b"), 0U);
  EXPECT_EQ(third.ByModel().count("model-a"), 0U);
  for (Robot* r : {&first, &second, &third}) {
    const SessionCounters c = r->session().counters();
    EXPECT_GT(c.sent, 0U);
    EXPECT_EQ(c.acknowledged, c.sent) << "every frame answered";
    EXPECT_EQ(c.lost, 0U);
    EXPECT_EQ(c.reconnects, 0U) << "a reload ends no stream";
    EXPECT_TRUE(r->errors().empty()) << r->errors().front();
  }
}

TEST_F(ModelReloadTest, TheWatchReloadsAChangedFileAndKeepsServingThroughABadOne) {
  StartServer({"--model-watch=0.1"});
  InstallModel(model_, ModelText("model-b"));
  ASSERT_TRUE(WaitForLogEvents("model_reloaded", 1)) << ReadFile(dir_ + "/server.log");
  EXPECT_NE(ReadFile(dir_ + "/server.log").find("\"trigger\":\"file_changed\""), std::string::npos);
  {
    Robot robot(target_, "robot-watch");
    ASSERT_TRUE(robot.WaitForResults("model-b", 3));
  }
  InstallModel(model_, "pointcull-model 1\nmodel_id broken\n");
  ASSERT_TRUE(WaitForLogEvents("model_reload_failed", 1)) << ReadFile(dir_ + "/server.log");
  std::this_thread::sleep_for(500ms);
  EXPECT_EQ(LogEvents("model_reload_failed"), 1) << "a bad file is tried once, not every interval";
  Robot robot(target_, "robot-after-bad-file");
  ASSERT_TRUE(robot.WaitForResults("model-b", 3));
}

}  // namespace
}  // namespace pointcull::testing
