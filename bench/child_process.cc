#include "bench/child_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "vte/util/file_util.h"

namespace vte::bench {
namespace {

pid_t Spawn(const std::vector<std::string>& argv, const std::string& log_path) {
  // everything the child needs is prepared before fork (only
  // async-signal-safe calls between fork and exec)
  std::vector<char*> args;
  for (const std::string& a : argv)
    args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const int log = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (log < 0) return -1;
  pid_t pid = fork();
  if (pid == 0) {
    dup2(log, STDOUT_FILENO);
    dup2(log, STDERR_FILENO);
    int null = open("/dev/null", O_RDONLY);
    if (null >= 0) dup2(null, STDIN_FILENO);
    execv(args[0], args.data());
    _exit(127);
  }
  close(log);
  return pid;
}

// Whether `pid` has exited; if so it is reaped and `*status` filled.
bool Reaped(pid_t pid, int* status) {
  return waitpid(pid, status, WNOHANG) == pid;
}

std::string DescribeExit(int status) {
  if (WIFEXITED(status)) return absl::StrCat("exit code ", WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return absl::StrCat("signal ", WTERMSIG(status));
  return "stopped";
}

std::string Tail(const std::string& path, size_t bytes) {
  std::string text = ReadFile(path).value_or("");
  return text.size() > bytes ? text.substr(text.size() - bytes) : text;
}

}  // namespace

absl::StatusOr<std::unique_ptr<ChildProcess>> ChildProcess::Start(
    const std::vector<std::string>& argv, const std::string& log_path,
    const std::string& port_file, absl::Duration timeout) {
  if (argv.empty()) return absl::InvalidArgumentError("argv: empty");
  std::remove(port_file.c_str());
  auto p = std::make_unique<ChildProcess>(Key());
  p->log_path_ = log_path;
  p->pid_ = Spawn(argv, log_path);
  if (p->pid_ < 0) {
    return absl::InternalError(
        absl::StrCat("cannot start ", argv[0], " (log file ", log_path, ")"));
  }
  const absl::Time until = absl::Now() + timeout;
  while (absl::Now() < until) {
    if (auto text = ReadFile(port_file); text.ok()) {
      for (absl::string_view line : absl::StrSplit(*text, '\n')) {
        std::pair<absl::string_view, absl::string_view> kv =
            absl::StrSplit(line, '=');
        int v = 0;
        if (absl::SimpleAtoi(kv.second, &v))
          p->ports_[std::string(kv.first)] = v;
      }
      return p;
    }
    int status = 0;
    if (Reaped(p->pid_, &status)) {
      p->pid_ = -1;
      return absl::InternalError(absl::StrCat(argv[0], " stopped at start-up (",
                                              DescribeExit(status), "):\n",
                                              Tail(log_path, 2000)));
    }
    absl::SleepFor(absl::Milliseconds(20));
  }
  return absl::DeadlineExceededError(
      absl::StrCat(argv[0], " did not serve within ",
                   absl::FormatDuration(timeout), ":\n", Tail(log_path, 2000)));
}

ChildProcess::~ChildProcess() {
  if (pid_ <= 0) return;
  kill(pid_, SIGTERM);
  const absl::Time until = absl::Now() + absl::Seconds(15);
  int status = 0;
  while (absl::Now() < until) {
    if (Reaped(pid_, &status)) return;
    absl::SleepFor(absl::Milliseconds(20));
  }
  kill(pid_, SIGKILL);
  waitpid(pid_, &status, 0);
}

bool ChildProcess::alive() const {
  if (pid_ <= 0) return false;
  // WNOWAIT: look without reaping, so that the pid stays ours
  siginfo_t info = {};
  if (waitid(P_PID, pid_, &info, WEXITED | WNOHANG | WNOWAIT) != 0)
    return false;
  return info.si_pid == 0;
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
  return Tail(log_path_, bytes);
}

absl::StatusOr<int> RunToCompletion(const std::vector<std::string>& argv,
                                    const std::string& log_path,
                                    absl::Duration timeout) {
  pid_t pid = Spawn(argv, log_path);
  if (pid < 0)
    return absl::InternalError(absl::StrCat("cannot start ", argv[0]));
  const absl::Time until = absl::Now() + timeout;
  int status = 0;
  while (!Reaped(pid, &status)) {
    if (absl::Now() >= until) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return absl::DeadlineExceededError(absl::StrCat(
          argv[0], " did not finish within ", absl::FormatDuration(timeout)));
    }
    absl::SleepFor(absl::Milliseconds(20));
  }
  if (!WIFEXITED(status)) {
    return absl::InternalError(absl::StrCat(argv[0], ": ", DescribeExit(status),
                                            "\n", Tail(log_path, 2000)));
  }
  return WEXITSTATUS(status);
}

double LoadAverage1() {
  std::ifstream f("/proc/loadavg");
  double load = -1;
  if (!(f >> load)) return -1;
  return load;
}

}  // namespace vte::bench
