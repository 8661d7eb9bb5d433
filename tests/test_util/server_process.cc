#include "tests/test_util/server_process.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <filesystem>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "vte/util/file_util.h"

namespace vte::testing {
namespace {

namespace fs = std::filesystem;

}  // namespace

std::string TestServerBinary() { return VTE_TEST_SERVER_BINARY; }
std::string ClientBinary() { return VTE_CLIENT_BINARY; }

std::string FreshTestDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string dir =
      absl::StrCat(::testing::TempDir(), "/serving_", info->test_suite_name(),
                   "_", info->name(), "_", getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

absl::StatusOr<std::unique_ptr<ServerProcess>> ServerProcess::Start(
    const std::string& work_dir, const std::string& config_text,
    absl::Duration timeout) {
  return StartProgram(TestServerBinary(), work_dir, config_text, timeout);
}

absl::StatusOr<std::unique_ptr<ServerProcess>> ServerProcess::StartProgram(
    const std::string& binary, const std::string& work_dir,
    const std::string& config_text, absl::Duration timeout) {
  const std::string config = work_dir + "/server.pbtxt";
  const std::string port_file = work_dir + "/ports.txt";
  std::error_code ec;
  fs::remove(port_file, ec);
  if (auto s = WriteFileAtomically(config, config_text); !s.ok()) return s;
  auto p = std::make_unique<ServerProcess>(Key());
  p->log_path_ = work_dir + "/server.log";
  std::vector<std::string> argv = {
      binary,        "--config",          config,        "--listen_address",
      "127.0.0.1:0", "--metrics_address", "127.0.0.1:0", "--port_file",
      port_file};
  // (a fixed admin port would collide between servers run side by side)
  if (!absl::StrContains(config_text, "admin_address")) {
    argv.push_back("--admin_address");
    argv.push_back("127.0.0.1:0");
  }
  auto child = ChildProcess::Start(
      argv,
      {.stdout_path = work_dir + "/server.out", .stderr_path = p->log_path_},
      port_file, timeout);
  if (!child.ok()) {
    return absl::Status(child.status().code(),
                        absl::StrCat("the server ", child.status().message()));
  }
  p->process_ = *std::move(child);
  return p;
}

ServerProcess::~ServerProcess() = default;  // ChildProcess kills and reaps

std::string ServerProcess::address() const {
  return absl::StrCat("127.0.0.1:", grpc_port());
}

std::string ServerProcess::admin_address() const {
  return absl::StrCat("127.0.0.1:", admin_port());
}

pid_t ServerProcess::pid() const { return process_ ? process_->pid() : -1; }

void ServerProcess::Signal(int signal) const {
  if (process_) process_->Signal(signal);
}

int ServerProcess::Wait(absl::Duration timeout) {
  if (!process_) return -1;
  auto code = process_->Wait(timeout);
  if (!code.ok()) process_->Kill();
  return code.value_or(-1);
}

std::string ServerProcess::Log() const {
  auto text = ReadFile(log_path_);
  return text.ok() ? *text : "";
}

CommandResult RunCommand(const std::vector<std::string>& argv,
                         absl::Duration timeout) {
  static int counter = 0;
  const std::string base =
      absl::StrCat(::testing::TempDir(), "/command_", getpid(), "_", ++counter);
  CommandResult r;
  auto code = RunToCompletion(
      argv, {.stdout_path = base + ".out", .stderr_path = base + ".err"},
      timeout);
  r.exit_code = code.value_or(-1);
  r.out = ReadFile(base + ".out").value_or("");
  r.err = ReadFile(base + ".err").value_or("");
  return r;
}

}  // namespace vte::testing
