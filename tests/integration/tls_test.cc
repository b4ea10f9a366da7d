// TLS and mutual TLS on the gRPC port, with certificates the test makes with openssl: a plaintext
// client is refused, a client trusting another CA is refused, a client of the right CA gets in;
// with mutual TLS a robot without a certificate, or with one another CA signed, is refused.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "pointcull/session.h"
#include "support/child_process.h"
#include "support/test_server.h"
#include "health/health_check.h"

namespace pointcull::testing {
namespace {

class TlsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = TempPath("pointcull-tls");
    std::filesystem::create_directories(dir_);
    const std::string d = dir_;
    const std::string ec = " -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
    std::ofstream(d + "/san.ext") << "subjectAltName=DNS:localhost,IP:127.0.0.1\n";
    const std::string script =
        "set -e; cd '" + d + "'; "
        "openssl req -x509" + ec + " -keyout ca.key -out ca.pem -days 2 -subj /CN=PointCull-Test-CA; "
        "openssl req -x509" + ec + " -keyout other-ca.key -out other-ca.pem -days 2 -subj /CN=Other-CA; "
        "openssl req" + ec + " -keyout server.key -out server.csr -subj /CN=localhost; "
        "openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out server.pem -days 2 "
        "-extfile san.ext; "
        "openssl req" + ec + " -keyout robot.key -out robot.csr -subj /CN=robot-7; "
        "openssl x509 -req -in robot.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out robot.pem -days 2; "
        "openssl req" + ec + " -keyout stranger.key -out stranger.csr -subj /CN=stranger; "
        "openssl x509 -req -in stranger.csr -CA other-ca.pem -CAkey other-ca.key -CAcreateserial "
        "-out stranger.pem -days 2";
    ASSERT_EQ(std::system(("bash -c \"" + script + "\" >/dev/null 2>&1").c_str()), 0) << "openssl failed";
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  static std::string Pem(const std::string& name) { return ReadFile(dir_ + "/" + name); }

  static service::ServerConfig Config(bool mutual) {
    service::ServerConfig c = TestServer::DefaultConfig();
    c.tls_cert_file = dir_ + "/server.pem";
    c.tls_key_file = dir_ + "/server.key";
    if (mutual) c.tls_client_ca_file = dir_ + "/ca.pem";
    return c;
  }

  // Whether a SessionStart over `credentials` is accepted.
  static bool Accepted(const std::string& address, std::shared_ptr<grpc::ChannelCredentials> credentials) {
    auto channel = grpc::CreateChannel(address, credentials);
    if (!channel->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(2))) return false;
    auto stub = v1::ClassifierService::NewStub(channel);
    TestStream stream(*stub);
    const bool ok = stream.Start("robot-7");
    stream.Finish();
    return ok;
  }
  static std::shared_ptr<grpc::ChannelCredentials> Tls(const std::string& root, const std::string& cert = "",
                                                       const std::string& key = "") {
    grpc::SslCredentialsOptions o;
    o.pem_root_certs = Pem(root);
    if (!cert.empty()) {
      o.pem_cert_chain = Pem(cert);
      o.pem_private_key = Pem(key);
    }
    return grpc::SslCredentials(o);
  }

  static inline std::string dir_;
};

TEST_F(TlsTest, PlaintextAndTheWrongCaAreRefusedTheRightCaGetsIn) {
  TestServer server(Config(false));
  EXPECT_FALSE(Accepted(server.address(), grpc::InsecureChannelCredentials())) << "plaintext client";
  EXPECT_FALSE(Accepted(server.address(), Tls("other-ca.pem"))) << "client trusting another CA";
  EXPECT_TRUE(Accepted(server.address(), Tls("ca.pem")));
}

TEST_F(TlsTest, MutualTlsRequiresARobotCertificateFromTheConfiguredCa) {
  TestServer server(Config(true));
  EXPECT_FALSE(Accepted(server.address(), Tls("ca.pem"))) << "robot without a certificate";
  EXPECT_FALSE(Accepted(server.address(), Tls("ca.pem", "stranger.pem", "stranger.key"))) << "another CA's robot";
  EXPECT_TRUE(Accepted(server.address(), Tls("ca.pem", "robot.pem", "robot.key")));

  // The SDK's own TLS settings reach the same server.
  SessionOptions o;
  o.target = server.address();
  o.robot_id = "robot-7";
  o.use_tls = true;
  o.root_certs_pem = Pem("ca.pem");
  o.client_cert_pem = Pem("robot.pem");
  o.client_key_pem = Pem("robot.key");
  auto session = Session::Start(o);
  ASSERT_TRUE(session.ok()) << session.status().ToString();
  bool connected = false;
  for (int i = 0; i < 100 && !connected; ++i) {
    connected = (*session)->counters().connected;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_TRUE(connected);
  EXPECT_FALSE((*session)->session_id().empty());
  (*session)->Stop();
}

TEST_F(TlsTest, TheHealthProbeSpeaksTlsWhenTold) {
  TestServer server(Config(true));
  EXPECT_EQ(health::CheckHealth(server.address(), ""), health::Serving::kUnreachable) << "plaintext probe";
  EXPECT_EQ(health::CheckHealth(server.address(), "", health::ProbeTls{Pem("ca.pem"), Pem("robot.pem"), Pem("robot.key")}),
            health::Serving::kServing);
}

TEST_F(TlsTest, ACertificateWithoutItsKeyIsRefusedAtStart) {
  service::ServerConfig c = TestServer::DefaultConfig();
  c.tls_cert_file = dir_ + "/server.pem";
  auto server = service::GrpcServer::Start(c);
  ASSERT_FALSE(server.ok());
  EXPECT_NE(std::string(server.status().message()).find("go together"), std::string::npos) << server.status().message();
  c.tls_key_file = dir_ + "/no-such.key";
  server = service::GrpcServer::Start(c);
  ASSERT_FALSE(server.ok());
  EXPECT_NE(std::string(server.status().message()).find("cannot read TLS key"), std::string::npos);
}

}  // namespace
}  // namespace pointcull::testing
