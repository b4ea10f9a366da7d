#include "decoder_process.h"

#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <vector>

namespace pointcull::detail {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::uint32_t kMaxMessage = 1024;
constexpr std::uint8_t kReady = 'R';
constexpr int kSpawnAttempts = 3;

// What the parent sends before each body. Parent and helper are one binary image (fork without
// exec), so the decoder's address means the same function on both sides.
struct Request {
  UnsafeDecoder decoder;
  std::uint32_t point_count;
  std::uint32_t max_points;
  std::uint64_t body_bytes;
};

// The helper's side: blocking, whole buffers.
bool SendAll(int fd, const void* data, std::size_t size) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  while (size > 0) {
    const ssize_t n = send(fd, p, size, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

bool ReceiveAll(int fd, void* data, std::size_t size) {
  auto* p = static_cast<std::uint8_t*>(data);
  while (size > 0) {
    const ssize_t n = recv(fd, p, size, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

// The parent's side: never blocks past `deadline` on a helper that stopped reading or writing.
enum class Transfer { kDone, kTimedOut, kClosed };

Transfer Move(int fd, bool sending, std::uint8_t* p, std::size_t size, Clock::time_point deadline) {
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
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) return Transfer::kTimedOut;
    pollfd pfd{fd, static_cast<short>(sending ? POLLOUT : POLLIN), 0};
    const int ready = poll(&pfd, 1, static_cast<int>(std::min<long long>(left, 60000)));
    if (ready < 0 && errno != EINTR) return Transfer::kClosed;
  }
  return Transfer::kDone;
}

Transfer SendWithin(int fd, const void* data, std::size_t size, Clock::time_point deadline) {
  return Move(fd, true, static_cast<std::uint8_t*>(const_cast<void*>(data)), size, deadline);
}

Transfer ReceiveWithin(int fd, void* data, std::size_t size, Clock::time_point deadline) {
  return Move(fd, false, static_cast<std::uint8_t*>(data), size, deadline);
}

// Virtual memory of this process now, bytes (the helper's limit is set above it).
std::uint64_t CurrentAddressSpace() {
  std::ifstream statm("/proc/self/statm");
  std::uint64_t pages = 0;
  statm >> pages;
  return pages * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE));
}

// A fork copies only the forking thread: a lock another thread held at that moment stays held in
// the helper forever. glibc's allocator re-arms its locks at fork, AddressSanitizer's (gcc 12) does
// not, and a helper stuck on one would miss the deadline of a frame that did nothing wrong. So the
// helper first takes every allocator size class through its shared pools (more chunks than a
// thread caches) and one large mapping; only then does it say it is ready.
void ExerciseAllocator() {
  std::vector<void*> chunks;
  for (double size = 16; size <= (128 << 10); size *= 1.25) {
    const auto bytes = static_cast<std::size_t>(size);
    const std::size_t count = std::clamp<std::size_t>((256u << 10) / bytes, 4, 256);
    for (std::size_t i = 0; i < count; ++i) chunks.push_back(std::malloc(bytes));
    for (void* c : chunks) std::free(c);
    chunks.clear();
  }
  std::free(std::malloc(1u << 20));
}

[[noreturn]] void ServeDecodes(int fd, std::uint64_t memory_limit) {
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  // The parent's handlers are not the helper's: a crash report or a shutdown hook of the server
  // (or a fuzzer's crash handler) must not run for a helper that a hostile stream brought down.
  // The helper just dies, and the parent says by which signal.
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGTRAP}) signal(sig, SIG_DFL);
  rlimit as{memory_limit, memory_limit};
  setrlimit(RLIMIT_AS, &as);
  rlimit no_core{0, 0};
  setrlimit(RLIMIT_CORE, &no_core);
  ExerciseAllocator();
  if (!SendAll(fd, &kReady, 1)) _exit(0);
  std::vector<std::uint8_t> body;
  for (;;) {
    Request request{};
    if (!ReceiveAll(fd, &request, sizeof(request))) _exit(0);  // the parent is done with us
    body.resize(request.body_bytes);
    if (!ReceiveAll(fd, body.data(), body.size())) _exit(0);
    Status status;
    PointCloud cloud;
    try {
      status = request.decoder(body, request.point_count, cloud);
    } catch (const std::exception& e) {
      status = Status(ErrorCode::kCorrupt, std::string("decoder threw: ") + e.what());
    } catch (...) {
      status = Status(ErrorCode::kCorrupt, "decoder threw");
    }
    if (status.ok() && cloud.points.size() > request.max_points) {
      status = Status(ErrorCode::kCorrupt, "decoder produced too many points");
    }
    // Reply: u32 error code, u32 message length, message, u32 point count, points.
    const auto code = static_cast<std::uint32_t>(status.code());
    const std::string message = status.message().substr(0, kMaxMessage);
    const auto length = static_cast<std::uint32_t>(message.size());
    const auto n = static_cast<std::uint32_t>(status.ok() ? cloud.points.size() : 0);
    const bool sent = SendAll(fd, &code, 4) && SendAll(fd, &length, 4) && SendAll(fd, message.data(), length) &&
                      SendAll(fd, &n, 4) && (n == 0 || SendAll(fd, cloud.points.data(), n * sizeof(PointXYZRGB)));
    if (!sent) _exit(0);
  }
}

// The helper's wait status.
int KillAndReap(pid_t pid) {
  kill(pid, SIGKILL);
  int wstatus = 0;
  while (waitpid(pid, &wstatus, 0) < 0 && errno == EINTR) {
  }
  return wstatus;
}

}  // namespace

Result<std::unique_ptr<DecoderProcess>> DecoderProcess::Spawn(std::uint32_t memory_mb, std::uint32_t startup_ms) {
  const std::uint64_t memory_limit = CurrentAddressSpace() + std::uint64_t{memory_mb} * 1024 * 1024;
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
    if (pid == 0) {
      // The helper keeps only its socket: a copy of any other descriptor (another helper's socket
      // forked at the same moment by another worker, the server's listeners) would hold it open.
      int fd = fds[1];
      if (fd != 3) fd = dup2(fds[1], 3) == 3 ? 3 : fds[1];
      if (fd == 3) close_range(4, ~0U, 0);
      ServeDecodes(fd, memory_limit);
    }
    close(fds[1]);
    std::unique_ptr<DecoderProcess> process(new DecoderProcess(pid, fds[0]));
    std::uint8_t ready = 0;
    const auto deadline = Clock::now() + std::chrono::milliseconds(startup_ms);
    if (ReceiveWithin(process->socket_, &ready, 1, deadline) == Transfer::kDone && ready == kReady) {
      return process;
    }
  }
  return Status(ErrorCode::kInternal, "decoder helper process did not start (" + std::to_string(kSpawnAttempts) +
                                          " attempts of " + std::to_string(startup_ms) + " ms)");
}

DecoderProcess::~DecoderProcess() {
  close(socket_);
  if (alive_) KillAndReap(pid_);
}

Status DecoderProcess::Fail(const std::string& name, const std::string& why) {
  close(socket_);
  socket_ = -1;
  const int wstatus = KillAndReap(pid_);
  alive_ = false;
  std::string how = why;
  // A helper that died by itself says how; one we killed for its deadline or its answer does not.
  if (WIFSIGNALED(wstatus) && WTERMSIG(wstatus) != SIGKILL) {
    how = "was killed by signal " + std::to_string(WTERMSIG(wstatus));
  } else if (WIFEXITED(wstatus)) {
    how = "exited with code " + std::to_string(WEXITSTATUS(wstatus));
  }
  return Status(ErrorCode::kCorrupt, name + " decoder " + how);
}

Status DecoderProcess::Decode(const std::string& name, UnsafeDecoder decoder, std::span<const std::uint8_t> body,
                              std::uint32_t point_count, std::uint32_t max_points, std::uint32_t timeout_ms,
                              PointCloud& out) {
  if (!alive_) return Status(ErrorCode::kInternal, name + " decoder helper is gone");
  ++decodes_;
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
  const std::string late = "did not finish within " + std::to_string(timeout_ms) + " ms";
  auto failed = [&](Transfer t, const char* what) {
    return Fail(name, t == Transfer::kTimedOut ? late : std::string("closed its socket while ") + what);
  };
  const Request request{decoder, point_count, max_points, body.size()};
  if (Transfer t = SendWithin(socket_, &request, sizeof(request), deadline); t != Transfer::kDone) {
    return failed(t, "taking a request");
  }
  if (Transfer t = SendWithin(socket_, body.data(), body.size(), deadline); t != Transfer::kDone) {
    return failed(t, "taking a request");
  }
  std::uint32_t code_and_length[2] = {0, 0};
  if (Transfer t = ReceiveWithin(socket_, code_and_length, 8, deadline); t != Transfer::kDone) {
    return failed(t, "decoding");
  }
  const std::uint32_t code = code_and_length[0], length = code_and_length[1];
  if (length > kMaxMessage) return Fail(name, "answered out of protocol");
  std::string message(length, '\0');
  std::uint32_t n = 0;
  if (Transfer t = ReceiveWithin(socket_, message.data(), length, deadline); t != Transfer::kDone) {
    return failed(t, "answering");
  }
  if (Transfer t = ReceiveWithin(socket_, &n, 4, deadline); t != Transfer::kDone) return failed(t, "answering");
  if (n > max_points || (code != 0 && n != 0)) return Fail(name, "answered out of protocol");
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

}  // namespace pointcull::detail
