#include "contained_decode.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <vector>

namespace pointcull::detail {
namespace {

constexpr std::size_t kMaxMessage = 1024;

bool WriteAll(int fd, const void* data, std::size_t size) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  while (size > 0) {
    const ssize_t n = write(fd, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

// Virtual memory of this process now, bytes (the child's limit is set above it).
std::uint64_t CurrentAddressSpace() {
  std::ifstream statm("/proc/self/statm");
  std::uint64_t pages = 0;
  statm >> pages;
  return pages * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE));
}

// The child's reply: u32 error code, u32 message length, message, u32 point count, points.
[[noreturn]] void RunChild(std::uint32_t max_points, std::uint64_t memory_limit, std::uint32_t timeout_ms,
                           const std::function<Status(PointCloud&)>& decode, int fd) {
  rlimit as{memory_limit, memory_limit};
  setrlimit(RLIMIT_AS, &as);
  const rlim_t cpu = std::max<rlim_t>(1, (timeout_ms + 999) / 1000);
  rlimit cpu_limit{cpu, cpu + 1};
  setrlimit(RLIMIT_CPU, &cpu_limit);
  rlimit no_core{0, 0};
  setrlimit(RLIMIT_CORE, &no_core);
  Status status;
  PointCloud cloud;
  try {
    status = decode(cloud);
  } catch (const std::exception& e) {
    status = Status(ErrorCode::kCorrupt, std::string("decoder threw: ") + e.what());
  } catch (...) {
    status = Status(ErrorCode::kCorrupt, "decoder threw");
  }
  if (status.ok() && cloud.points.size() > max_points) status = Status(ErrorCode::kCorrupt, "decoder produced too many points");
  const auto code = static_cast<std::uint32_t>(status.code());
  const std::string message = status.message().substr(0, kMaxMessage);
  const auto length = static_cast<std::uint32_t>(message.size());
  const auto n = static_cast<std::uint32_t>(status.ok() ? cloud.points.size() : 0);
  const bool sent = WriteAll(fd, &code, 4) && WriteAll(fd, &length, 4) && WriteAll(fd, message.data(), length) &&
                    WriteAll(fd, &n, 4) && (n == 0 || WriteAll(fd, cloud.points.data(), n * sizeof(PointXYZRGB)));
  _exit(sent ? 0 : 3);
}

}  // namespace

Status DecodeContained(const std::string& name, std::uint32_t max_points, const ContainmentLimits& limits,
                       const std::function<Status(PointCloud&)>& decode, PointCloud& out) {
  const std::uint64_t memory_limit = CurrentAddressSpace() + std::uint64_t{limits.memory_mb} * 1024 * 1024;
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) return Status(ErrorCode::kInternal, "pipe failed");
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    return Status(ErrorCode::kInternal, "fork failed");
  }
  if (pid == 0) {
    // The child keeps only its pipe: a copy of every other descriptor (another decode's pipe forked
    // at the same moment by another worker, the server's sockets) would hold those open until it
    // exits, and delay the other decode's end-of-reply past its deadline.
    int out = fds[1];
    if (out != 3) {
      out = dup2(fds[1], 3) == 3 ? 3 : fds[1];
    }
    if (out == 3) close_range(4, ~0U, 0);
    RunChild(max_points, memory_limit, limits.timeout_ms, decode, out);
  }
  close(fds[1]);

  // Read what the child sends until it closes the pipe or the deadline passes.
  std::vector<std::uint8_t> received;
  const std::size_t most = 12 + kMaxMessage + std::size_t{max_points} * sizeof(PointXYZRGB);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(limits.timeout_ms);
  bool timed_out = false, too_much = false;
  std::vector<std::uint8_t> buffer(65536);
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    pollfd pfd{fds[0], POLLIN, 0};
    const int ready = poll(&pfd, 1, static_cast<int>(left));
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) {
      timed_out = ready == 0;
      break;
    }
    const ssize_t n = read(fds[0], buffer.data(), buffer.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    received.insert(received.end(), buffer.begin(), buffer.begin() + n);
    if (received.size() > most) {
      too_much = true;
      break;
    }
  }
  close(fds[0]);
  if (timed_out || too_much) kill(pid, SIGKILL);
  int wstatus = 0;
  while (waitpid(pid, &wstatus, 0) < 0 && errno == EINTR) {
  }
  if (timed_out) {
    return Status(ErrorCode::kCorrupt,
                  name + " decoder did not finish within " + std::to_string(limits.timeout_ms) + " ms");
  }
  if (too_much || !WIFEXITED(wstatus) || WEXITSTATUS(wstatus) != 0) {
    const std::string how = too_much              ? "sent too much"
                            : WIFSIGNALED(wstatus) ? "was killed by signal " + std::to_string(WTERMSIG(wstatus))
                                                   : "failed with code " + std::to_string(WEXITSTATUS(wstatus));
    return Status(ErrorCode::kCorrupt, name + " decoder " + how);
  }
  auto u32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    std::memcpy(&v, received.data() + at, 4);
    return v;
  };
  if (received.size() < 12) return Status(ErrorCode::kCorrupt, name + " decoder sent a short reply");
  const std::uint32_t code = u32(0), length = u32(4);
  if (length > kMaxMessage || received.size() < 12 + std::size_t{length}) {
    return Status(ErrorCode::kCorrupt, name + " decoder reply is inconsistent");
  }
  const std::uint32_t n = u32(8 + length);
  if (code != 0) {
    const bool known = code <= static_cast<std::uint32_t>(ErrorCode::kRateLimited);
    return Status(known ? static_cast<ErrorCode>(code) : ErrorCode::kCorrupt,
                  std::string(reinterpret_cast<const char*>(received.data() + 8), length));
  }
  if (received.size() != 12 + std::size_t{length} + std::size_t{n} * sizeof(PointXYZRGB)) {
    return Status(ErrorCode::kCorrupt, name + " decoder reply is inconsistent");
  }
  out.points.resize(n);
  if (n > 0) std::memcpy(out.points.data(), received.data() + 12 + length, n * sizeof(PointXYZRGB));
  out.width = n;
  out.height = 1;
  return Status();
}

}  // namespace pointcull::detail
