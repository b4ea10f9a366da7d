// PCL octree compression behind the payload header. Encoding is PCL's own. Decoding is contained:
// PCL's decoder loops forever at EOF (syncToHeader), resizes vectors to sizes read from the stream
// and divides by frequencies read from the stream, so no amount of checking the first bytes makes
// it safe. It runs in a forked child with a memory and CPU limit and a wall-clock deadline; the
// child sends the points back through a pipe, and anything but a clean exit is a corrupt frame.
#include <fcntl.h>
#include <poll.h>
#include <pcl/compression/octree_pointcloud_compression.h>
#include <pcl/point_types.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "codec_bodies.h"
#include "pointcull/pcl_adapter.h"

namespace pointcull::detail {
namespace {

using PclCloud = pcl::PointCloud<pcl::PointXYZRGB>;

pcl::io::compression_Profiles_e ToPcl(PclOctreeProfile profile) {
  switch (profile) {
    case PclOctreeProfile::kLowRes: return pcl::io::LOW_RES_ONLINE_COMPRESSION_WITH_COLOR;
    case PclOctreeProfile::kMedRes: return pcl::io::MED_RES_ONLINE_COMPRESSION_WITH_COLOR;
    case PclOctreeProfile::kHighRes: return pcl::io::HIGH_RES_ONLINE_COMPRESSION_WITH_COLOR;
  }
  return pcl::io::MED_RES_ONLINE_COMPRESSION_WITH_COLOR;
}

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

[[noreturn]] void RunChild(std::span<const std::uint8_t> body, std::uint32_t max_points,
                           std::uint64_t memory_limit, std::uint32_t timeout_ms, int fd) {
  rlimit as{memory_limit, memory_limit};
  setrlimit(RLIMIT_AS, &as);
  const rlim_t cpu = std::max<rlim_t>(1, (timeout_ms + 999) / 1000);
  rlimit cpu_limit{cpu, cpu + 1};
  setrlimit(RLIMIT_CPU, &cpu_limit);
  rlimit no_core{0, 0};
  setrlimit(RLIMIT_CORE, &no_core);
  int code = 3;
  try {
    std::istringstream in(std::string(reinterpret_cast<const char*>(body.data()), body.size()));
    pcl::io::OctreePointCloudCompression<pcl::PointXYZRGB> decoder;
    PclCloud::Ptr cloud(new PclCloud);
    decoder.decodePointCloud(in, cloud);
    if (cloud->size() > max_points) _exit(4);
    const std::uint32_t n = static_cast<std::uint32_t>(cloud->size());
    PointCloud out = FromPcl(*cloud);
    if (WriteAll(fd, &n, sizeof(n)) &&
        (n == 0 || WriteAll(fd, out.points.data(), n * sizeof(PointXYZRGB)))) {
      code = 0;
    }
  } catch (...) {
    code = 5;
  }
  _exit(code);
}

}  // namespace

Status AppendPclOctreeBody(const PointCloud& cloud, const EncodeOptions& options,
                           std::vector<std::uint8_t>& out) {
  if (cloud.points.empty()) return Status();  // PCL cannot encode nothing; the header says 0
  PclCloud::Ptr input(new PclCloud(ToPcl<pcl::PointXYZRGB>(cloud)));
  input->width = static_cast<std::uint32_t>(input->size());
  input->height = 1;
  pcl::io::OctreePointCloudCompression<pcl::PointXYZRGB> encoder(ToPcl(options.pcl_octree_profile),
                                                                 false);
  std::ostringstream stream;
  encoder.encodePointCloud(input, stream);
  const std::string bytes = stream.str();
  out.insert(out.end(), bytes.begin(), bytes.end());
  return Status();
}

Status DecodePclOctreeBody(std::span<const std::uint8_t> body, const PayloadHeader& header,
                           const DecodeLimits& limits, PointCloud& out) {
  static constexpr char kIdentifier[] = "<PCL-OCT-COMPRESSED>";
  if (body.size() < sizeof(kIdentifier) - 1 ||
      std::memcmp(body.data(), kIdentifier, sizeof(kIdentifier) - 1) != 0) {
    return Status(ErrorCode::kCorrupt, "PCL octree body does not start with its frame identifier");
  }
  const std::uint64_t memory_limit =
      CurrentAddressSpace() + static_cast<std::uint64_t>(limits.pcl_octree_memory_mb) * 1024 * 1024;
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) return Status(ErrorCode::kInternal, "pipe failed");
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    return Status(ErrorCode::kInternal, "fork failed");
  }
  if (pid == 0) {
    close(fds[0]);
    RunChild(body, header.point_count, memory_limit, limits.pcl_octree_timeout_ms, fds[1]);
  }
  close(fds[1]);

  // Read what the child sends until it closes the pipe or the deadline passes.
  std::vector<std::uint8_t> received;
  const std::size_t most = sizeof(std::uint32_t) + header.point_count * sizeof(PointXYZRGB);
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(limits.pcl_octree_timeout_ms);
  bool timed_out = false, too_much = false;
  std::uint8_t buffer[65536];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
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
    const ssize_t n = read(fds[0], buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    received.insert(received.end(), buffer, buffer + n);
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
    return Status(ErrorCode::kCorrupt, "PCL octree decoder did not finish within " +
                                           std::to_string(limits.pcl_octree_timeout_ms) + " ms");
  }
  if (too_much || !WIFEXITED(wstatus) || WEXITSTATUS(wstatus) != 0) {
    const std::string how = too_much ? "produced too many points"
                            : WIFSIGNALED(wstatus)
                                ? "was killed by signal " + std::to_string(WTERMSIG(wstatus))
                                : "failed with code " + std::to_string(WEXITSTATUS(wstatus));
    return Status(ErrorCode::kCorrupt, "PCL octree decoder " + how);
  }
  std::uint32_t n = 0;
  if (received.size() < sizeof(n)) return Status(ErrorCode::kCorrupt, "PCL octree decoder sent nothing");
  std::memcpy(&n, received.data(), sizeof(n));
  if (received.size() != sizeof(n) + static_cast<std::size_t>(n) * sizeof(PointXYZRGB)) {
    return Status(ErrorCode::kCorrupt, "PCL octree decoder output is inconsistent");
  }
  out.points.resize(n);
  if (n > 0) std::memcpy(out.points.data(), received.data() + sizeof(n), n * sizeof(PointXYZRGB));
  out.width = n;
  out.height = 1;
  return Status();
}

}  // namespace pointcull::detail
