// The metrics proven with the real thing: a pointcull-server process, a real Prometheus (Debian's
// package) scraping it every second, a robot session streaming simulated frames through the SDK.
// Prometheus' HTTP API must then report exactly what the test sent, and every PromQL expression of
// the Grafana dashboard (deploy/grafana/dashboards/pointcull.json) must parse and return data.
//
// With POINTCULL_DASHBOARD_PNG=path the test also renders the dashboard's key panels from the same
// queries to a PNG with gnuplot (scripts/dashboard-snapshot.sh; POINTCULL_DASHBOARD_SECONDS makes
// the traffic last that long).
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "pointcull/version.h"
#include "pointcull/codec.h"
#include "pointcull/session.h"
#include "models/default_model.h"
#include "support/child_process.h"
#include "support/http_client.h"
#include "support/json_reader.h"
#include "support/test_server.h"
#include "sim/simulation.h"

namespace pointcull::testing {
namespace {

// Prometheus' and Grafana's JSON, read with the tests' own reader (protobuf's Struct reads wrong in
// the ThreadSanitizer build: support/json_reader.h).
using Value = JsonValue;

constexpr const char* kPrometheus = "/usr/bin/prometheus";

// One instant query; the parsed "data" object, or nullopt with the reason in `error`.
std::optional<Value> Query(int port, const std::string& promql, std::string& error, double at = 0) {
  std::string path = "/api/v1/query?query=" + UrlEncode(promql);
  if (at > 0) path += "&time=" + std::to_string(at);
  const HttpResponse r = HttpGet(port, path);
  const std::optional<Value> reply = r.status == 0 ? std::nullopt : ParseJson(r.body);
  if (!reply) {
    error = "HTTP " + std::to_string(r.status) + ": " + r.body.substr(0, 300);
    return std::nullopt;
  }
  if (reply->Text("status") != "success") {
    error = r.body.substr(0, 300);
    return std::nullopt;
  }
  return reply->Field("data");
}

// The sum of an instant vector's values (NaN when it has no sample).
double Scalar(int port, const std::string& promql) {
  std::string error;
  const auto data = Query(port, promql, error);
  if (!data) return std::nan("");
  double sum = 0;
  bool any = false;
  for (const Value& sample : data->Field("result").items) {
    const std::vector<Value>& value = sample.Field("value").items;  // [time, "number"]
    if (value.size() != 2) return std::nan("");
    sum += std::stod(value[1].text);
    any = true;
  }
  return any ? sum : std::nan("");
}

void CollectExprs(const Value& v, std::vector<std::string>& out) {
  for (const auto& [key, child] : v.fields) {
    if (key == "expr" && child.kind == Value::Kind::kString) out.push_back(child.text);
    CollectExprs(child, out);
  }
  for (const Value& child : v.items) CollectExprs(child, out);
}

std::string ReplaceAll(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) {
    s.replace(at, from.size(), to);
  }
  return s;
}

double Now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// What the robot side did, to compare with what Prometheus saw.
struct Traffic {
  std::uint64_t sent = 0, answered = 0, culled_reported = 0, raw_bytes_sent = 0, payload_bytes = 0, forced = 0;
  double started = 0;
};

class PrometheusTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ASSERT_TRUE(std::filesystem::exists(kPrometheus))
        << kPrometheus << " is missing: scripts/install-deps.sh installs Debian's prometheus package";
    dir_ = TempPath("pointcull-prometheus");
    std::filesystem::create_directories(dir_);
    metrics_port_ = FreeLoopbackPort();
    // A model file (the built-in one's text), so the traffic can include a reload.
    std::ofstream(dir_ + "/model") << service::DefaultModelText();
    server_ = new ChildProcess(POINTCULL_SERVER_BINARY,
                               {"--listen=127.0.0.1:0", "--metrics-listen=127.0.0.1:" + std::to_string(metrics_port_),
                                "--port-file=" + dir_ + "/port", "--replica-id=prom-test", "--model=" + dir_ + "/model"},
                               dir_ + "/server.log");
    grpc_port_ = WaitForPortFile(dir_ + "/port");
    ASSERT_GT(grpc_port_, 0) << ReadFile(dir_ + "/server.log");

    std::ofstream(dir_ + "/prometheus.yml")
        << "global:\n  scrape_interval: 1s\n  evaluation_interval: 1s\n"
        << "scrape_configs:\n  - job_name: pointcull\n    static_configs:\n"
        << "      - targets: ['127.0.0.1:" << metrics_port_ << "']\n";
    prometheus_port_ = FreeLoopbackPort();
    prometheus_ = new ChildProcess(kPrometheus,
                                   {"--config.file=" + dir_ + "/prometheus.yml", "--storage.tsdb.path=" + dir_ + "/tsdb",
                                    "--web.listen-address=127.0.0.1:" + std::to_string(prometheus_port_),
                                    "--log.level=warn"},
                                   dir_ + "/prometheus.log");
    for (int i = 0; i < 300 && HttpGet(prometheus_port_, "/-/ready").status != 200; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ASSERT_EQ(HttpGet(prometheus_port_, "/-/ready").status, 200) << ReadFile(dir_ + "/prometheus.log");
    traffic_.started = Now();
    StreamTraffic();
    server_->Signal(SIGHUP);  // one model reload, of the same file: counted ok
  }

  static void TearDownTestSuite() {
    if (prometheus_ != nullptr) prometheus_->Signal(SIGTERM), prometheus_->WaitExit(std::chrono::seconds(10));
    if (server_ != nullptr) server_->Signal(SIGTERM), server_->WaitExit(std::chrono::seconds(10));
    delete prometheus_;
    delete server_;
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  // A robot's laps around set A through the SDK (paper loop: some frames culled), then one corrupt
  // frame on a raw stream.
  static void StreamTraffic() {
    const char* seconds_env = std::getenv("POINTCULL_DASHBOARD_SECONDS");
    const double seconds = seconds_env ? std::atof(seconds_env) : 0;
    const std::string target = "127.0.0.1:" + std::to_string(grpc_port_);
    SessionOptions options;
    options.target = target;
    options.robot_id = "prometheus-robot";
    auto session = Session::Start(options);
    ASSERT_TRUE(session.ok()) << session.status().ToString();
    std::atomic<std::uint64_t> answered{0};
    (*session)->OnResult([&](const FrameResultInfo& r) { answered += r.error.ok() ? 1 : 0; });
    const sim::Capture lap = sim::TestRunCapture(sim::ObjectSet::kA, 1, 12);
    sim::Renderer renderer;
    sim::SimFrame frame;
    std::uint64_t culled_since = 0;
    for (std::size_t k = 0; k == 0 || Now() - traffic_.started < seconds || k < lap.poses.size(); ++k) {
      sim::RenderCaptureFrame(renderer, lap, k % lap.poses.size(), 1 + k / lap.poses.size(), frame);
      SubmitInfo info;
      const SubmitOutcome outcome = (*session)->Submit(frame.cloud, std::chrono::steady_clock::now(), &info);
      if (outcome == SubmitOutcome::kQueued) {
        ++traffic_.sent;
        traffic_.culled_reported += culled_since;
        traffic_.raw_bytes_sent += info.raw_bytes;
        traffic_.payload_bytes += info.payload_bytes;
        traffic_.forced += info.forced ? 1 : 0;
        culled_since = 0;
      } else if (outcome == SubmitOutcome::kCulled) {
        ++culled_since;
      }
      ASSERT_TRUE((*session)->Flush(std::chrono::seconds(20)));
      if (seconds > 0) std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    (*session)->Stop();
    traffic_.answered = answered;

    auto stub = v1::ClassifierService::NewStub(grpc::CreateChannel(target, grpc::InsecureChannelCredentials()));
    TestStream stream(*stub);
    ASSERT_TRUE(stream.Start("prometheus-corrupt"));
    PointCloud cloud;
    cloud.points.resize(50, PointXYZRGB{0.1F, 0.2F, 1.5F, 1, 2, 3, 255});
    std::vector<std::uint8_t> payload = *EncodePayload(cloud, EncodeOptions{.codec = Codec::kRaw});
    payload[payload.size() / 2] ^= 0x40;
    ASSERT_TRUE(stream.SendFrame(1, Codec::kRaw, payload, 50));
    v1::FrameResult result;
    ASSERT_TRUE(stream.ReadResult(&result));
    ASSERT_TRUE(result.has_error());
    EXPECT_TRUE(stream.Finish().ok());
    traffic_.payload_bytes += payload.size();
  }

  // Waits until Prometheus has scraped the final counts (decoded frames and the corrupt one).
  static bool WaitForScrape() {
    for (int i = 0; i < 300; ++i) {
      if (Scalar(prometheus_port_, "pointcull_frames_decoded_total") == static_cast<double>(traffic_.sent) &&
          Scalar(prometheus_port_, "pointcull_frames_rejected_total{code=\"corrupt\"}") == 1 &&
          Scalar(prometheus_port_, "sum(pointcull_sessions_ended_total)") == 2 &&
          Scalar(prometheus_port_, "pointcull_model_reloads_total{result=\"ok\"}") == 1) {
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  }

  static inline ChildProcess* server_ = nullptr;
  static inline ChildProcess* prometheus_ = nullptr;
  static inline std::string dir_;
  static inline int metrics_port_ = 0, grpc_port_ = 0, prometheus_port_ = 0;
  static inline Traffic traffic_;
};

TEST_F(PrometheusTest, ThePrometheusServerCountsWhatTheRobotSent) {
  ASSERT_GT(traffic_.sent, 3U);
  ASSERT_TRUE(WaitForScrape()) << "decoded " << Scalar(prometheus_port_, "pointcull_frames_decoded_total")
                               << " of " << traffic_.sent << ", corrupt "
                               << Scalar(prometheus_port_, "pointcull_frames_rejected_total{code=\"corrupt\"}")
                               << ", sessions ended " << Scalar(prometheus_port_, "sum(pointcull_sessions_ended_total)")
                               << "; " << ReadFile(dir_ + "/prometheus.log");
  const int p = prometheus_port_;
  const auto sent = static_cast<double>(traffic_.sent);
  EXPECT_EQ(traffic_.answered, traffic_.sent);
  EXPECT_EQ(Scalar(p, "pointcull_frames_received_total{codec=\"voxel\"}"), sent);
  EXPECT_EQ(Scalar(p, "pointcull_frames_received_total{codec=\"raw\"}"), 1);
  EXPECT_EQ(Scalar(p, "pointcull_payload_bytes_total"), static_cast<double>(traffic_.payload_bytes));
  EXPECT_EQ(Scalar(p, "pointcull_client_culled_frames_total"), static_cast<double>(traffic_.culled_reported));
  EXPECT_EQ(Scalar(p, "pointcull_client_sent_raw_bytes_total"), static_cast<double>(traffic_.raw_bytes_sent));
  for (const char* stage : {"decode", "segment", "normals", "describe", "classify", "track"}) {
    EXPECT_EQ(Scalar(p, std::string("pointcull_stage_seconds_count{stage=\"") + stage + "\"}"), sent) << stage;
  }
  EXPECT_EQ(Scalar(p, "pointcull_queue_wait_seconds_count"), sent + 1);
  EXPECT_EQ(Scalar(p, "pointcull_session_threshold_nats_count"), sent);
  EXPECT_EQ(Scalar(p, "pointcull_sessions_started_total{resumed=\"false\"}"), 2);
  EXPECT_EQ(Scalar(p, "pointcull_sessions_active"), 0);
  EXPECT_EQ(Scalar(p, "pointcull_frames_in_flight"), 0);
  EXPECT_EQ(Scalar(p, "pointcull_model_info{model_id=\"default-sim6\"}"), 1);
  // Both ended OK: the raw stream half-closed, and so did the SDK's Stop() (nothing was left
  // unanswered); the SIGHUP after them reloaded the model once.
  EXPECT_EQ(Scalar(p, "pointcull_sessions_ended_total{code=\"OK\"}"), 2);
  EXPECT_EQ(Scalar(p, "pointcull_sessions_ended_total{code=\"CANCELLED\"}"), 0);
  EXPECT_EQ(Scalar(p, "pointcull_sessions_ended_total{code=\"UNAUTHENTICATED\"}"), 0);
  EXPECT_EQ(Scalar(p, "pointcull_model_reloads_total{result=\"ok\"}"), 1);
  EXPECT_EQ(Scalar(p, "pointcull_model_reloads_total{result=\"failed\"}"), 0);
  EXPECT_GT(Scalar(p, "sum(pointcull_objects_classified_total)"), 0);
  EXPECT_GT(Scalar(p, "sum(pointcull_label_votes_total)"), 0);
  // The robot's report: every SDK frame carried its capture time (the corrupt raw one none) and
  // its entropy; one session of this SDK, one without a version.
  EXPECT_EQ(Scalar(p, "pointcull_capture_to_result_seconds_count"), sent);
  EXPECT_GT(Scalar(p, "pointcull_capture_to_result_seconds_sum"), 0);
  EXPECT_EQ(Scalar(p, "pointcull_capture_time_skewed_total"), 0);
  EXPECT_EQ(Scalar(p, "pointcull_frame_scene_entropy_nats_count"), sent);
  EXPECT_EQ(Scalar(p, "pointcull_frames_forced_total"), static_cast<double>(traffic_.forced));
  EXPECT_EQ(Scalar(p, "pointcull_sdk_sessions_total{sdk_version=\"" + std::to_string(POINTCULL_VERSION_MAJOR) + "." +
                                std::to_string(POINTCULL_VERSION_MINOR) + "\"}"), 1);
  EXPECT_EQ(Scalar(p, "pointcull_sdk_sessions_total{sdk_version=\"unknown\"}"), 1);
}

// The dashboard's queries, with Grafana's $__rate_interval covering the traffic.
std::vector<std::string> DashboardQueries(double window_seconds) {
  const std::string text = ReadFile(std::string(POINTCULL_SOURCE_DIR) + "/deploy/grafana/dashboards/pointcull.json");
  const std::optional<Value> dashboard = ParseJson(text);
  if (!dashboard) return {};
  std::vector<std::string> exprs;
  CollectExprs(*dashboard, exprs);
  const std::string window = std::to_string(static_cast<int>(std::ceil(window_seconds))) + "s";
  for (std::string& e : exprs) e = ReplaceAll(e, "$__rate_interval", window);
  return exprs;
}

TEST_F(PrometheusTest, EveryDashboardQueryParsesAndReturnsData) {
  ASSERT_TRUE(WaitForScrape());
  std::this_thread::sleep_for(std::chrono::seconds(2));  // a scrape or two after the last change
  const std::vector<std::string> exprs = DashboardQueries(Now() - traffic_.started + 5);
  ASSERT_GE(exprs.size(), 12U) << "the dashboard JSON did not parse or lost its panels";
  for (const std::string& e : exprs) {
    std::string error;
    const auto data = Query(prometheus_port_, e, error);
    ASSERT_TRUE(data.has_value()) << e << "\n" << error;
    EXPECT_GT(data->Field("result").items.size(), 0U) << "no data for: " << e;
  }
  // Names the dashboard uses must be ones the server exports (a renamed metric would return
  // nothing above; this catches a typo in a label matcher, which returns nothing too).
  EXPECT_GT(Scalar(prometheus_port_, "count({__name__=~\"pointcull_.*\"})"), 20);
}

// scripts/dashboard-snapshot.sh: the key panels as lines, from the dashboard's own queries.
TEST_F(PrometheusTest, RendersTheKeyPanelsWhenAsked) {
  const char* png = std::getenv("POINTCULL_DASHBOARD_PNG");
  if (png == nullptr) GTEST_SKIP() << "set POINTCULL_DASHBOARD_PNG to render the panels";
  ASSERT_TRUE(WaitForScrape());
  const double end = Now(), start = traffic_.started;
  const std::vector<std::pair<std::string, std::string>> panels = {
      {"raw bytes/s produced", "sum(rate(pointcull_client_culled_raw_bytes_total[10s])) + sum(rate(pointcull_client_sent_raw_bytes_total[10s]))"},
      {"bytes/s on the wire", "sum(rate(pointcull_payload_bytes_total[10s]))"},
      {"frames/s received", "sum(rate(pointcull_frames_received_total[10s]))"},
      {"frames/s culled on robots", "sum(rate(pointcull_client_culled_frames_total[10s]))"},
      {"p99 segment latency, s", "histogram_quantile(0.99, sum by (le) (rate(pointcull_stage_seconds_bucket{stage=\"segment\"}[10s])))"},
      {"active sessions", "sum(pointcull_sessions_active)"},
      {"label mismatch rate", "sum(rate(pointcull_label_votes_total{vote=\"mismatch\"}[10s])) / sum(rate(pointcull_label_votes_total[10s]))"},
      {"median session threshold, nats", "histogram_quantile(0.5, sum by (le) (rate(pointcull_session_threshold_nats_bucket[10s])))"}};
  std::ofstream gp(dir_ + "/panels.gp");
  gp << "set terminal png size 1000,900 font ',9' noenhanced\nset output '" << png << "'\n"
     << "set multiplot layout 4,2 title 'PointCull dashboard panels (Prometheus query_range, one robot)'\n"
     << "set xlabel 'seconds'\nset grid\nunset key\n";
  for (std::size_t i = 0; i < panels.size(); ++i) {
    const std::string path = "/api/v1/query_range?query=" + UrlEncode(panels[i].second) + "&start=" +
                             std::to_string(start) + "&end=" + std::to_string(end) + "&step=1";
    const HttpResponse r = HttpGet(prometheus_port_, path);
    const std::optional<Value> reply = ParseJson(r.body);
    ASSERT_TRUE(reply.has_value()) << r.body.substr(0, 200);
    const std::string data = dir_ + "/panel" + std::to_string(i) + ".dat";
    std::ofstream out(data);
    for (const Value& series : reply->Field("data").Field("result").items) {
      for (const Value& point : series.Field("values").items) {
        if (point.items.size() != 2) continue;
        out << point.items[0].number - start << ' ' << point.items[1].text << '\n';
      }
    }
    gp << "set title '" << panels[i].first << "'\nplot '" << data << "' using 1:2 with lines lw 2\n";
  }
  gp << "unset multiplot\n";
  gp.close();
  EXPECT_EQ(std::system(("gnuplot '" + dir_ + "/panels.gp'").c_str()), 0);
  EXPECT_TRUE(std::filesystem::exists(png));
}

}  // namespace
}  // namespace pointcull::testing
