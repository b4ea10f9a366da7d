#include "server_config.h"

#include <gtest/gtest.h>

#include <algorithm>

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

// What the server prints at start: every flag with the value this replica runs with, from the
// command line or the environment, and secrets only as "<redacted>".
TEST(ServerConfigTest, TheEffectiveConfigurationListsEveryFlagWithItsValueAndHidesSecrets) {
  const std::string key = "00112233445566778899aabbccddeeff";
  auto c = ParseServerConfig({"--max-points=1234", "--session-key=" + key, "--codecs=voxel,raw"},
                             FakeEnv({{"POINTCULL_REPLICA_ID", "replica-7"}}));
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  const std::vector<std::string> lines = EffectiveConfiguration(*c);
  auto has = [&](const std::string& line) { return std::find(lines.begin(), lines.end(), line) != lines.end(); };
  EXPECT_TRUE(has("max-points=1234"));
  EXPECT_TRUE(has("replica-id=replica-7"));
  EXPECT_TRUE(has("codecs=voxel,raw"));
  EXPECT_TRUE(has("session-key=<redacted>"));
  EXPECT_TRUE(has("auth-tokens-inline="));  // empty: nothing to hide, and says it is off
  for (const std::string& line : lines) EXPECT_EQ(line.find(key), std::string::npos) << line;
  // Every flag --help lists is there (--help itself is no setting).
  const std::string usage = ServerUsage();
  std::size_t flags_in_usage = 0;
  for (std::size_t at = usage.find("\n  --"); at != std::string::npos; at = usage.find("\n  --", at + 1)) {
    if (usage.compare(at, 8, "\n  --hel") != 0) ++flags_in_usage;
  }
  EXPECT_EQ(lines.size(), flags_in_usage);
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
