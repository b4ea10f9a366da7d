// pointcull-server as a real process: --help, bad flags, health over gRPC, graceful SIGTERM.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "pointcull/version.h"
#include "support/child_process.h"
#include "support/http_client.h"
#include "support/test_server.h"
#include "health/health_check.h"

namespace pointcull::testing {
namespace {

// pointcull-server with `args`.
class ServerProcess : public ChildProcess {
 public:
  explicit ServerProcess(std::vector<std::string> args) : ChildProcess(POINTCULL_SERVER_BINARY, std::move(args)) {}
};

int HealthStatus(const std::string& address, const std::string& service) {
  return static_cast<int>(health::CheckHealth(address, service));
}

TEST(ServerProcessTest, HelpExitsZero) {
  ServerProcess p({"--help"});
  EXPECT_EQ(p.WaitExit(std::chrono::seconds(10)), 0);
}

TEST(ServerProcessTest, VersionPrintsTheReleaseAndExitsZero) {
  FILE* out = popen(POINTCULL_SERVER_BINARY " --version", "r");
  ASSERT_NE(out, nullptr);
  char line[128] = {};
  ASSERT_NE(std::fgets(line, sizeof line, out), nullptr);
  EXPECT_EQ(pclose(out), 0);
  EXPECT_EQ(std::string(line), std::string("pointcull-server ") + POINTCULL_VERSION_STRING + "\n");
}

TEST(ServerProcessTest, UnknownFlagExitsTwo) {
  ServerProcess p({"--no-such-flag=1"});
  EXPECT_EQ(p.WaitExit(std::chrono::seconds(10)), 2);
}

TEST(ServerProcessTest, AModelItCannotUseStopsTheServerAtStart) {
  const std::string bad = TempPath("pointcull-bad-model");
  std::ofstream(bad) << "pointcull-model 1\nmodel_id x\ndescriptor some-other-descriptor\nlibsvm\n";
  ServerProcess p({"--listen=127.0.0.1:0", "--metrics-listen=", "--model=" + bad});
  EXPECT_EQ(p.WaitExit(std::chrono::seconds(10)), 1);
  std::filesystem::remove(bad);
}

TEST(ServerProcessTest, ServesHealthAndStreamsThenStopsGracefullyOnSigterm) {
  const std::string port_file = TempPath("pointcull-port");
  ServerProcess p({"--listen=127.0.0.1:0", "--metrics-listen=", "--port-file=" + port_file,
                   "--shutdown-grace=2"});
  const int port = WaitForPortFile(port_file);
  ASSERT_GT(port, 0) << "server did not write its port";
  const std::string address = "127.0.0.1:" + std::to_string(port);
  EXPECT_EQ(HealthStatus(address, ""), 1);
  EXPECT_EQ(HealthStatus(address, "pointcull.v1.ClassifierService"), 1);

  auto stub = v1::ClassifierService::NewStub(
      grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
  {
    TestStream stream(*stub);
    ASSERT_TRUE(stream.Start("robot-process"));
    EXPECT_TRUE(stream.Finish().ok());
  }
  p.Signal(SIGTERM);
  EXPECT_EQ(p.WaitExit(std::chrono::seconds(15)), 0);
  EXPECT_EQ(HealthStatus(address, ""), -1) << "nothing answers after the stop";
  std::filesystem::remove(port_file);
}

TEST(ServerProcessTest, HealthProbeToolAgreesWithTheServer) {
  const std::string port_file = TempPath("pointcull-port");
  ServerProcess p({"--listen=127.0.0.1:0", "--metrics-listen=", "--port-file=" + port_file});
  const int port = WaitForPortFile(port_file);
  ASSERT_GT(port, 0);
  const std::string probe = std::string(POINTCULL_HEALTH_BINARY) + " --target 127.0.0.1:" +
                            std::to_string(port) + " >/dev/null";
  EXPECT_EQ(std::system(probe.c_str()), 0);
  p.Signal(SIGTERM);
  EXPECT_EQ(p.WaitExit(std::chrono::seconds(15)), 0);
  EXPECT_NE(std::system(probe.c_str()), 0);
  std::filesystem::remove(port_file);
}

// --metrics-listen ...:0 is usable: the port the system chose is the port file's second line.
TEST(ServerProcessTest, AMetricsPortChosenByTheSystemIsInThePortFile) {
  const std::string port_file = TempPath("pointcull-port");
  ServerProcess p({"--listen=127.0.0.1:0", "--metrics-listen=127.0.0.1:0", "--port-file=" + port_file});
  const int port = WaitForPortFile(port_file);
  ASSERT_GT(port, 0);
  std::ifstream in(port_file);
  int grpc_port = 0, metrics_port = 0;
  std::string word;
  in >> grpc_port >> word >> metrics_port;
  EXPECT_EQ(grpc_port, port);
  ASSERT_EQ(word, "metrics");
  ASSERT_GT(metrics_port, 0);
  EXPECT_NE(metrics_port, grpc_port);
  const HttpResponse scrape = HttpGet(metrics_port, "/metrics");
  EXPECT_EQ(scrape.status, 200);
  EXPECT_NE(scrape.body.find("pointcull_build_info"), std::string::npos);
  p.Signal(SIGTERM);
  EXPECT_EQ(p.WaitExit(std::chrono::seconds(15)), 0);
  std::filesystem::remove(port_file);
}

TEST(ServerProcessTest, SigtermWithAnOpenStreamEndsWithinTheGrace) {
  const std::string port_file = TempPath("pointcull-port");
  ServerProcess p({"--listen=127.0.0.1:0", "--metrics-listen=", "--port-file=" + port_file,
                   "--shutdown-grace=1"});
  const int port = WaitForPortFile(port_file);
  ASSERT_GT(port, 0);
  auto stub = v1::ClassifierService::NewStub(grpc::CreateChannel(
      "127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()));
  TestStream stream(*stub);
  ASSERT_TRUE(stream.Start("robot-lingering"));
  p.Signal(SIGTERM);
  EXPECT_EQ(p.WaitExit(std::chrono::seconds(15)), 0);
  // The stream the server had to cut is told so, not left hanging: it ends with a non-OK status.
  v1::StreamResponse response;
  int extra = 0;
  while (stream.Read(&response)) {
    EXPECT_TRUE(response.has_threshold_update()) << "only the start's threshold update was due";
    ASSERT_LT(++extra, 5);
  }
  EXPECT_FALSE(stream.Finish().ok());
  std::filesystem::remove(port_file);
}

}  // namespace
}  // namespace pointcull::testing
