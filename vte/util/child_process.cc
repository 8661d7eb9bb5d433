#include "vte/util/child_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "vte/util/file_util.h"

namespace vte {
namespace {

// Polls `done` until it holds or `timeout` passes: 1 ms at first, doubling
// to 20 ms, so a quick child costs no fixed wait.
template <typename F>
bool PollUntil(F done, absl::Duration timeout) {
  const absl::Time deadline = absl::Now() + timeout;
  absl::Duration poll = absl::Milliseconds(1);
  while (true) {
    if (done()) return true;
    const absl::Time now = absl::Now();
    if (now >= deadline) return false;
    absl::SleepFor(std::min(poll, deadline - now));
    poll = std::min(2 * poll, absl::Milliseconds(20));
  }
}

int ExitCode(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

std::string Tail(const std::string& path, size_t bytes) {
  std::string text = ReadFile(path).value_or("");
  return text.size() > bytes ? text.substr(text.size() - bytes) : text;
}

}  // namespace

absl::StatusOr<std::unique_ptr<ChildProcess>> ChildProcess::Spawn(
    const std::vector<std::string>& argv, const Output& output) {
  if (argv.empty()) return absl::InvalidArgumentError("argv: empty");
  // everything the child needs is prepared before fork (only
  // async-signal-safe calls between fork and exec)
  std::vector<char*> args;
  for (const std::string& a : argv)
    args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const int flags = O_WRONLY | O_CREAT | (output.append ? O_APPEND : O_TRUNC);
  const int out = open(output.stdout_path.c_str(), flags, 0644);
  const int err = output.stderr_path == output.stdout_path
                      ? out
                      : open(output.stderr_path.c_str(), flags, 0644);
  const int null = open("/dev/null", O_RDONLY);
  if (out < 0 || err < 0 || null < 0) {
    for (int fd : {out, err, null})
      if (fd >= 0) close(fd);
    return absl::InternalError(absl::StrCat("cannot open the log files ",
                                            output.stdout_path, " and ",
                                            output.stderr_path));
  }
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out, STDOUT_FILENO);
    dup2(err, STDERR_FILENO);
    dup2(null, STDIN_FILENO);
    execv(args[0], args.data());
    _exit(127);
  }
  close(out);
  if (err != out) close(err);
  close(null);
  if (pid < 0) return absl::InternalError(absl::StrCat("fork: ", argv[0]));
  auto p = std::make_unique<ChildProcess>(Key());
  p->pid_ = pid;
  p->stderr_path_ = output.stderr_path;
  return p;
}

absl::StatusOr<std::unique_ptr<ChildProcess>> ChildProcess::Start(
    const std::vector<std::string>& argv, const Output& output,
    const std::string& port_file, absl::Duration timeout) {
  std::remove(port_file.c_str());
  auto p = Spawn(argv, output);
  if (!p.ok()) return p.status();
  if (auto s = (*p)->AwaitPortFile(port_file, timeout); !s.ok()) {
    return absl::Status(s.code(), absl::StrCat(argv[0], ": ", s.message()));
  }
  return p;
}

ChildProcess::~ChildProcess() { Kill(); }

absl::Status ChildProcess::AwaitPortFile(const std::string& port_file,
                                         absl::Duration timeout) {
  int status = 0;
  bool exited = false;
  const bool settled = PollUntil(
      [&] {
        if (auto text = ReadFile(port_file); text.ok()) {
          for (absl::string_view line : absl::StrSplit(*text, '\n')) {
            std::pair<absl::string_view, absl::string_view> kv =
                absl::StrSplit(line, absl::MaxSplits('=', 1));
            int v = 0;
            if (absl::SimpleAtoi(kv.second, &v))
              ports_[std::string(kv.first)] = v;
          }
          return true;
        }
        exited = pid_ > 0 && waitpid(pid_, &status, WNOHANG) == pid_;
        return exited;
      },
      timeout);
  if (exited) {
    pid_ = -1;
    return absl::InternalError(absl::StrCat("stopped at start-up (exit code ",
                                            ExitCode(status), "):\n",
                                            LogTail()));
  }
  if (!settled) {
    return absl::DeadlineExceededError(
        absl::StrCat("did not serve within ", absl::FormatDuration(timeout),
                     ":\n", LogTail()));
  }
  return absl::OkStatus();
}

int ChildProcess::port(const std::string& name) const {
  auto it = ports_.find(name);
  return it == ports_.end() ? 0 : it->second;
}

bool ChildProcess::alive() const {
  if (pid_ <= 0) return false;
  // WNOWAIT: look without reaping, so that the pid stays ours
  siginfo_t info = {};
  if (waitid(P_PID, pid_, &info, WEXITED | WNOHANG | WNOWAIT) != 0)
    return false;
  return info.si_pid == 0;
}

void ChildProcess::Signal(int signal) const {
  if (pid_ > 0) kill(pid_, signal);
}

absl::StatusOr<int> ChildProcess::Wait(absl::Duration timeout) {
  if (pid_ <= 0) return absl::FailedPreconditionError("no child to wait for");
  int status = 0;
  const bool exited = PollUntil(
      [&] { return waitpid(pid_, &status, WNOHANG) == pid_; }, timeout);
  if (!exited) {
    return absl::DeadlineExceededError(absl::StrCat(
        "pid ", pid_, " still runs after ", absl::FormatDuration(timeout)));
  }
  pid_ = -1;
  return ExitCode(status);
}

int ChildProcess::Stop(absl::Duration grace) {
  if (pid_ <= 0) return -1;
  Signal(SIGTERM);
  if (auto code = Wait(grace); code.ok()) return *code;
  Signal(SIGKILL);
  int status = 0;
  waitpid(pid_, &status, 0);
  pid_ = -1;
  return ExitCode(status);
}

void ChildProcess::Kill() {
  if (pid_ <= 0) return;
  kill(pid_, SIGKILL);
  int status = 0;
  waitpid(pid_, &status, 0);
  pid_ = -1;
}

absl::StatusOr<double> ChildProcess::CpuSeconds() const {
  auto stat = ReadFile(absl::StrCat("/proc/", pid_, "/stat"));
  if (!stat.ok()) return stat.status();
  // fields after the parenthesised command name: state is field 3, utime
  // and stime are fields 14 and 15
  const size_t close = stat->rfind(')');
  if (close == std::string::npos) return absl::InternalError("bad /proc stat");
  std::vector<std::string> f =
      absl::StrSplit(stat->substr(close + 2), ' ', absl::SkipEmpty());
  int64_t utime = 0, stime = 0;
  if (f.size() < 13 || !absl::SimpleAtoi(f[11], &utime) ||
      !absl::SimpleAtoi(f[12], &stime)) {
    return absl::InternalError("bad /proc stat");
  }
  return static_cast<double>(utime + stime) / sysconf(_SC_CLK_TCK);
}

std::string ChildProcess::LogTail(size_t bytes) const {
  return Tail(stderr_path_, bytes);
}

absl::StatusOr<int> RunToCompletion(const std::vector<std::string>& argv,
                                    const ChildProcess::Output& output,
                                    absl::Duration timeout) {
  auto p = ChildProcess::Spawn(argv, output);
  if (!p.ok()) return p.status();
  auto code = (*p)->Wait(timeout);
  if (!code.ok()) {
    (*p)->Kill();
    return absl::DeadlineExceededError(absl::StrCat(
        argv[0], " did not finish within ", absl::FormatDuration(timeout)));
  }
  return code;
}

}  // namespace vte
