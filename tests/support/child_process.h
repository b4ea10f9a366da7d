#ifndef POINTCULL_TESTS_SUPPORT_CHILD_PROCESS_H_
#define POINTCULL_TESTS_SUPPORT_CHILD_PROCESS_H_

// A program the tests start and always stop: pointcull-server replicas, Prometheus, nginx.

#include <sys/types.h>

#include <chrono>
#include <string>
#include <vector>

namespace pointcull::testing {

class ChildProcess {
 public:
  /// Starts `binary` with `args`; stdout and stderr go to `log_path` when given (else inherited).
  ChildProcess(const std::string& binary, std::vector<std::string> args, const std::string& log_path = "");
  /// SIGKILLs the child if it still runs, and reaps it.
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool started() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }
  bool running();
  void Signal(int sig);
  /// Exit code (128 + signal when killed), or -1 if it has not exited within `timeout`.
  int WaitExit(std::chrono::milliseconds timeout);

 private:
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = 0;
};

/// The whole content of a file ("" when it cannot be read): logs, configs, PEM files.
std::string ReadFile(const std::string& path);
/// A unique path in the temp directory (not created).
std::string TempPath(const std::string& name);
/// Waits until `path` holds a positive integer (a port file); 0 after `timeout`.
int WaitForPortFile(const std::string& path, std::chrono::milliseconds timeout = std::chrono::seconds(10));

}  // namespace pointcull::testing

#endif  // POINTCULL_TESTS_SUPPORT_CHILD_PROCESS_H_
