// The helper processes that run Draco and PCL octree on network bytes (contained_decode.h): each
// misbehaviour a hostile stream can cause in a decoder is staged here by a decoder that does it on
// purpose, and each must cost only that frame and that helper.
#include <signal.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <set>
#include <string>
#include <thread>
#include <new>
#include <vector>

#include "decode/contained_decode.h"
#include "decode/decoder_launcher.h"
#include "decode/decode_sandbox.h"
#include "pointcull/codec.h"

namespace pointcull::sandbox {
namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kUnderAsan = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kUnderAsan = true;
#else
constexpr bool kUnderAsan = false;
#endif
#else
constexpr bool kUnderAsan = false;
#endif

#if defined(__SANITIZE_THREAD__)
constexpr bool kUnderTsan = true;
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
constexpr bool kUnderTsan = true;
#else
constexpr bool kUnderTsan = false;
#endif
#else
constexpr bool kUnderTsan = false;
#endif

Status EchoPoints(std::span<const std::uint8_t> body, std::uint32_t point_count, PointCloud& out) {
  out.points.resize(point_count);
  for (std::uint32_t i = 0; i < point_count; ++i) {
    out.points[i].x = static_cast<float>(i);
    out.points[i].r = body.empty() ? 0 : body[i % body.size()];
  }
  return Status();
}

Status Aborts(std::span<const std::uint8_t>, std::uint32_t, PointCloud&) { std::abort(); }

Status Spins(std::span<const std::uint8_t>, std::uint32_t, PointCloud&) {
  for (;;) pause();  // woken only by the signal that kills it
}

Status AllocatesWithoutBound(std::span<const std::uint8_t>, std::uint32_t, PointCloud&) {
  std::vector<std::vector<char>> hoard;
  for (;;) hoard.emplace_back(64u << 20, 'x');  // touched, so it is really taken
}

Status ReturnsTooMany(std::span<const std::uint8_t>, std::uint32_t point_count, PointCloud& out) {
  out.points.resize(point_count + 1);
  return Status();
}

Status SaysTruncated(std::span<const std::uint8_t>, std::uint32_t, PointCloud&) {
  return Status(ErrorCode::kTruncated, "the body stops early");
}

bool Alive(pid_t pid) { return kill(pid, 0) == 0; }

struct ProcessState {
  char state = 0;     // 0: no such process
  pid_t parent = -1;
};

// Fields 3 and 4 of /proc/PID/stat; the command name before them may hold spaces, so count from its ')'.
ProcessState StateOf(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  const std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ProcessState s;
  if (stat.empty()) return s;
  std::istringstream rest(stat.substr(stat.rfind(')') + 1));
  rest >> s.state >> s.parent;
  return s;
}

pid_t ParentOf(pid_t pid) { return StateOf(pid).parent; }

// Dead: gone, or a zombie waiting for whoever inherited it (the launcher's helpers, once it died),
// with every thread exited. A process's descriptors (a helper's socket) close with its last
// thread, and the leader shows 'Z' before the others have gone: under TSan every helper also runs
// the sanitizer's background thread, and a frame sent in that moment found the socket still open.
bool Dead(pid_t pid) {
  const char state = StateOf(pid).state;
  if (state == 0) return true;
  if (state != 'Z') return false;
  std::error_code error;
  std::size_t threads = 0;
  for (const auto& t : std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task", error)) {
    (void)t;
    ++threads;
  }
  return threads <= 1;  // only the zombie leader (or the directory is gone with the process)
}

bool DeadWithin(pid_t pid, std::chrono::milliseconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!Dead(pid) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return Dead(pid);
}

ContainmentLimits Limits() {
  ContainmentLimits limits;
  limits.timeout_ms = 1000;
  limits.memory_mb = 256;
  limits.idle_helpers = 16;
  return limits;
}

const std::vector<std::uint8_t> kBody = {1, 2, 3, 4, 5};

TEST(DecoderHelperTest, AHelperServesManyFramesOfItsKeyAndNoOtherKey) {
  constexpr std::uint64_t kKey = 1001, kOtherKey = 1002;
  PointCloud out;
  ASSERT_TRUE(DecodeContained("test", EchoPoints, kBody, 40, Limits(), kKey, out).ok());
  ASSERT_EQ(out.size(), 40U);
  EXPECT_EQ(out.points[7].x, 7.0F);
  EXPECT_EQ(out.points[7].r, 3);
  const std::vector<pid_t> first = IdleHelperPids(kKey);
  ASSERT_EQ(first.size(), 1U);
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(DecodeContained("test", EchoPoints, kBody, 10, Limits(), kKey, out).ok());
  EXPECT_EQ(IdleHelperPids(kKey), first) << "the same helper, not a fork per frame";

  ASSERT_TRUE(DecodeContained("test", EchoPoints, kBody, 10, Limits(), kOtherKey, out).ok());
  const std::vector<pid_t> other = IdleHelperPids(kOtherKey);
  ASSERT_EQ(other.size(), 1U);
  EXPECT_NE(other[0], first[0]) << "another key never gets this key's helper";

  RetireHelpers(kKey);
  EXPECT_TRUE(IdleHelperPids(kKey).empty());
  EXPECT_FALSE(Alive(first[0])) << "a retired helper is killed and reaped";
  EXPECT_EQ(IdleHelperPids(kOtherKey), other);
  RetireHelpers(kOtherKey);
}

// Each way a decoder can go wrong on hostile bytes: that frame fails with a specific error, the
// helper is gone, and the key's next frame decodes in a fresh helper.
TEST(DecoderHelperTest, AMisbehavingDecoderCostsOnlyItsFrameAndItsHelper) {
  struct Case {
    const char* what;
    UnsafeDecoder decoder;
    ErrorCode code;
    const char* message;
  };
  const Case cases[] = {
      {"crash", Aborts, ErrorCode::kCorrupt, "test decoder was killed by signal 6"},
      {"endless loop", Spins, ErrorCode::kCorrupt, "test decoder did not finish within 1000 ms"},
      // Past its address-space limit glibc's allocator fails and operator new throws; ASan's and
      // TSan's allocators end the process instead (their report, then exit code 1 or TSan's 66).
      {"unbounded allocation", AllocatesWithoutBound, ErrorCode::kCorrupt,
       kUnderAsan   ? "test decoder exited with code 1"
       : kUnderTsan ? "test decoder exited with code 66"
                    : "decoder threw: std::bad_alloc"},
      {"too many points", ReturnsTooMany, ErrorCode::kCorrupt, "decoder produced too many points"},
  };
  constexpr std::uint64_t kKey = 2001;
  for (const Case& c : cases) {
    PointCloud out;
    ASSERT_TRUE(DecodeContained("test", EchoPoints, kBody, 5, Limits(), kKey, out).ok()) << c.what;
    const std::vector<pid_t> before = IdleHelperPids(kKey);
    ASSERT_EQ(before.size(), 1U) << c.what;
    const auto start = std::chrono::steady_clock::now();
    // The allocation case gets a small address-space allowance: what is checked is that the
    // helper's allocator refuses at its limit, and filling 256 MB took 0.7-1.1 s on a loaded
    // 2-core machine, past the 1000 ms deadline that the endless-loop case checks.
    ContainmentLimits limits = Limits();
    if (c.decoder == AllocatesWithoutBound) limits.memory_mb = 64;
    const Status failed = DecodeContained("test", c.decoder, kBody, 5, limits, kKey, out);
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10)) << c.what;
    EXPECT_EQ(failed.code(), c.code) << c.what << ": " << failed.ToString();
    EXPECT_NE(failed.message().find(c.message), std::string::npos) << c.what << ": " << failed.ToString();
    // The decoder's own helper is the one taken for the failing frame: a new one for (key, decoder).
    ASSERT_TRUE(DecodeContained("test", EchoPoints, kBody, 5, Limits(), kKey, out).ok()) << c.what;
    EXPECT_EQ(out.size(), 5U);
    RetireHelpers(kKey);
  }
}

TEST(DecoderHelperTest, AHelperThatCrashedOrTimedOutIsNotReused) {
  constexpr std::uint64_t kKey = 3001;
  PointCloud out;
  ASSERT_FALSE(DecodeContained("test", Aborts, kBody, 5, Limits(), kKey, out).ok());
  ContainmentLimits quick = Limits();
  quick.timeout_ms = 100;
  ASSERT_FALSE(DecodeContained("test", Spins, kBody, 5, quick, kKey, out).ok());
  ASSERT_FALSE(DecodeContained("test", Spins, kBody, 5, quick, kKey, out).ok());
  EXPECT_TRUE(IdleHelperPids(kKey).empty()) << "helpers that failed are never handed out again";
}

TEST(DecoderHelperTest, ADecoderErrorKeepsTheHelper) {
  constexpr std::uint64_t kKey = 4001;
  PointCloud out;
  const Status s = DecodeContained("test", SaysTruncated, kBody, 5, Limits(), kKey, out);
  EXPECT_EQ(s.code(), ErrorCode::kTruncated);
  EXPECT_EQ(s.message(), "the body stops early");
  EXPECT_EQ(IdleHelperPids(kKey).size(), 1U) << "a clean refusal is not misbehaviour";
  RetireHelpers(kKey);
}

TEST(DecoderHelperTest, TheIdlePoolIsBoundedOldestRetiredFirst) {
  ContainmentLimits two = Limits();
  two.idle_helpers = 2;
  PointCloud out;
  for (std::uint64_t key : {5001, 5002, 5003}) {
    ASSERT_TRUE(DecodeContained("test", EchoPoints, kBody, 5, two, key, out).ok());
  }
  EXPECT_TRUE(IdleHelperPids(5001).empty());
  EXPECT_EQ(IdleHelperPids(5002).size(), 1U);
  EXPECT_EQ(IdleHelperPids(5003).size(), 1U);

  ContainmentLimits none = Limits();
  none.idle_helpers = 0;
  ASSERT_TRUE(DecodeContained("test", EchoPoints, kBody, 5, none, 5004, out).ok());
  EXPECT_TRUE(IdleHelperPids(5004).empty()) << "0 idle helpers: one per frame";
  RetireHelpers(5002);
  RetireHelpers(5003);
}

// The test binary starts the launcher in main, as pointcull-server does.
TEST(DecoderHelperTest, HelpersForkFromTheLaunchersInTurn) {
  const std::vector<pid_t> launchers = LauncherPids();
  ASSERT_EQ(launchers.size(), 2U) << "tests/support/test_main.cc starts them";
  // Helpers of different streams, launched one after the other, come from both launchers.
  std::set<pid_t> parents;
  PointCloud out;
  for (std::uint64_t key = 6001; key <= 6004; ++key) {
    ASSERT_TRUE(DecodeContained("test", EchoPoints, kBody, 5, Limits(), key, out).ok());
    const std::vector<pid_t> helper = IdleHelperPids(key);
    ASSERT_EQ(helper.size(), 1U);
    parents.insert(ParentOf(helper[0]));
  }
  EXPECT_EQ(parents, std::set<pid_t>(launchers.begin(), launchers.end()));
  for (std::uint64_t key = 6002; key <= 6004; ++key) RetireHelpers(key);
  const std::vector<pid_t> helper = IdleHelperPids(6001);
  ASSERT_EQ(helper.size(), 1U);
  const Status again = StartDecoderLauncher();
  EXPECT_EQ(again.code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(again.message().find("already running"), std::string::npos) << again.ToString();
  RetireHelpers(6001);
  EXPECT_FALSE(Alive(helper[0])) << "the launcher reaps a retired helper before the retirement returns";
}

// Runs in a fresh copy of the test binary (the death test below), whose main started the
// launchers: "" when all went as it should, else what did not.
std::string KillTheLauncherAndDecode() {
  PointCloud out;
  std::set<pid_t> killed;
  for (int death = 1; death <= 3; ++death) {
    if (!DecodeContained("test", EchoPoints, kBody, 5, Limits(), 7001, out).ok()) return "decode before a death failed";
    const std::vector<pid_t> idle = IdleHelperPids(7001);
    if (idle.size() != 1) return "no idle helper";
    const pid_t launcher = ParentOf(idle[0]);
    if (kill(launcher, SIGKILL) != 0) return "kill failed";
    killed.insert(launcher);
    if (!DeadWithin(idle[0], std::chrono::seconds(5))) return "the launcher's helper outlived it";
    // The idle helper died without seeing a frame: the frame goes to a fresh helper, from a
    // launcher still running; the dead one is replaced by a copy of the other.
    for (int frame = 0; frame < 4; ++frame) {
      const Status again = DecodeContained("test", EchoPoints, kBody, 9, Limits(), 7001 + 10 * death + frame, out);
      if (!again.ok() || out.size() != 9) return "a frame after the launcher died failed: " + again.ToString();
      for (pid_t p : IdleHelperPids(7001 + 10 * death + frame)) {
        if (killed.count(ParentOf(p)) > 0) return "a helper came from a dead launcher";
      }
      RetireHelpers(7001 + 10 * death + frame);
    }
    const std::vector<pid_t> now = LauncherPids();
    if (now.size() != 2) return "the dead launcher was not replaced after death " + std::to_string(death);
    for (pid_t p : now) {
      if (killed.count(p) > 0) return "a dead launcher is still taken for running";
    }
    // Helpers of the launchers that took over still contain a crash.
    const Status crashed = DecodeContained("test", Aborts, kBody, 5, Limits(), 7001, out);
    if (crashed.message().find("test decoder was killed by signal 6") == std::string::npos) {
      return "a crash in a helper after death " + std::to_string(death) + ": " + crashed.ToString();
    }
  }
  RetireHelpers(7001);
  return "";
}

// In its own process (GoogleTest re-runs the binary for it), so no other test loses the launcher.
TEST(DecoderHelperDeathTest, ALauncherThatDiesIsReplacedAndCostsNoFrame) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        const std::string failed = KillTheLauncherAndDecode();
        std::fprintf(stderr, "%s\n", failed.empty() ? "all as expected" : failed.c_str());
        std::fflush(stderr);
        _exit(failed.empty() ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "all as expected");
}

}  // namespace
}  // namespace pointcull::sandbox
