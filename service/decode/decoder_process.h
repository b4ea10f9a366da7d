#ifndef POINTCULL_SERVICE_DECODE_DECODER_PROCESS_H_
#define POINTCULL_SERVICE_DECODE_DECODER_PROCESS_H_

// One helper process that runs a decoder which is not safe on hostile bytes (contained_decode.h).
// It is forked from this process or from the launcher (a copy of this process made at start-up),
// so it has this binary's decoder functions; bodies go to it over a socket and a Status or the
// points come back. It serves many decodes (a fork costs milliseconds, a round trip microseconds)
// until it misbehaves: a helper that misses its deadline, dies or answers out of protocol is
// killed, and its owner spawns another.

#include <sys/types.h>

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "decode/decoder_helper_main.h"
#include "pointcull/point_cloud.h"
#include "pointcull/status.h"

namespace pointcull::sandbox {

class DecoderProcess {
 public:
  /// A new helper whose address space may grow `memory_mb` past its size at the fork. It comes from
  /// the launcher when that runs (decoder_launcher.h); otherwise it is forked from this process and
  /// proves it can allocate before it is handed out (see decoder_helper_main.cc): one that cannot
  /// within `startup_ms` is killed and another forked, a few times, before this gives up.
  static Result<std::unique_ptr<DecoderProcess>> Spawn(std::uint32_t memory_mb, std::uint32_t startup_ms = 2000);
  ~DecoderProcess();  // kills and reaps the helper
  DecoderProcess(const DecoderProcess&) = delete;
  DecoderProcess& operator=(const DecoderProcess&) = delete;

  /// Runs `decoder` on `body` in the helper; at most `max_points` points may come back. Past
  /// `timeout_ms` of the helper's CPU time or 4 x `timeout_ms` of wall clock (sending, decoding and
  /// answering together: a loaded machine slows a decode down, it does not make it corrupt), on the
  /// helper's death or on an answer
  /// out of protocol the helper is killed (alive() turns false) and the frame is corrupt; `name`
  /// ("draco", "PCL octree") goes into those messages.
  Status Decode(const std::string& name, UnsafeDecoder decoder, std::span<const std::uint8_t> body,
                std::uint32_t point_count, std::uint32_t max_points, std::uint32_t timeout_ms, PointCloud& out);

  bool alive() const { return alive_; }
  /// The helper was dead before it had the frame (its launcher died, taking it along): no decoder
  /// ran, so the frame can go to a fresh helper.
  bool gone_before_request() const { return gone_before_request_; }
  std::uint32_t decodes() const { return decodes_; }
  pid_t pid() const { return pid_; }

 private:
  DecoderProcess(pid_t pid, int socket, pid_t launcher) : pid_(pid), socket_(socket), launcher_(launcher) {}
  enum class Failure { kLate, kClosed, kProtocol };
  // Kills the helper and returns why, for the frame's error.
  Status Fail(const std::string& name, const std::string& why, Failure failure);

  pid_t pid_;
  int socket_;
  pid_t launcher_;  // > 0: that launcher's child, which it reaps for us; 0: this process's own
  bool alive_ = true;
  bool gone_before_request_ = false;
  std::uint32_t decodes_ = 0;
};

}  // namespace pointcull::sandbox

#endif  // POINTCULL_SERVICE_DECODE_DECODER_PROCESS_H_
