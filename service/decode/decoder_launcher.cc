#include "decode/decoder_launcher.h"

#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "decode/decode_sandbox.h"
#include "decode/decoder_helper_main.h"

namespace pointcull::sandbox {
namespace {

// A launch is one fork of a small process, an end one waitpid of a killed one: milliseconds. A
// launcher that takes this long is broken, and helpers are forked from the caller from then on.
constexpr int kAnswerTimeoutMs = 5000;

enum class Op : std::uint32_t { kLaunch = 1, kEnd = 2, kForkLauncher = 3 };

struct Command {
  Op op;
  std::uint32_t memory_mb;
  pid_t pid;
};

struct Answer {
  pid_t pid;
  int error;    // errno of the launcher's failed call, or 0
  int wstatus;  // kEnd: how the helper ended
};

// ---- the launcher process ----

void Reply(int control, const Answer& answer, int fd) {
  msghdr msg{};
  iovec iov{const_cast<Answer*>(&answer), sizeof(answer)};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  alignas(cmsghdr) char space[CMSG_SPACE(sizeof(int))] = {};
  if (fd >= 0) {
    msg.msg_control = space;
    msg.msg_controllen = sizeof(space);
    cmsghdr* c = CMSG_FIRSTHDR(&msg);
    c->cmsg_level = SOL_SOCKET;
    c->cmsg_type = SCM_RIGHTS;
    c->cmsg_len = CMSG_LEN(sizeof(int));
    std::memcpy(CMSG_DATA(c), &fd, sizeof(int));
  }
  while (sendmsg(control, &msg, MSG_NOSIGNAL) < 0 && errno == EINTR) {
  }
}

// Forks a child (this process has one thread: nothing is locked in the copy) that gets its end
// of a new socket pair and only that (KeepOnlySocket closes the control socket too) and never
// returns; the parent's end goes to the server with the answer. The child's pid, or -1.
template <typename Child>
pid_t ForkAndReply(int control, int socket_type, Child child) {
  int fds[2];
  if (socketpair(AF_UNIX, socket_type | SOCK_CLOEXEC, 0, fds) != 0) {
    Reply(control, Answer{-1, errno, 0}, -1);
    return -1;
  }
  const pid_t pid = fork();
  if (pid == 0) {
    child(KeepOnlySocket(fds[1]));
    _exit(0);
  }
  const int error = pid < 0 ? errno : 0;
  close(fds[1]);
  Reply(control, Answer{pid, error, 0}, pid > 0 ? fds[0] : -1);
  close(fds[0]);
  return pid;
}

// `parent`: the server, when it forked this launcher (the launcher then dies with it); 0 for a
// standby forked by another launcher, which must outlive that one: it ends when the server's end
// of its control socket closes, as every launcher also does.
[[noreturn]] void ServeLaunches(int control, pid_t parent) {
  if (parent != 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(0);
  }
  // Ctrl-C reaches the whole process group: the launcher and its helpers end with their parent
  // (the death signal above), not before it, while a server drains its streams.
  sigset_t stop;
  sigemptyset(&stop);
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) sigaddset(&stop, sig);
  sigprocmask(SIG_BLOCK, &stop, nullptr);
  std::set<pid_t> helpers;
  const pid_t self = getpid();
  for (;;) {
    Command command{};
    const ssize_t n = recv(control, &command, sizeof(command), 0);
    if (n < 0 && errno == EINTR) continue;
    if (n != static_cast<ssize_t>(sizeof(command))) _exit(0);  // the parent closed or spoke out of turn
    if (command.op == Op::kLaunch) {
      const std::uint64_t memory_limit = CurrentAddressSpace() + std::uint64_t{command.memory_mb} * 1024 * 1024;
      const pid_t pid = ForkAndReply(control, SOCK_STREAM, [&](int fd) {
        RunDecoderHelper(HelperStart{fd, memory_limit, self, false});
      });
      if (pid > 0) helpers.insert(pid);
    } else if (command.op == Op::kForkLauncher) {
      // A replacement for a launcher that died: a copy of this process serving its own socket,
      // with a fresh loop and no helpers of its own yet.
      (void)ForkAndReply(control, SOCK_SEQPACKET, [](int fd) { ServeLaunches(fd, 0); });
    } else if (command.op == Op::kEnd) {
      if (helpers.erase(command.pid) == 0) {
        Reply(control, Answer{command.pid, ECHILD, 0}, -1);  // never kill what is not ours
        continue;
      }
      kill(command.pid, SIGKILL);
      int wstatus = 0;
      while (waitpid(command.pid, &wstatus, 0) < 0 && errno == EINTR) {
      }
      Reply(control, Answer{command.pid, 0, wstatus}, -1);
    } else {
      _exit(0);
    }
  }
}

// ---- the parent's side ----

void WarnOnStandardError(const std::string& message) { std::fprintf(stderr, "pointcull: %s\n", message.c_str()); }
std::atomic<WarningSink> warning_sink{&WarnOnStandardError};

// Launchers serving at once: launches go to them in turn, each behind its own lock, so helper
// turnover of many streams is not serialised on one launcher; and a launcher that dies costs only
// its helpers, while the other goes on and forks its replacement.
constexpr int kLaunchers = 2;

struct Launcher {
  std::mutex mu;
  int control = -1;
  pid_t pid = -1;
  bool running = false;
};

struct Launchers {
  Launcher slots[kLaunchers];
  std::atomic<unsigned> next{0};
};

Launchers& State() {
  static auto* state = new Launchers();  // used by helpers' owners during static destruction
  return *state;
}

int ThreadsOfThisProcess() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "Threads:") {
      int threads = 0;
      status >> threads;
      return threads;
    }
    status.ignore(4096, '\n');
  }
  return -1;
}

// Requires the launcher's lock. After this its helpers (which die with it) are gone.
void Stop(Launcher& l, const std::string& why) {
  warning_sink.load()("a decoder launcher (pid " + std::to_string(l.pid) + ") " + why +
                      "; the other serves, and forks its replacement");
  close(l.control);
  l.control = -1;
  l.running = false;
  // Not waited for under the lock (a launcher stuck in a fork under memory pressure would stall
  // every decode): reaped now if it is already dead, else it stays a zombie. A replacement is not
  // this process's child: init reaps it.
  kill(l.pid, SIGKILL);
  waitpid(l.pid, nullptr, WNOHANG);
}

// Requires the lock. One command, one answer (and a descriptor with a launch's answer).
Result<Answer> Exchange(Launcher& s, const Command& command, int* fd) {
  if (!s.running) return Status(ErrorCode::kInternal, "the decoder launcher is not running");
  if (send(s.control, &command, sizeof(command), MSG_NOSIGNAL) != static_cast<ssize_t>(sizeof(command))) {
    Stop(s, std::string("stopped taking commands (") + std::strerror(errno) + ")");
    return Status(ErrorCode::kInternal, "the decoder launcher stopped taking commands");
  }
  pollfd pfd{s.control, POLLIN, 0};
  int ready = 0;
  while ((ready = poll(&pfd, 1, kAnswerTimeoutMs)) < 0 && errno == EINTR) {
  }
  Answer answer{};
  msghdr msg{};
  iovec iov{&answer, sizeof(answer)};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  alignas(cmsghdr) char space[CMSG_SPACE(sizeof(int))] = {};
  msg.msg_control = space;
  msg.msg_controllen = sizeof(space);
  ssize_t n = -1;
  if (ready > 0) {
    while ((n = recvmsg(s.control, &msg, MSG_CMSG_CLOEXEC)) < 0 && errno == EINTR) {
    }
  }
  if (n != static_cast<ssize_t>(sizeof(answer)) || (command.op == Op::kEnd && answer.pid != command.pid)) {
    Stop(s, ready == 0 ? "did not answer within " + std::to_string(kAnswerTimeoutMs) + " ms" : "stopped answering");
    return Status(ErrorCode::kInternal, "the decoder launcher stopped answering");
  }
  // The first descriptor passed is the answer's; any other is closed. At this process's descriptor
  // limit the kernel drops it (MSG_CTRUNC): the caller then has a pid without a socket.
  int received = -1;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_RIGHTS) continue;
    const std::size_t count = (c->cmsg_len - CMSG_LEN(0)) / sizeof(int);
    for (std::size_t i = 0; i < count; ++i) {
      int passed = -1;
      std::memcpy(&passed, CMSG_DATA(c) + i * sizeof(int), sizeof(int));
      if (received < 0 && fd != nullptr) {
        received = passed;
      } else {
        close(passed);
      }
    }
  }
  if (fd != nullptr) *fd = received;
  return answer;
}

// Slot `k`'s launcher is gone: a running one forks a copy of itself (it has one thread) into it.
// Never two locks at once: the donor's for the fork, then the slot's for the installation.
void Replace(Launchers& st, int k) {
  for (int d = 0; d < kLaunchers; ++d) {
    if (d == k) continue;
    int fd = -1;
    pid_t pid = -1;
    {
      std::lock_guard<std::mutex> lock(st.slots[d].mu);
      Result<Answer> answer = Exchange(st.slots[d], Command{Op::kForkLauncher, 0, 0}, &fd);
      if (!answer.ok()) continue;
      if (answer->pid <= 0 || fd < 0) {
        if (fd >= 0) close(fd);
        continue;
      }
      pid = answer->pid;
    }
    std::lock_guard<std::mutex> lock(st.slots[k].mu);
    if (st.slots[k].running) {
      close(fd);  // another thread replaced it first; this copy ends when its socket closes
      return;
    }
    st.slots[k].control = fd;
    st.slots[k].pid = pid;
    st.slots[k].running = true;
    return;
  }
}

// Forks a launcher from this process (which must have one thread) into `l`.
Status ForkLauncher(Launcher& l) {
  int fds[2];
  if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, fds) != 0) {
    return Status(ErrorCode::kInternal, std::string("decoder launcher socketpair failed: ") + std::strerror(errno));
  }
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    return Status(ErrorCode::kInternal, std::string("decoder launcher fork failed: ") + std::strerror(errno));
  }
  if (pid == 0) ServeLaunches(KeepOnlySocket(fds[1]), parent);
  close(fds[1]);
  l.control = fds[0];
  l.pid = pid;
  l.running = true;
  return Status();
}

}  // namespace

void SetWarningSink(WarningSink sink) { warning_sink.store(sink != nullptr ? sink : &WarnOnStandardError); }

Status StartLauncher() {
  Launchers& st = State();
  if (LauncherRunning()) return Status(ErrorCode::kInvalidArgument, "the decoder launcher is already running");
  const int threads = ThreadsOfThisProcess();
  if (threads != 1) {
    return Status(ErrorCode::kInvalidArgument,
                  "the decoder launcher must start before any other thread (this process has " +
                      std::to_string(threads) + ")");
  }
  for (Launcher& l : st.slots) {
    std::lock_guard<std::mutex> lock(l.mu);
    if (Status s = ForkLauncher(l); !s.ok()) return s;
  }
  return Status();
}

bool LauncherRunning() {
  for (Launcher& l : State().slots) {
    std::lock_guard<std::mutex> lock(l.mu);
    if (l.running) return true;
  }
  return false;
}

std::vector<pid_t> LauncherPids() {
  std::vector<pid_t> pids;
  for (Launcher& l : State().slots) {
    std::lock_guard<std::mutex> lock(l.mu);
    if (l.running) pids.push_back(l.pid);
  }
  return pids;
}

pid_t LauncherPid() {
  const std::vector<pid_t> pids = LauncherPids();
  return pids.empty() ? -1 : pids.front();
}

Result<LaunchedHelper> LaunchHelper(std::uint32_t memory_mb) {
  Launchers& st = State();
  Status last(ErrorCode::kInternal, "no decoder launcher is running");
  for (int attempt = 0; attempt < 2 * kLaunchers; ++attempt) {
    const int k = static_cast<int>(st.next.fetch_add(1, std::memory_order_relaxed) % kLaunchers);
    Launcher& l = st.slots[k];
    {
      std::lock_guard<std::mutex> lock(l.mu);
      if (l.running) {
        int fd = -1;
        Result<Answer> answer = Exchange(l, Command{Op::kLaunch, memory_mb, 0}, &fd);
        if (answer.ok()) {
          if (answer->pid > 0 && fd < 0) {
            // Forked, but its socket did not arrive (this process is out of descriptors): end it.
            // Best effort: if that fails too, Exchange() has already stopped the broken launcher;
            // the error worth returning is the missing socket.
            (void)Exchange(l, Command{Op::kEnd, 0, answer->pid}, nullptr);
            return Status(ErrorCode::kInternal, "a decoder helper's socket did not arrive (out of descriptors?)");
          }
          if (answer->pid <= 0) {
            if (fd >= 0) close(fd);
            return Status(ErrorCode::kInternal, std::string("the decoder launcher could not fork a helper: ") +
                                                    std::strerror(answer->error));
          }
          return LaunchedHelper{answer->pid, fd, l.pid};
        }
        last = answer.status();
      }
    }
    Replace(st, k);  // it was dead or died just now: the other forks its replacement
  }
  return last;
}

Result<int> EndLaunchedHelper(pid_t pid, pid_t launcher) {
  for (Launcher& l : State().slots) {
    std::lock_guard<std::mutex> lock(l.mu);
    if (!l.running || l.pid != launcher) continue;
    Result<Answer> answer = Exchange(l, Command{Op::kEnd, 0, pid}, nullptr);
    if (!answer.ok()) return answer.status();
    if (answer->error != 0) {
      return Status(ErrorCode::kInternal, "the decoder launcher has no helper " + std::to_string(pid));
    }
    return answer->wstatus;
  }
  // Its launcher died, and took it along.
  return Status(ErrorCode::kInternal, "the decoder launcher of helper " + std::to_string(pid) + " is gone");
}

}  // namespace pointcull::sandbox
