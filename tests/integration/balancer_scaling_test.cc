// Scaling without restarting the balancer: the shipped nginx config (deploy/nginx) finds the
// replicas by name through a resolver, as docker-compose's `--scale classifier=N` needs. Here the
// resolver is a real DNS server on loopback (Debian's dnsmasq) whose hosts file the test edits, and
// the replicas listen on the same port at 127.0.0.2, .3, .4 as compose's containers would on their
// own addresses. A replica is added while robots stream and new sessions reach it; one is removed
// (out of DNS, then drained) and its robots resume on the others; nginx is never restarted.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "pointcull/session.h"
#include "sim/synthetic_scene.h"
#include "support/child_process.h"
#include "support/nginx_balancer.h"
#include "support/test_server.h"

namespace pointcull::testing {
namespace {

using namespace std::chrono_literals;

constexpr const char* kDnsmasq = "/usr/sbin/dnsmasq";

class BalancerScalingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(std::filesystem::exists(kNginx)) << "scripts/install-deps.sh installs nginx";
    ASSERT_TRUE(std::filesystem::exists(kDnsmasq)) << kDnsmasq << " is missing: scripts/install-deps.sh installs dnsmasq-base";
    dir_ = TempPath("pointcull-balancer-scaling");
    std::filesystem::create_directories(dir_);
    replica_port_ = FreeLoopbackPort();
    dns_port_ = FreeLoopbackPort();
    balancer_port_ = FreeLoopbackPort();
  }
  void TearDown() override {
    for (auto* p : {&nginx_, &dns_}) {
      if (*p) (*p)->Signal(SIGTERM), (*p)->WaitExit(5s);
    }
    for (auto& [id, r] : replicas_) r->Signal(SIGKILL), r->WaitExit(5s);
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  // Replica `n` on 127.0.0.(n + 1), on the port every replica shares.
  void StartReplica(int n) {
    const std::string address = "127.0.0." + std::to_string(n + 1);
    replicas_[n] = std::make_unique<ChildProcess>(
        POINTCULL_SERVER_BINARY,
        std::vector<std::string>{"--listen=" + address + ":" + std::to_string(replica_port_), "--metrics-listen=",
                                 "--replica-id=replica-" + std::to_string(n), "--workers=1", "--shutdown-grace=5"},
        dir_ + "/replica" + std::to_string(n) + ".log");
    ASSERT_TRUE(WaitForTcp(replica_port_, 10s, address)) << ReadFile(dir_ + "/replica" + std::to_string(n) + ".log");
  }
  // The name `classifier` resolves to these replicas' addresses; dnsmasq re-reads it on SIGHUP.
  void PublishReplicas(const std::set<int>& replicas) {
    std::ofstream hosts(dir_ + "/hosts");
    for (int n : replicas) hosts << "127.0.0." << n + 1 << " classifier\n";
    hosts.close();
    if (dns_) dns_->Signal(SIGHUP);
  }
  void StartDnsAndBalancer() {
    std::vector<std::string> args = {"--keep-in-foreground", "--conf-file=/dev/null", "--no-resolv", "--no-hosts",
                                     "--addn-hosts=" + dir_ + "/hosts", "--listen-address=127.0.0.1",
                                     "--bind-interfaces", "--port=" + std::to_string(dns_port_), "--local-ttl=1",
                                     "--pid-file=" + dir_ + "/dnsmasq.pid", "--log-facility=-"};
    // As root it would drop to `nobody`, who may not read the scratch directory's hosts file.
    if (getuid() == 0) args.push_back("--user=root");
    dns_ = std::make_unique<ChildProcess>(kDnsmasq, args, dir_ + "/dnsmasq.log");
    const std::string config = DeployBalancerConfig(
        {{"resolver", "resolver 127.0.0.1:" + std::to_string(dns_port_) + " valid=1s ipv6=off;\n"},
         {"listen", "    listen 127.0.0.1:" + std::to_string(balancer_port_) + " http2;\n"},
         {"upstream", "    set $pointcull_classifier classifier:" + std::to_string(replica_port_) + ";\n"}});
    nginx_ = std::make_unique<ChildProcess>(kNginx, WriteNginxConfig(dir_, config), dir_ + "/nginx.out");
    ASSERT_TRUE(WaitForTcp(balancer_port_, 10s)) << ReadFile(dir_ + "/nginx.log");
  }

  // A robot through the balancer, streaming small frames until the test ends.
  struct Robot {
    std::unique_ptr<Session> session;
    std::atomic<int> results{0}, lost{0};
  };
  std::unique_ptr<Robot> StartRobot(const std::string& name) {
    auto robot = std::make_unique<Robot>();
    SessionOptions options;
    options.target = "127.0.0.1:" + std::to_string(balancer_port_);
    options.robot_id = name;
    options.culler.policy.mode = CullMode::kSendAll;
    options.reconnect_initial_backoff = 50ms;
    options.reconnect_max_backoff = 500ms;
    options.max_resends = 3;
    auto session = Session::Start(options);
    EXPECT_TRUE(session.ok()) << session.status().ToString();
    if (!session.ok()) return robot;
    robot->session = std::move(session).value();
    Robot* r = robot.get();
    r->session->OnResult([r](const FrameResultInfo& info) { r->results += info.error.ok() ? 1 : 0; });
    r->session->OnFrameLost([r](std::uint64_t) { ++r->lost; });
    return robot;
  }
  // Every robot submits one frame, then waits for all answers.
  void StreamRound(std::vector<std::unique_ptr<Robot>>& robots) {
    static const PointCloud frame = [] {
      sim::SyntheticSceneOptions options;
      options.points_per_m2 = 2000;
      return sim::MakeSyntheticTabletop(5, options);
    }();
    for (auto& r : robots) (void)r->session->Submit(frame);
    for (auto& r : robots) EXPECT_TRUE(r->session->Flush(20s));
  }
  // Replica ids the robots' current streams are on.
  static std::map<std::string, int> Placement(std::vector<std::unique_ptr<Robot>>& robots) {
    std::map<std::string, int> out;
    for (auto& r : robots) ++out[r->session->replica_id()];
    return out;
  }

  std::string dir_;
  int replica_port_ = 0, dns_port_ = 0, balancer_port_ = 0;
  std::map<int, std::unique_ptr<ChildProcess>> replicas_;
  std::unique_ptr<ChildProcess> dns_, nginx_;
};

TEST_F(BalancerScalingTest, AReplicaAddedOrRemovedInDnsIsUsedWithoutRestartingNginx) {
  StartReplica(1);
  StartReplica(2);
  PublishReplicas({1, 2});
  StartDnsAndBalancer();
  const pid_t nginx_pid = nginx_->pid();

  std::vector<std::unique_ptr<Robot>> robots;
  for (int i = 0; i < 4; ++i) robots.push_back(StartRobot("robot-" + std::to_string(i)));
  StreamRound(robots);
  for (int i = 4; i < 30 && (Placement(robots)["replica-1"] == 0 || Placement(robots)["replica-2"] == 0); ++i) {
    robots.push_back(StartRobot("robot-" + std::to_string(i)));
    StreamRound(robots);
  }
  for (int round = 0; round < 2; ++round) StreamRound(robots);
  auto placement = Placement(robots);
  EXPECT_GT(placement["replica-1"], 0) << "both replicas behind the name take sessions";
  EXPECT_GT(placement["replica-2"], 0);

  // Scale up: a third replica joins the name; sessions started after the balancer's cache
  // (valid=1s) expires reach it.
  StartReplica(3);
  PublishReplicas({1, 2, 3});
  std::this_thread::sleep_for(2500ms);
  // nginx spreads new streams over the name's addresses from a varying start, not strictly in
  // turn: robots join until one lands on the new replica (with three addresses, 30 that all miss
  // it would be a 1-in-190,000 chance).
  std::vector<std::unique_ptr<Robot>> later;
  for (int i = 0; i < 30 && Placement(later)["replica-3"] == 0; ++i) {
    later.push_back(StartRobot("robot-later-" + std::to_string(i)));
    StreamRound(later);
  }
  EXPECT_GT(Placement(later)["replica-3"], 0) << "the added replica got no new session in " << later.size();
  for (int round = 0; round < 2; ++round) StreamRound(robots);

  // Scale down: replica 1 leaves the name, then drains; its robots resume on the others.
  PublishReplicas({2, 3});
  std::this_thread::sleep_for(2500ms);
  replicas_[1]->Signal(SIGTERM);
  EXPECT_EQ(replicas_[1]->WaitExit(20s), 0);
  replicas_.erase(1);
  for (int round = 0; round < 4; ++round) {
    StreamRound(robots);
    StreamRound(later);
  }
  for (auto* group : {&robots, &later}) {
    for (auto& r : *group) {
      EXPECT_NE(r->session->replica_id(), "replica-1");
      EXPECT_FALSE(r->session->replica_id().empty());
      EXPECT_EQ(r->lost, 0) << r->session->replica_id();
      const SessionCounters c = r->session->counters();
      EXPECT_EQ(c.acknowledged, c.captured) << "every frame answered with labels";
    }
  }
  EXPECT_EQ(nginx_->pid(), nginx_pid);
  EXPECT_TRUE(nginx_->running()) << "nginx was never restarted";
  for (auto* group : {&robots, &later}) {
    for (auto& r : *group) r->session->Stop();
  }
}

}  // namespace
}  // namespace pointcull::testing
