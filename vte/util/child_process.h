// A program run as a child process, for the tools that drive real servers:
// the end-to-end tests and the serving benchmark. fork + exec, output to
// files, a `--port_file` the program writes once it serves, signals, bounded
// waits and its CPU time.
//
// Threading: one owner; not thread-safe. Ownership: the object owns the
// child; destroying it kills (SIGKILL) and reaps a child still running, so
// no test or benchmark leaves a process behind. Errors: absl::Status, with
// the end of the child's log quoted where that explains them.
#ifndef VTE_UTIL_CHILD_PROCESS_H_
#define VTE_UTIL_CHILD_PROCESS_H_

#include <sys/types.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"

namespace vte {

class ChildProcess {
  struct Key {
    explicit Key() = default;
  };

 public:
  // Where the child's output goes: stdout and stderr to files (the same path
  // for one log), truncated or appended; stdin is /dev/null.
  struct Output {
    std::string stdout_path;
    std::string stderr_path;
    bool append = false;
  };

  // Starts `argv` (argv[0] a path). InvalidArgument for an empty argv,
  // Internal when the log files cannot be opened or fork fails; a program
  // that cannot be executed exits with code 127.
  static absl::StatusOr<std::unique_ptr<ChildProcess>> Spawn(
      const std::vector<std::string>& argv, const Output& output);
  // Spawn, then AwaitPortFile: the program writes `port_file` (atomically)
  // once it serves.
  static absl::StatusOr<std::unique_ptr<ChildProcess>> Start(
      const std::vector<std::string>& argv, const Output& output,
      const std::string& port_file, absl::Duration timeout);
  ~ChildProcess();

  // Waits until `port_file` exists and keeps its "name=value" lines with an
  // integer value (ports()). Internal if the program exits first,
  // DeadlineExceeded after `timeout`; both quote the end of its stderr.
  absl::Status AwaitPortFile(const std::string& port_file,
                             absl::Duration timeout);
  // e.g. ports().at("grpc_port")
  const std::map<std::string, int>& ports() const { return ports_; }
  int port(const std::string& name) const;  // 0 when not written

  pid_t pid() const { return pid_; }
  // Whether it is still running (looks without reaping).
  bool alive() const;
  void Signal(int signal) const;
  // Its exit code (128 + the signal when a signal ended it), once it has
  // exited; DeadlineExceeded if it still runs after `timeout`.
  absl::StatusOr<int> Wait(absl::Duration timeout);
  // SIGTERM, then SIGKILL if it has not exited within `grace`; its exit code
  // as Wait's (or -1 if it was already reaped).
  int Stop(absl::Duration grace);
  // SIGKILL and reap.
  void Kill();

  // User + system CPU seconds of every thread so far (10 ms resolution).
  absl::StatusOr<double> CpuSeconds() const;
  // The last `bytes` of its stderr file.
  std::string LogTail(size_t bytes = 2000) const;

  // Use Spawn or Start.
  explicit ChildProcess(Key) {}

 private:
  pid_t pid_ = -1;
  std::string stderr_path_;
  std::map<std::string, int> ports_;
};

// Runs `argv` to completion with `output`: its exit code as Wait's;
// DeadlineExceeded (after SIGKILL) if it outlives `timeout`.
absl::StatusOr<int> RunToCompletion(const std::vector<std::string>& argv,
                                    const ChildProcess::Output& output,
                                    absl::Duration timeout);

}  // namespace vte

#endif  // VTE_UTIL_CHILD_PROCESS_H_
