#ifndef POINTCULL_SERVICE_DECODE_DECODER_HELPER_MAIN_H_
#define POINTCULL_SERVICE_DECODE_DECODER_HELPER_MAIN_H_

// What a decoder helper process runs (decoder_process.h): requests in, Status or points out, on
// one socket, until the other side closes it. Shared by the two ways a helper is forked: from the
// decoding process itself, or from the launcher (decoder_launcher.h).

#include <sys/types.h>

#include <cstdint>
#include <span>

#include "pointcull/codec.h"
#include "pointcull/point_cloud.h"
#include "pointcull/status.h"

namespace pointcull::sandbox {

/// Decodes `body` (which declares `point_count` points) into `out`; runs only in a helper.
// The wire library's body decoder type: helpers are forked from this binary, so a pointer to one
// means the same function in the helper.
using UnsafeDecoder = BodyDecoder;

/// What the parent sends before each body. Parent and helper are one binary image (fork without
/// exec), so the decoder's address means the same function on both sides.
struct DecodeRequest {
  UnsafeDecoder decoder;
  std::uint32_t point_count;
  std::uint32_t max_points;
  std::uint64_t body_bytes;
};

/// The longest error message a helper sends back.
inline constexpr std::uint32_t kMaxHelperMessage = 1024;
/// The byte a helper forked from a multi-threaded process sends once it has proven it can allocate.
inline constexpr std::uint8_t kHelperReady = 'R';

struct HelperStart {
  int socket;                 // the helper's end; every other descriptor is already closed
  std::uint64_t memory_limit; // RLIMIT_AS, bytes
  pid_t parent;               // the process whose death ends the helper
  // Forked from a process with other threads: a lock one of them held is held forever in the
  // helper, so it exercises the allocator and then sends kHelperReady (see the .cc).
  bool forked_from_threads;
};

/// Never returns: the helper exits when its socket closes, or dies by what a decoder did.
[[noreturn]] void RunDecoderHelper(const HelperStart& start);

/// Virtual memory of this process now, bytes (a helper's limit is set above it).
std::uint64_t CurrentAddressSpace();

/// Moves the socket `fd` to descriptor 3 and closes every descriptor above it: a helper that kept
/// a copy of another helper's socket or of the server's listeners would hold them open. Returns
/// the socket's descriptor.
int KeepOnlySocket(int fd);

}  // namespace pointcull::sandbox

#endif  // POINTCULL_SERVICE_DECODE_DECODER_HELPER_MAIN_H_
