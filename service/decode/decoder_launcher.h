#ifndef POINTCULL_SERVICE_DECODE_DECODER_LAUNCHER_H_
#define POINTCULL_SERVICE_DECODE_DECODER_LAUNCHER_H_

// The launcher: a small process forked at start-up (StartDecoderLauncher, before any thread
// exists) whose only job is to fork decoder helpers on request and to reap them.
//
// Why not fork helpers from the decoding process itself: (1) a fork copies the page tables of the
// whole process: a server holding a model, queues and a fuzzer holding its corpus pay for that on
// every replacement helper (perf: 45 % of fuzz_pcl_octree's time was the kernel copying pages for
// fork); the launcher is a few megabytes; (2) a fork copies only the forking thread, so a helper of
// a multi-threaded server can inherit a lock another thread held - AddressSanitizer's allocator
// does not re-arm its locks at fork (gcc 12) and such helpers hung. The launcher never has a second
// thread, so neither happens.
//
// Helpers are a launcher's children and only that launcher signals and reaps them, when their
// owner asks, so a pid it acts on is still that helper's (a zombie at worst). Two launchers serve
// at once, launches going to them in turn, each behind its own lock: helper turnover is not
// serialised on one. A launcher that dies or fails to answer within 5 s is stopped (its helpers die
// with it), and the other forks its replacement from itself (it has one thread); only when none is
// left do helpers fork from the caller.

#include <sys/types.h>

#include <cstdint>
#include <vector>

#include "pointcull/status.h"

namespace pointcull::sandbox {

struct LaunchedHelper {
  pid_t pid;
  int socket;      // the parent's end; the caller owns it
  pid_t launcher;  // whose child it is (EndLaunchedHelper asks that one)
};

/// Starts the launcher; an error if it is already running or if this process has other threads.
Status StartLauncher();

/// Whether helpers come from the launcher now (it started and has not failed).
bool LauncherRunning();

/// Forks a helper in the launcher whose address space may grow `memory_mb` past the launcher's.
Result<LaunchedHelper> LaunchHelper(std::uint32_t memory_mb);

/// Kills a launched helper (if it still runs) and waits for it; how it ended (a wait status). An
/// error when its launcher is gone (the helper died with it).
Result<int> EndLaunchedHelper(pid_t pid, pid_t launcher);

/// The running launchers' pids (for tests), and the first of them or -1.
std::vector<pid_t> LauncherPids();
pid_t LauncherPid();

}  // namespace pointcull::sandbox

#endif  // POINTCULL_SERVICE_DECODE_DECODER_LAUNCHER_H_
