#ifndef POINTCULL_CLIENT_SDK_SRC_CONTAINED_DECODE_H_
#define POINTCULL_CLIENT_SDK_SRC_CONTAINED_DECODE_H_

// Runs a third-party decoder that is not safe on hostile bytes in a forked child process with an
// address-space limit, a CPU limit and a wall-clock deadline; the child sends its result (a
// Status, or the points) back through a pipe. A child that crashes, overruns a limit or sends
// anything inconsistent makes the frame corrupt; the caller's process is never at risk.
//
// Why: PCL's octree decoder loops forever at EOF, resizes vectors to sizes read from the stream and
// divides by frequencies read from the stream; Draco's kd-tree decoder (1.5.5) decodes as many
// points as its stream says, so 160 bytes kept it busy for 9 s (found by fuzz_draco). No check of
// the first bytes makes either safe.

#include <cstdint>
#include <functional>
#include <string>

#include "pointcull/point_cloud.h"
#include "pointcull/status.h"

namespace pointcull::detail {

struct ContainmentLimits {
  std::uint32_t timeout_ms = 2000;  // wall clock, and CPU seconds rounded up
  std::uint32_t memory_mb = 512;    // above the parent's address space at the fork
};

/// `decode` runs in the child and fills the cloud or returns why not; at most `max_points` points
/// come back. `name` ("PCL octree", "draco") goes into the error messages.
Status DecodeContained(const std::string& name, std::uint32_t max_points, const ContainmentLimits& limits,
                       const std::function<Status(PointCloud&)>& decode, PointCloud& out);

}  // namespace pointcull::detail

#endif  // POINTCULL_CLIENT_SDK_SRC_CONTAINED_DECODE_H_
