#include "decode/decoder_helper_main.h"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>
#include <vector>

namespace pointcull::sandbox {
namespace {

// Blocking, whole buffers: the helper has nothing else to do.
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

}  // namespace

std::uint64_t CurrentAddressSpace() {
  std::ifstream statm("/proc/self/statm");
  std::uint64_t pages = 0;
  statm >> pages;
  return pages * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE));
}

int KeepOnlySocket(int fd) {
  if (fd != 3) fd = dup2(fd, 3) == 3 ? 3 : fd;
  if (fd == 3) close_range(4, ~0U, 0);
  return fd;
}

void RunDecoderHelper(const HelperStart& start) {
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (getppid() != start.parent) _exit(0);  // the parent died before the line above
  // The parent's handlers are not the helper's: a crash report or a shutdown hook of the server
  // (or a fuzzer's crash handler) must not run for a helper that a hostile stream brought down.
  // The helper just dies, and the parent says by which signal. (Stop signals stay blocked if the
  // launcher or the server blocked them: a helper ends with its parent, not on a Ctrl-C.)
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGTRAP}) signal(sig, SIG_DFL);
  rlimit as{start.memory_limit, start.memory_limit};
  setrlimit(RLIMIT_AS, &as);
  rlimit no_core{0, 0};
  setrlimit(RLIMIT_CORE, &no_core);
  const int fd = start.socket;
  if (start.forked_from_threads) {
    ExerciseAllocator();
    if (!SendAll(fd, &kHelperReady, 1)) _exit(0);
  }
  std::vector<std::uint8_t> body;
  for (;;) {
    DecodeRequest request{};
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
    const std::string message = status.message().substr(0, kMaxHelperMessage);
    const auto length = static_cast<std::uint32_t>(message.size());
    const auto n = static_cast<std::uint32_t>(status.ok() ? cloud.points.size() : 0);
    const bool sent = SendAll(fd, &code, 4) && SendAll(fd, &length, 4) && SendAll(fd, message.data(), length) &&
                      SendAll(fd, &n, 4) && (n == 0 || SendAll(fd, cloud.points.data(), n * sizeof(PointXYZRGB)));
    if (!sent) _exit(0);
  }
}

}  // namespace pointcull::sandbox
