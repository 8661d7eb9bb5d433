// Runs real processes for the end-to-end tests: vte-server-test on an
// ephemeral loopback port (found through --port_file) and vte-client
// commands, on vte::ChildProcess; HttpGet (vte/util/http_get.h) reads the
// metrics endpoint.
#ifndef VTE_TESTS_TEST_UTIL_SERVER_PROCESS_H_
#define VTE_TESTS_TEST_UTIL_SERVER_PROCESS_H_

#include <sys/types.h>

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "vte/util/child_process.h"
#include "vte/util/http_get.h"

namespace vte::testing {

// Where the test binaries are (compile definitions from CMake).
std::string TestServerBinary();
std::string ClientBinary();

class ServerProcess {
  struct Key {
    explicit Key() = default;
  };

 public:
  // Starts `TestServerBinary()` with `config_text` (a ServerConfig; its
  // listen and metrics addresses are overridden to 127.0.0.1:0, and so is
  // its admin address unless `config_text` sets admin_address) and waits
  // until it serves. The server's stderr goes to <work_dir>/server.log.
  static absl::StatusOr<std::unique_ptr<ServerProcess>> Start(
      const std::string& work_dir, const std::string& config_text,
      absl::Duration timeout = absl::Seconds(60));
  // The same with another server program taking vte-server's flags (the
  // real vte-server, which loads bundles through vte::LoadBundle).
  static absl::StatusOr<std::unique_ptr<ServerProcess>> StartProgram(
      const std::string& binary, const std::string& work_dir,
      const std::string& config_text,
      absl::Duration timeout = absl::Seconds(60));
  ~ServerProcess();  // SIGKILL if still running

  std::string address() const;  // "127.0.0.1:<grpc port>"
  // "127.0.0.1:<admin port>", the admin listener (ReloadModels) when it
  // listens on a loopback port.
  std::string admin_address() const;
  int grpc_port() const { return process_->port("grpc_port"); }
  int metrics_port() const { return process_->port("metrics_port"); }
  int admin_port() const { return process_->port("admin_port"); }
  pid_t pid() const;

  void Signal(int signal) const;
  // The exit code, or -1 if it did not exit in time (then it is killed).
  int Wait(absl::Duration timeout);
  std::string Log() const;

  // Use Start.
  explicit ServerProcess(Key) {}

 private:
  std::unique_ptr<ChildProcess> process_;
  std::string log_path_;
};

struct CommandResult {
  int exit_code = -1;
  std::string out, err;
};
// Runs `argv` to completion (stdout and stderr captured).
CommandResult RunCommand(const std::vector<std::string>& argv,
                         absl::Duration timeout = absl::Seconds(120));

using ::vte::HttpGet;

// A fresh folder under the test temp dir, named after the running test.
std::string FreshTestDir();

}  // namespace vte::testing

#endif  // VTE_TESTS_TEST_UTIL_SERVER_PROCESS_H_
