#include "decode/decoder_process.h"

#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <utility>

#include "decode/decoder_launcher.h"
#include "decode/decode_sandbox.h"

namespace pointcull::sandbox {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kSpawnAttempts = 3;
// A decode may take this many times its CPU budget in wall-clock time: a replica at 100 % gives a
// helper a fraction of a core, a hung helper uses none.
constexpr std::uint64_t kWallCapFactor = 4;

struct Counts {
  std::atomic<std::uint64_t> started{0}, crashed{0}, missed_deadline{0}, out_of_protocol{0};
};

Counts& HelperCounts() {
  static auto* counts = new Counts();  // helpers may end during static destruction
  return *counts;
}

// When a helper has had enough: `cpu` of its own CPU time (what decoding costs, whatever the
// machine's load: on a replica at 100 % a legitimate frame waits for a core and must not be called
// corrupt for it), or the wall-clock `cap` (several times longer: a helper that blocks instead of
// computing is cut too). Without a CPU clock of the helper, the CPU budget counts as wall time.
class Deadline {
 public:
  Deadline(pid_t helper, std::chrono::milliseconds cpu, std::chrono::milliseconds cap)
      : cpu_(cpu), cap_(Clock::now() + cap), fallback_(Clock::now() + cpu) {
    clockid_t clock;
    if (clock_getcpuclockid(helper, &clock) == 0 && CpuNs(clock) >= 0) {
      clock_ = clock;
      start_ns_ = CpuNs(clock);
    }
  }
  explicit Deadline(Clock::time_point wall) : cpu_(0), cap_(wall), fallback_(wall) {}

  /// How long to wait (wall clock) before asking again; <= 0: the deadline has passed.
  long long WaitMs() const {
    const auto now = Clock::now();
    const long long to_cap = std::chrono::duration_cast<std::chrono::milliseconds>(cap_ - now).count();
    if (!clock_) {
      return std::min<long long>(to_cap, std::chrono::duration_cast<std::chrono::milliseconds>(fallback_ - now).count());
    }
    const long long used_ns = CpuNs(*clock_) - start_ns_;
    if (used_ns < 0) return 0;  // the helper is gone: its clock with it
    // CPU time grows no faster than wall time: the budget left is a safe wall-clock wait.
    const long long cpu_left_ms = (std::chrono::duration_cast<std::chrono::nanoseconds>(cpu_).count() - used_ns) / 1000000;
    if (cpu_left_ms <= 0 || to_cap <= 0) return 0;
    return std::max<long long>(1, std::min<long long>(cpu_left_ms, to_cap));
  }

 private:
  static long long CpuNs(clockid_t clock) {
    timespec t{};
    if (clock_gettime(clock, &t) != 0) return -1;
    return static_cast<long long>(t.tv_sec) * 1000000000LL + t.tv_nsec;
  }
  std::chrono::milliseconds cpu_;
  Clock::time_point cap_, fallback_;
  std::optional<clockid_t> clock_;
  long long start_ns_ = 0;
};

// The parent's side: never blocks past `deadline` on a helper that stopped reading or writing.
enum class Transfer { kDone, kTimedOut, kClosed };

Transfer Move(int fd, bool sending, std::uint8_t* p, std::size_t size, const Deadline& deadline) {
  while (size > 0) {
    const ssize_t n = sending ? send(fd, p, size, MSG_NOSIGNAL | MSG_DONTWAIT) : recv(fd, p, size, MSG_DONTWAIT);
    if (n > 0) {
      p += n;
      size -= static_cast<std::size_t>(n);
      continue;
    }
    if (n == 0 && !sending) return Transfer::kClosed;
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) return Transfer::kClosed;
    const long long left = deadline.WaitMs();
    if (left <= 0) return Transfer::kTimedOut;
    pollfd pfd{fd, static_cast<short>(sending ? POLLOUT : POLLIN), 0};
    const int ready = poll(&pfd, 1, static_cast<int>(std::min<long long>(left, 60000)));
    if (ready < 0 && errno != EINTR) return Transfer::kClosed;
  }
  return Transfer::kDone;
}

Transfer SendWithin(int fd, const void* data, std::size_t size, const Deadline& deadline) {
  return Move(fd, true, static_cast<std::uint8_t*>(const_cast<void*>(data)), size, deadline);
}

Transfer ReceiveWithin(int fd, void* data, std::size_t size, const Deadline& deadline) {
  return Move(fd, false, static_cast<std::uint8_t*>(data), size, deadline);
}

// The helper's wait status; none if the launcher that forked it is gone (and the helper with it).
// Callers keep the helper's socket open until this returns: a helper that finished just past its
// deadline and found its socket closed would exit by itself and hide why it was stopped.
std::optional<int> KillAndReap(pid_t pid, pid_t launcher) {
  if (launcher > 0) {
    // Only the launcher signals its helpers: it alone knows whether the pid is still theirs (once
    // it has died, its helpers have been reaped elsewhere and their pids may be anyone's).
    Result<int> ended = EndLaunchedHelper(pid, launcher);
    if (ended.ok()) return *ended;
    // Where this process is PID 1 or a subreaper, the dead launcher's helpers became its children.
    waitpid(pid, nullptr, WNOHANG);
    return std::nullopt;
  }
  kill(pid, SIGKILL);
  int wstatus = 0;
  while (waitpid(pid, &wstatus, 0) < 0 && errno == EINTR) {
  }
  return wstatus;
}

}  // namespace

Result<std::unique_ptr<DecoderProcess>> DecoderProcess::Spawn(std::uint32_t memory_mb, std::uint32_t startup_ms) {
  if (LauncherRunning()) {
    Result<LaunchedHelper> launched = LaunchHelper(memory_mb);
    if (launched.ok()) {
      ++HelperCounts().started;
      return std::unique_ptr<DecoderProcess>(new DecoderProcess(launched->pid, launched->socket, launched->launcher));
    }
    // The launcher could not fork this one (or stopped, and said so on stderr): fork it here.
  }
  const std::uint64_t memory_limit = CurrentAddressSpace() + std::uint64_t{memory_mb} * 1024 * 1024;
  const pid_t parent = getpid();
  for (int attempt = 0; attempt < kSpawnAttempts; ++attempt) {
    int fds[2];
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0) {
      return Status(ErrorCode::kInternal, std::string("decoder socketpair failed: ") + std::strerror(errno));
    }
    const pid_t pid = fork();
    if (pid < 0) {
      close(fds[0]);
      close(fds[1]);
      return Status(ErrorCode::kInternal, std::string("decoder fork failed: ") + std::strerror(errno));
    }
    if (pid == 0) RunDecoderHelper(HelperStart{KeepOnlySocket(fds[1]), memory_limit, parent, true});
    ++HelperCounts().started;
    close(fds[1]);
    std::unique_ptr<DecoderProcess> process(new DecoderProcess(pid, fds[0], 0));
    std::uint8_t ready = 0;
    const Deadline deadline(Clock::now() + std::chrono::milliseconds(startup_ms));
    if (ReceiveWithin(process->socket_, &ready, 1, deadline) == Transfer::kDone && ready == kHelperReady) {
      return process;
    }
  }
  return Status(ErrorCode::kInternal, "decoder helper process did not start (" + std::to_string(kSpawnAttempts) +
                                          " attempts of " + std::to_string(startup_ms) + " ms)");
}

DecoderProcess::~DecoderProcess() {
  if (alive_) KillAndReap(pid_, launcher_);
  close(socket_);
}

Status DecoderProcess::Fail(const std::string& name, const std::string& why, Failure failure) {
  const std::optional<int> wstatus = KillAndReap(pid_, launcher_);
  close(socket_);
  socket_ = -1;
  alive_ = false;
  std::string how = why;
  // A helper that died by itself says how; one we killed for its deadline or its answer does not.
  if (wstatus && WIFSIGNALED(*wstatus) && WTERMSIG(*wstatus) != SIGKILL) {
    how = "was killed by signal " + std::to_string(WTERMSIG(*wstatus));
  } else if (wstatus && WIFEXITED(*wstatus)) {
    how = "exited with code " + std::to_string(WEXITSTATUS(*wstatus));
  }
  Counts& counts = HelperCounts();
  if (how != why || failure == Failure::kClosed) {
    ++counts.crashed;
  } else if (failure == Failure::kLate) {
    ++counts.missed_deadline;
  } else {
    ++counts.out_of_protocol;
  }
  return Status(ErrorCode::kCorrupt, name + " decoder " + how);
}

Status DecoderProcess::Decode(const std::string& name, UnsafeDecoder decoder, std::span<const std::uint8_t> body,
                              std::uint32_t point_count, std::uint32_t max_points, std::uint32_t timeout_ms,
                              PointCloud& out) {
  if (!alive_) return Status(ErrorCode::kInternal, name + " decoder helper is gone");
  ++decodes_;
  const Deadline deadline(pid_, std::chrono::milliseconds(timeout_ms),
                          std::chrono::milliseconds(std::uint64_t{timeout_ms} * kWallCapFactor));
  const std::string late = "did not finish within " + std::to_string(timeout_ms) + " ms of CPU time (or " +
                           std::to_string(std::uint64_t{timeout_ms} * kWallCapFactor) + " ms of wall clock)";
  auto failed = [&](Transfer t, const char* what) {
    return t == Transfer::kTimedOut ? Fail(name, late, Failure::kLate)
                                    : Fail(name, std::string("closed its socket while ") + what, Failure::kClosed);
  };
  const DecodeRequest request{decoder, point_count, max_points, body.size()};
  for (const auto& [data, size] : {std::pair<const void*, std::size_t>{&request, sizeof(request)},
                                   std::pair<const void*, std::size_t>{body.data(), body.size()}}) {
    if (Transfer t = SendWithin(socket_, data, size, deadline); t != Transfer::kDone) {
      gone_before_request_ = t == Transfer::kClosed;
      return failed(t, "taking a request");
    }
  }
  std::uint32_t code_and_length[2] = {0, 0};
  if (Transfer t = ReceiveWithin(socket_, code_and_length, 8, deadline); t != Transfer::kDone) {
    return failed(t, "decoding");
  }
  const std::uint32_t code = code_and_length[0], length = code_and_length[1];
  if (length > kMaxHelperMessage) return Fail(name, "answered out of protocol", Failure::kProtocol);
  std::string message(length, '\0');
  std::uint32_t n = 0;
  if (Transfer t = ReceiveWithin(socket_, message.data(), length, deadline); t != Transfer::kDone) {
    return failed(t, "answering");
  }
  if (Transfer t = ReceiveWithin(socket_, &n, 4, deadline); t != Transfer::kDone) return failed(t, "answering");
  if (n > max_points || (code != 0 && n != 0)) return Fail(name, "answered out of protocol", Failure::kProtocol);
  if (code != 0) {
    const bool known = code <= static_cast<std::uint32_t>(ErrorCode::kRateLimited);
    return Status(known ? static_cast<ErrorCode>(code) : ErrorCode::kCorrupt, message);
  }
  out.points.resize(n);
  if (Transfer t = ReceiveWithin(socket_, out.points.data(), std::size_t{n} * sizeof(PointXYZRGB), deadline);
      t != Transfer::kDone) {
    out.points.clear();
    return failed(t, "answering");
  }
  out.width = n;
  out.height = 1;
  return Status();
}

DecoderHelperCounts DecoderHelperCountsNow() {
  const Counts& c = HelperCounts();
  return DecoderHelperCounts{c.started.load(), c.crashed.load(), c.missed_deadline.load(), c.out_of_protocol.load()};
}

}  // namespace pointcull::sandbox
