#include "tests/test_util/server_process.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "tests/test_util/wait_until.h"
#include "vte/util/file_util.h"

namespace vte::testing {
namespace {

namespace fs = std::filesystem;

// fork + exec with stdout/stderr sent to files; returns the pid.
pid_t Spawn(const std::vector<std::string>& argv, const std::string& out_path,
            const std::string& err_path) {
  pid_t pid = fork();
  if (pid != 0) return pid;
  int out = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  int err = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (out < 0 || err < 0) _exit(126);
  dup2(out, STDOUT_FILENO);
  dup2(err, STDERR_FILENO);
  int null = open("/dev/null", O_RDONLY);
  if (null >= 0) dup2(null, STDIN_FILENO);
  std::vector<char*> args;
  for (const std::string& a : argv)
    args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  execv(args[0], args.data());
  _exit(127);
}

// waitpid with a timeout: the exit code, 128+signal, or -1 if still running.
int WaitFor(pid_t pid, absl::Duration timeout) {
  int code = -1;
  WaitUntil(
      [&] {
        int status = 0;
        const pid_t r = waitpid(pid, &status, WNOHANG);
        if (r == pid) {
          if (WIFEXITED(status)) code = WEXITSTATUS(status);
          if (WIFSIGNALED(status)) code = 128 + WTERMSIG(status);
        }
        return r != 0;  // exited, or not a child to wait for
      },
      timeout);
  return code;
}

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
  p->pid_ = Spawn(argv, work_dir + "/server.out", p->log_path_);
  // serving once the port file is there (written atomically), or dead
  const bool settled = WaitUntil(
      [&] {
        if (auto text = ReadFile(port_file); text.ok()) {
          for (absl::string_view line : absl::StrSplit(*text, '\n')) {
            std::pair<absl::string_view, absl::string_view> kv =
                absl::StrSplit(line, '=');
            int v = 0;
            if (!absl::SimpleAtoi(kv.second, &v)) continue;
            if (kv.first == "grpc_port") p->grpc_port_ = v;
            if (kv.first == "metrics_port") p->metrics_port_ = v;
            if (kv.first == "admin_port") p->admin_port_ = v;
          }
          return true;
        }
        int status = 0;
        if (waitpid(p->pid_, &status, WNOHANG) == p->pid_) p->pid_ = -1;
        return p->pid_ < 0;
      },
      timeout);
  if (p->pid_ < 0) {
    return absl::InternalError(
        absl::StrCat("the server exited at start-up:\n", p->Log()));
  }
  if (!settled) {
    return absl::DeadlineExceededError(
        absl::StrCat("the server did not start:\n", p->Log()));
  }
  return p;
}

ServerProcess::~ServerProcess() {
  if (pid_ > 0) {
    kill(pid_, SIGKILL);
    WaitFor(pid_, absl::Seconds(10));
  }
}

std::string ServerProcess::address() const {
  return absl::StrCat("127.0.0.1:", grpc_port_);
}

std::string ServerProcess::admin_address() const {
  return absl::StrCat("127.0.0.1:", admin_port_);
}

void ServerProcess::Signal(int signal) const {
  if (pid_ > 0) kill(pid_, signal);
}

int ServerProcess::Wait(absl::Duration timeout) {
  if (pid_ <= 0) return -1;
  int code = WaitFor(pid_, timeout);
  if (code == -1) {
    kill(pid_, SIGKILL);
    WaitFor(pid_, absl::Seconds(10));
  }
  pid_ = -1;
  return code;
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
  pid_t pid = Spawn(argv, base + ".out", base + ".err");
  r.exit_code = WaitFor(pid, timeout);
  if (r.exit_code == -1) {
    kill(pid, SIGKILL);
    WaitFor(pid, absl::Seconds(10));
  }
  r.out = ReadFile(base + ".out").value_or("");
  r.err = ReadFile(base + ".err").value_or("");
  return r;
}

absl::StatusOr<std::string> HttpGet(int port, const std::string& path) {
  int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return absl::InternalError("socket");
  sockaddr_in addr = {};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    close(fd);
    return absl::UnavailableError(
        absl::StrCat("connect to port ", port, ": ", strerror(errno)));
  }
  const std::string request =
      absl::StrCat("GET ", path, " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n");
  if (write(fd, request.data(), request.size()) !=
      static_cast<ssize_t>(request.size())) {
    close(fd);
    return absl::InternalError("write");
  }
  std::string response;
  char buf[8192];
  ssize_t n;
  while ((n = read(fd, buf, sizeof(buf))) > 0) response.append(buf, n);
  close(fd);
  size_t body = response.find("\r\n\r\n");
  if (response.rfind("HTTP/1.", 0) != 0 || body == std::string::npos) {
    return absl::InternalError(
        absl::StrCat("not an HTTP response: ", response.substr(0, 200)));
  }
  if (response.find(" 200 ") == std::string::npos ||
      response.find(" 200 ") > response.find("\r\n")) {
    return absl::InternalError(
        absl::StrCat("HTTP error: ", response.substr(0, body)));
  }
  return response.substr(body + 4);
}

}  // namespace vte::testing
