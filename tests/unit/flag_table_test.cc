#include "flags/flag_table.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace pointcull::flags {
namespace {

EnvLookup FakeEnv(std::map<std::string, std::string> vars) {
  return [vars = std::move(vars)](const char* name) -> const char* {
    auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  };
}

enum class Colour { kRed, kGreen, kBlue };

// One flag of every kind, with defaults, as a program would declare them.
struct Targets {
  std::string out = "out-dir";
  bool strict = false;
  int frames = 31;
  std::uint32_t points = 100;
  std::uint64_t seed = 1;
  double fps = 10;
  float link = 0.03F;
  Colour colour = Colour::kRed;
  std::vector<int> sessions = {1, 2, 4};
  std::vector<Colour> palette = {Colour::kGreen};
  std::vector<std::string> files;
};

class FlagTableTest : public ::testing::Test {
 protected:
  FlagTableTest() : table_("tool", "usage: tool [flag ...]\nDoes things.\n") {
    table_.String("out", &t_.out, "output directory").Env("TOOL_OUT");
    table_.Switch("strict", &t_.strict, "fail on any error").Env("TOOL_STRICT");
    table_.Int("frames", &t_.frames, 1, 1000, "frames a lap").Env("TOOL_FRAMES");
    table_.Int("points", &t_.points, 1u, 5000u, "most points");
    table_.Int("seed", &t_.seed, std::uint64_t{0}, UINT64_MAX, "noise seed");
    table_.Real("fps", &t_.fps, 0.5, 100, "frames per second").Env("TOOL_FPS");
    table_.Real("link", &t_.link, 0.001, 1, "link distance, metres");
    table_.Enum("colour", &t_.colour, {{"red", Colour::kRed}, {"green", Colour::kGreen}, {"blue", Colour::kBlue}},
                "a colour");
    table_.IntList("sessions", &t_.sessions, 1, 64, "sessions per step");
    table_.EnumList("palette", &t_.palette, {{"red", Colour::kRed}, {"green", Colour::kGreen}, {"blue", Colour::kBlue}},
                    "colours");
    table_.Repeated("file", &t_.files, "an input file");
  }

  Status Parse(const std::vector<std::string>& args, std::map<std::string, std::string> env = {}) {
    return table_.Parse(args, FakeEnv(std::move(env)));
  }

  // The message of a parse that must fail; it must name `flag`.
  std::string Error(const std::vector<std::string>& args, const std::string& flag,
                    std::map<std::string, std::string> env = {}) {
    const Status s = Parse(args, std::move(env));
    EXPECT_FALSE(s.ok()) << (args.empty() ? "(no arguments)" : args.front());
    EXPECT_EQ(s.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(s.message().find(flag), std::string::npos) << s.message();
    return s.message();
  }

  Targets t_;
  FlagTable table_;
};

TEST_F(FlagTableTest, DefaultsStayWithoutFlagsOrEnvironment) {
  ASSERT_TRUE(Parse({}).ok());
  EXPECT_EQ(t_.out, "out-dir");
  EXPECT_EQ(t_.frames, 31);
  EXPECT_EQ(t_.sessions, (std::vector<int>{1, 2, 4}));
  EXPECT_FALSE(table_.help_requested());
}

TEST_F(FlagTableTest, EveryValueTypeInBothSyntaxes) {
  const Status s = Parse({"--out=/tmp/x", "--strict", "--frames", "12", "--points=5000", "--seed",
                          "18446744073709551615", "--fps=2.5", "--link", "1e-2", "--colour", "BLUE",
                          "--sessions=1,8,64", "--palette", "red,blue", "--file", "a.pcd", "--file=b.pcd"});
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(t_.out, "/tmp/x");
  EXPECT_TRUE(t_.strict);
  EXPECT_EQ(t_.frames, 12);
  EXPECT_EQ(t_.points, 5000U);
  EXPECT_EQ(t_.seed, UINT64_MAX);
  EXPECT_DOUBLE_EQ(t_.fps, 2.5);
  EXPECT_FLOAT_EQ(t_.link, 0.01F);
  EXPECT_EQ(t_.colour, Colour::kBlue);  // names match regardless of case
  EXPECT_EQ(t_.sessions, (std::vector<int>{1, 8, 64}));
  EXPECT_EQ(t_.palette, (std::vector<Colour>{Colour::kRed, Colour::kBlue}));
  EXPECT_EQ(t_.files, (std::vector<std::string>{"a.pcd", "b.pcd"}));
}

TEST_F(FlagTableTest, LastValueWinsAndEmptyTextIsAValue) {
  ASSERT_TRUE(Parse({"--frames=3", "--frames", "4", "--out="}).ok());
  EXPECT_EQ(t_.frames, 4);
  EXPECT_EQ(t_.out, "");
}

TEST_F(FlagTableTest, SwitchTakesAnInlineBooleanButNeverTheNextArgument) {
  ASSERT_TRUE(Parse({"--strict=false"}).ok());
  EXPECT_FALSE(t_.strict);
  ASSERT_TRUE(Parse({"--strict=yes"}).ok());
  EXPECT_TRUE(t_.strict);
  // "false" after a bare switch is a positional argument, not the switch's value.
  Error({"--strict", "false"}, "'false'");
  Error({"--strict=maybe"}, "--strict");
}

TEST_F(FlagTableTest, EnvironmentFillsInAndTheFlagWins) {
  ASSERT_TRUE(Parse({"--frames=7"}, {{"TOOL_FRAMES", "9"}, {"TOOL_FPS", "4"}, {"TOOL_OUT", ""}, {"TOOL_STRICT", "1"}})
                  .ok());
  EXPECT_EQ(t_.frames, 7);
  EXPECT_DOUBLE_EQ(t_.fps, 4);
  EXPECT_EQ(t_.out, "");  // set but empty is set
  EXPECT_TRUE(t_.strict);
}

TEST_F(FlagTableTest, BadEnvironmentValueNamesTheVariableAndTheFlag) {
  const std::string m = Error({}, "TOOL_FPS", {{"TOOL_FPS", "fast"}});
  EXPECT_NE(m.find("--fps"), std::string::npos) << m;
  EXPECT_NE(m.find("'fast'"), std::string::npos) << m;
  // The flag overrides a bad variable, which is then never read.
  EXPECT_TRUE(Parse({"--fps=3"}, {{"TOOL_FPS", "fast"}}).ok());
}

TEST_F(FlagTableTest, UnknownFlag) { EXPECT_NE(Error({"--frame=3"}, "--frame").find("unknown flag"), std::string::npos); }

TEST_F(FlagTableTest, PositionalArgument) {
  EXPECT_NE(Error({"frames"}, "'frames'").find("unexpected argument"), std::string::npos);
}

TEST_F(FlagTableTest, MissingValue) {
  std::string m = Error({"--frames"}, "--frames");
  EXPECT_NE(m.find("needs a value"), std::string::npos) << m;
  EXPECT_NE(m.find("[1, 1000]"), std::string::npos) << m;
  // The next flag is not taken as the value.
  m = Error({"--out", "--frames=3"}, "--out");
  EXPECT_NE(m.find("needs a value"), std::string::npos) << m;
}

TEST_F(FlagTableTest, MalformedNumbers) {
  for (const char* bad : {"abc", "", "+3", " 3", "0x10"}) {
    const std::string m = Error({std::string("--frames=") + bad}, "--frames");
    EXPECT_NE(m.find(internal::Cat({"'", bad, "'"})), std::string::npos) << m;
    EXPECT_NE(m.find("expected a whole number in [1, 1000]"), std::string::npos) << m;
  }
  EXPECT_NE(Error({"--frames=2.5"}, "--frames").find("is not a whole number"), std::string::npos);
  EXPECT_NE(Error({"--frames=1e2"}, "--frames").find("is not in plain decimal digits"), std::string::npos);
  EXPECT_NE(Error({"--fps=fast"}, "--fps").find("is not a number"), std::string::npos);
  EXPECT_EQ(t_.frames, 31);  // nothing was stored
}

TEST_F(FlagTableTest, TrailingJunk) {
  std::string m = Error({"--frames", "12abc"}, "--frames");
  EXPECT_NE(m.find("'12abc' has trailing characters 'abc'"), std::string::npos) << m;
  m = Error({"--fps=2.5x"}, "--fps");
  EXPECT_NE(m.find("trailing characters 'x'"), std::string::npos) << m;
  m = Error({"--sessions=1,2x"}, "--sessions");
  EXPECT_NE(m.find("'2x'"), std::string::npos) << m;
}

TEST_F(FlagTableTest, NanAndInfinity) {
  for (const char* bad : {"nan", "NaN", "inf", "-inf", "infinity"}) {
    const std::string m = Error({std::string("--fps=") + bad}, "--fps");
    EXPECT_NE(m.find("is not finite"), std::string::npos) << m;
  }
}

TEST_F(FlagTableTest, OutOfRange) {
  std::string m = Error({"--frames=0"}, "--frames");
  EXPECT_NE(m.find("'0' is out of range; expected a whole number in [1, 1000]"), std::string::npos) << m;
  Error({"--frames=1001"}, "--frames");
  Error({"--frames=99999999999999999999"}, "--frames");
  m = Error({"--points=-4"}, "--points");
  EXPECT_NE(m.find("is out of range"), std::string::npos) << m;
  Error({"--seed=18446744073709551616"}, "--seed");
  Error({"--fps=0.25"}, "--fps");
  Error({"--fps=1e999"}, "--fps");
  Error({"--link=0"}, "--link");
  m = Error({"--sessions=1,65"}, "--sessions");
  EXPECT_NE(m.find("'65' that is out of range"), std::string::npos) << m;
  EXPECT_EQ(t_.sessions, (std::vector<int>{1, 2, 4}));  // a list changes only when all of it is good
}

TEST_F(FlagTableTest, BadNamesAndLists) {
  std::string m = Error({"--colour=purple"}, "--colour");
  EXPECT_NE(m.find("expected one of red, green, blue"), std::string::npos) << m;
  Error({"--palette=red,purple"}, "--palette");
  Error({"--palette="}, "--palette");
  Error({"--sessions=1,,2"}, "--sessions");
}

TEST_F(FlagTableTest, RequiredFlag) {
  std::string required;
  table_.String("target", &required, "server address").Required();
  std::string m = Error({}, "--target");
  EXPECT_NE(m.find("is required"), std::string::npos) << m;
  ASSERT_TRUE(Parse({"--target=host:1"}).ok());
  EXPECT_EQ(required, "host:1");
}

TEST_F(FlagTableTest, HelpStopsParsing) {
  ASSERT_TRUE(Parse({"--frames=5", "--help", "--frames=junk"}).ok());
  EXPECT_TRUE(table_.help_requested());
  ASSERT_TRUE(Parse({"-h"}).ok());
  EXPECT_TRUE(table_.help_requested());
  ASSERT_TRUE(Parse({}).ok());
  EXPECT_FALSE(table_.help_requested());
}

TEST_F(FlagTableTest, UsageListsEveryFlagWithItsDefaultRangeAndVariable) {
  const std::string usage = table_.Usage();
  EXPECT_EQ(usage.rfind("usage: tool [flag ...]\nDoes things.\n", 0), 0U) << usage;
  for (const char* flag : {"--out TEXT", "--strict", "--frames N", "--points N", "--seed N", "--fps X", "--link X",
                           "--colour NAME", "--sessions N,N,...", "--palette NAME,...", "--file TEXT", "--help"}) {
    EXPECT_NE(usage.find(flag), std::string::npos) << flag << "\n" << usage;
  }
  for (const char* detail : {"(env TOOL_FRAMES)", "frames a lap", "N: a whole number in [1, 1000]; default: 31",
                             "X: a number in [0.5, 100]; default: 10", "default: 0.03",
                             "N: a whole number; default: 1", "N: a whole number in [1, 5000]; default: 100", "one of red, green, blue; default: red",
                             "default: 1,2,4", "default: green", "default: out-dir", "may be given more than once"}) {
    EXPECT_NE(usage.find(detail), std::string::npos) << detail << "\n" << usage;
  }
}

}  // namespace
}  // namespace pointcull::flags
