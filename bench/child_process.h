// A server the benchmarks start as its own process: fork + exec with its
// output sent to a log file, the ports it writes to a --port_file once it
// serves, its CPU time (all threads, from /proc), and a SIGTERM stop.
#ifndef VTE_BENCH_CHILD_PROCESS_H_
#define VTE_BENCH_CHILD_PROCESS_H_

#include <sys/types.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"

namespace vte::bench {

class ChildProcess {
  struct Key {
    explicit Key() = default;
  };

 public:
  // Runs `argv` (argv[0] a path) with stdout and stderr appended to
  // `log_path`, then waits until `port_file` holds "name=value" lines
  // (returned by ports()). Fails if the program exits first or the file does
  // not appear within `timeout`; the error quotes the end of the log.
  static absl::StatusOr<std::unique_ptr<ChildProcess>> Start(
      const std::vector<std::string>& argv, const std::string& log_path,
      const std::string& port_file, absl::Duration timeout);
  // SIGTERM, then SIGKILL if it has not exited within 15 s.
  ~ChildProcess();

  pid_t pid() const { return pid_; }
  // e.g. ports().at("grpc_port")
  const std::map<std::string, int>& ports() const { return ports_; }
  bool alive() const;
  // User + system CPU seconds of every thread so far (10 ms resolution).
  absl::StatusOr<double> CpuSeconds() const;
  // The last `bytes` of the log.
  std::string LogTail(size_t bytes = 2000) const;

  // Use Start.
  explicit ChildProcess(Key) {}

 private:
  pid_t pid_ = -1;
  std::string log_path_;
  std::map<std::string, int> ports_;
};

// Spawns `argv` with its output appended to `log_path` and waits for it to
// exit: its exit code, or an error if it was killed or outlived `timeout`.
absl::StatusOr<int> RunToCompletion(const std::vector<std::string>& argv,
                                    const std::string& log_path,
                                    absl::Duration timeout);

// The 1-minute load average (/proc/loadavg), or -1.
double LoadAverage1();

}  // namespace vte::bench

#endif  // VTE_BENCH_CHILD_PROCESS_H_
