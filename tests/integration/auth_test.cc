// Per-robot bearer tokens and session ownership on a real server: tokens are checked on stream
// start (UNAUTHENTICATED without a known one, PERMISSION_DENIED when the token's robot is not the
// robot the session is opened for), and a session resumes only for the robot it was issued to.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "grpc/robot_auth.h"
#include "support/child_process.h"
#include "support/test_server.h"

namespace pointcull::testing {
namespace {

constexpr char kSessionKey[] = "00112233445566778899aabbccddeeff";

class AuthTest : public ::testing::Test {
 protected:
  void SetUp() override {
    tokens_ = TempPath("pointcull-tokens");
    std::ofstream(tokens_) << "# robot tokens\n"
                           << service::RobotAuthenticator::TokenFileLine("robot-a", "secret-of-a") << "\n"
                           << service::RobotAuthenticator::TokenFileLine("robot-b", "secret-of-b") << "  # second\n";
    service::ServerConfig c = TestServer::DefaultConfig();
    c.auth_tokens_file = tokens_;
    c.session_key = kSessionKey;
    server_ = std::make_unique<TestServer>(c);
    stub_ = server_->NewStub();
  }
  void TearDown() override { std::filesystem::remove(tokens_); }

  // Opens a stream with `token` and a SessionStart; returns the stream's status if it ended, OK
  // with `accepted` filled if it was accepted.
  grpc::Status Open(const std::string& token, const std::string& robot, const std::string& session_id,
                    v1::SessionAccepted* accepted = nullptr) {
    TestStream stream(*stub_, token);
    v1::StreamRequest start;
    start.mutable_start()->set_robot_id(robot);
    start.mutable_start()->set_session_id(session_id);
    start.mutable_start()->set_entropy_threshold(0.03);
    stream.Write(start);
    v1::StreamResponse response;
    if (stream.Read(&response) && response.has_accepted()) {
      if (accepted != nullptr) *accepted = response.accepted();
      stream.Finish();
      return grpc::Status::OK;
    }
    return stream.Finish();
  }

  std::string tokens_;
  std::unique_ptr<TestServer> server_;
  std::unique_ptr<v1::ClassifierService::Stub> stub_;
};

TEST_F(AuthTest, StreamsWithoutAKnownTokenAreUnauthenticated) {
  const grpc::Status none = Open("", "robot-a", "");
  EXPECT_EQ(none.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_NE(none.error_message().find("authorization: Bearer"), std::string::npos) << none.error_message();
  const grpc::Status wrong = Open("secret-of-c", "robot-a", "");
  EXPECT_EQ(wrong.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_NE(wrong.error_message().find("not one this server knows"), std::string::npos) << wrong.error_message();
}

TEST_F(AuthTest, ATokenOpensSessionsOnlyForItsOwnRobot) {
  v1::SessionAccepted accepted;
  ASSERT_TRUE(Open("secret-of-a", "robot-a", "", &accepted).ok());
  EXPECT_EQ(accepted.session_id().size(), 32U);
  const grpc::Status as_b = Open("secret-of-a", "robot-b", "");
  EXPECT_EQ(as_b.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_NE(as_b.error_message().find("belongs to robot 'robot-a'"), std::string::npos) << as_b.error_message();
}

TEST_F(AuthTest, ASessionResumesOnlyForTheRobotItWasIssuedTo) {
  v1::SessionAccepted first;
  ASSERT_TRUE(Open("secret-of-a", "robot-a", "", &first).ok());
  v1::SessionAccepted resumed;
  ASSERT_TRUE(Open("secret-of-a", "robot-a", first.session_id(), &resumed).ok());
  EXPECT_TRUE(resumed.resumed());
  EXPECT_EQ(resumed.session_id(), first.session_id());
  // Robot B, properly authenticated, tries robot A's id; and a guessed id of the right shape.
  const grpc::Status stolen = Open("secret-of-b", "robot-b", first.session_id());
  EXPECT_EQ(stolen.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_NE(stolen.error_message().find("not issued to robot 'robot-b'"), std::string::npos) << stolen.error_message();
  std::string guessed = first.session_id();
  guessed.back() = guessed.back() == '0' ? '1' : '0';
  EXPECT_EQ(Open("secret-of-a", "robot-a", guessed).error_code(), grpc::StatusCode::PERMISSION_DENIED);
}

TEST_F(AuthTest, AnotherReplicaWithTheSameKeyHonoursTheSessionAndOneWithAnotherKeyDoesNot) {
  v1::SessionAccepted first;
  ASSERT_TRUE(Open("secret-of-a", "robot-a", "", &first).ok());
  service::ServerConfig same = TestServer::DefaultConfig();
  same.auth_tokens_file = tokens_;
  same.session_key = kSessionKey;
  TestServer replica(same);
  auto replica_stub = replica.NewStub();
  stub_.swap(replica_stub);
  v1::SessionAccepted resumed;
  EXPECT_TRUE(Open("secret-of-a", "robot-a", first.session_id(), &resumed).ok());
  EXPECT_TRUE(resumed.resumed());

  service::ServerConfig other = same;
  other.session_key = "ffeeddccbbaa99887766554433221100";
  TestServer stranger(other);
  auto stranger_stub = stranger.NewStub();
  stub_.swap(stranger_stub);
  EXPECT_EQ(Open("secret-of-a", "robot-a", first.session_id()).error_code(), grpc::StatusCode::PERMISSION_DENIED);
  stub_ = server_->NewStub();
}

TEST(AuthConfigTest, TokensNeedASessionKeyAndAWellFormedFile) {
  auto no_key = service::RobotAuthenticator::Create("robot-a sha256:" + std::string(64, 'a') + "\n", "");
  ASSERT_FALSE(no_key.ok());
  EXPECT_NE(no_key.status().message().find("--session-key"), std::string::npos);
  auto bad_digest = service::RobotAuthenticator::Create("\nrobot-a md5:abc\n", kSessionKey);
  ASSERT_FALSE(bad_digest.ok());
  EXPECT_NE(bad_digest.status().message().find("line 2"), std::string::npos) << bad_digest.status().message();
  auto short_key = service::RobotAuthenticator::Create("", "abcd");
  EXPECT_FALSE(short_key.ok());
  auto off = service::RobotAuthenticator::Create("# nobody yet\n", "");
  ASSERT_TRUE(off.ok());
  EXPECT_FALSE(off->tokens_enabled());
  // Without tokens, session ids are still bound to the robot id that opened them.
  const std::string id = off->IssueSessionId("robot-a");
  EXPECT_TRUE(off->SessionBelongsTo(id, "robot-a"));
  EXPECT_FALSE(off->SessionBelongsTo(id, "robot-b"));
}

TEST(AuthConfigTest, TokensCanComeFromTheEnvironmentInline) {
  service::ServerConfig c = TestServer::DefaultConfig();
  c.auth_tokens_inline = service::RobotAuthenticator::TokenFileLine("robot-x", "tx") + ";" +
                         service::RobotAuthenticator::TokenFileLine("robot-y", "ty");
  c.session_key = kSessionKey;
  TestServer server(c);
  auto stub = server.NewStub();
  for (const auto& [robot, token] : {std::pair{"robot-x", "tx"}, std::pair{"robot-y", "ty"}}) {
    TestStream s(*stub, token);
    EXPECT_TRUE(s.Start(robot)) << robot;
    s.Finish();
  }
  TestStream none(*stub);
  EXPECT_FALSE(none.Start("robot-x"));
  EXPECT_EQ(none.Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED);
}

TEST(AuthConfigTest, TheServerRefusesToStartWithATokenFileButNoKey) {
  const std::string tokens = TempPath("pointcull-tokens-nokey");
  std::ofstream(tokens) << service::RobotAuthenticator::TokenFileLine("robot-a", "s") << "\n";
  service::ServerConfig c = TestServer::DefaultConfig();
  c.auth_tokens_file = tokens;
  auto server = service::GrpcServer::Start(c);
  ASSERT_FALSE(server.ok());
  EXPECT_NE(std::string(server.status().message()).find("--session-key"), std::string::npos);
  std::filesystem::remove(tokens);
}

}  // namespace
}  // namespace pointcull::testing
