#include "server_config.h"

#include <gtest/gtest.h>

#include <map>
#include <string>

namespace pointcull::service {
namespace {

EnvLookup FakeEnv(std::map<std::string, std::string> vars) {
  return [vars = std::move(vars)](const char* name) -> const char* {
    auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  };
}

TEST(ServerConfigTest, DefaultsWithoutFlagsOrEnvironment) {
  auto c = ParseServerConfig({}, FakeEnv({}));
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->listen_address, "0.0.0.0:50051");
  EXPECT_EQ(c->max_points_per_frame, 500000U);
  EXPECT_FALSE(c->show_help);
}

TEST(ServerConfigTest, FlagsInBothFormsAndEnvironmentWithFlagsWinning) {
  auto c = ParseServerConfig({"--listen=127.0.0.1:0", "--max-points", "1000"},
                             FakeEnv({{"POINTCULL_LISTEN", "1.2.3.4:5"},
                                      {"POINTCULL_MAX_IN_FLIGHT", "3"},
                                      {"POINTCULL_THRESHOLD_DELTA", "0.005"}}));
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->listen_address, "127.0.0.1:0");
  EXPECT_EQ(c->max_points_per_frame, 1000U);
  EXPECT_EQ(c->max_in_flight_frames, 3U);
  EXPECT_DOUBLE_EQ(c->threshold_delta, 0.005);
}

TEST(ServerConfigTest, ErrorsNameTheFlag) {
  auto unknown = ParseServerConfig({"--bogus=1"}, FakeEnv({}));
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("--bogus"), std::string::npos);

  auto malformed = ParseServerConfig({"--max-points=12x"}, FakeEnv({}));
  ASSERT_FALSE(malformed.ok());
  EXPECT_NE(malformed.status().message().find("--max-points"), std::string::npos);

  auto missing = ParseServerConfig({"--listen"}, FakeEnv({}));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("needs a value"), std::string::npos);

  auto bad_env = ParseServerConfig({}, FakeEnv({{"POINTCULL_MAX_POINTS", "-4"}}));
  ASSERT_FALSE(bad_env.ok());
  EXPECT_NE(bad_env.status().message().find("POINTCULL_MAX_POINTS"), std::string::npos);

  auto inconsistent = ParseServerConfig({"--threshold-initial=0.5", "--threshold-max=0.1"}, FakeEnv({}));
  EXPECT_FALSE(inconsistent.ok());
}

TEST(ServerConfigTest, CodecListIsParsedAndValidated) {
  auto c = ParseServerConfig({"--codecs=draco,raw"}, FakeEnv({}));
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->codecs, (std::vector<Codec>{Codec::kDraco, Codec::kRaw}));
  EXPECT_FALSE(ParseServerConfig({"--codecs=draco,zip"}, FakeEnv({})).ok());
  EXPECT_FALSE(ParseServerConfig({"--codecs="}, FakeEnv({})).ok());
}

TEST(ServerConfigTest, HelpListsEveryFlag) {
  auto c = ParseServerConfig({"--help"}, FakeEnv({}));
  ASSERT_TRUE(c.ok());
  EXPECT_TRUE(c->show_help);
  const std::string usage = ServerUsage();
  for (const char* flag : {"--listen", "--metrics-listen", "--model", "--max-message-bytes",
                           "--max-points", "--shutdown-grace", "--threshold-delta"}) {
    EXPECT_NE(usage.find(flag), std::string::npos) << flag;
  }
}

}  // namespace
}  // namespace pointcull::service
