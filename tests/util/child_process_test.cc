// ChildProcess and HttpGet against real programs: /bin/sh scripts that exit,
// write a port file, ignore or obey SIGTERM, and a one-shot HTTP answer.
#include "vte/util/child_process.h"

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <thread>

#include "absl/strings/str_cat.h"
#include "tests/test_util/status_matchers.h"
#include "vte/util/file_util.h"
#include "vte/util/http_get.h"

namespace vte {
namespace {

using ::vte::testing::StatusIs;

std::string Dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string dir = absl::StrCat(::testing::TempDir(), "/child_",
                                       info->name(), "_", getpid());
  EXPECT_TRUE(MakeDirectories(dir).ok());
  return dir;
}

ChildProcess::Output Log(const std::string& dir) {
  return {.stdout_path = dir + "/out", .stderr_path = dir + "/err"};
}

TEST(ChildProcessTest, WaitReturnsTheExitCodeAndOutputGoesToFiles) {
  const std::string dir = Dir();
  auto p = ChildProcess::Spawn(
      {"/bin/sh", "-c", "echo hello; echo oops >&2; exit 3"}, Log(dir));
  ASSERT_TRUE(p.ok()) << p.status();
  auto code = (*p)->Wait(absl::Seconds(30));
  ASSERT_TRUE(code.ok()) << code.status();
  EXPECT_EQ(*code, 3);
  EXPECT_EQ(ReadFile(dir + "/out").value_or(""), "hello\n");
  EXPECT_EQ((*p)->LogTail(), "oops\n");
  EXPECT_FALSE((*p)->alive());
}

TEST(ChildProcessTest, MissingProgramExitsWith127) {
  auto code =
      RunToCompletion({"/nonexistent/program"}, Log(Dir()), absl::Seconds(30));
  ASSERT_TRUE(code.ok()) << code.status();
  EXPECT_EQ(*code, 127);
  EXPECT_THAT(ChildProcess::Spawn({}, Log(Dir())).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, ""));
}

TEST(ChildProcessTest, StartReadsThePortFile) {
  const std::string dir = Dir();
  const std::string ports = dir + "/ports";
  auto p = ChildProcess::Start(
      {"/bin/sh", "-c",
       absl::StrCat("printf 'grpc_port=1234\\nname=x\\n' > ", ports,
                    ".tmp && mv ", ports, ".tmp ", ports, " && exec sleep 60")},
      Log(dir), ports, absl::Seconds(30));
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ((*p)->port("grpc_port"), 1234);
  EXPECT_EQ((*p)->port("name"), 0);  // not an integer
  EXPECT_TRUE((*p)->alive());
  EXPECT_EQ((*p)->Stop(absl::Seconds(10)), 128 + SIGTERM);
  EXPECT_FALSE((*p)->alive());
}

TEST(ChildProcessTest, StartFailsWhenTheProgramExitsFirstQuotingItsLog) {
  const std::string dir = Dir();
  auto p = ChildProcess::Start({"/bin/sh", "-c", "echo bad config >&2; exit 2"},
                               Log(dir), dir + "/ports", absl::Seconds(30));
  EXPECT_THAT(p.status(), StatusIs(absl::StatusCode::kInternal, "bad config"));
  EXPECT_THAT(p.status(), StatusIs(absl::StatusCode::kInternal, "exit code 2"));
}

TEST(ChildProcessTest, StopKillsAProgramThatIgnoresSigterm) {
  const std::string dir = Dir();
  const std::string ports = dir + "/ports";
  auto p = ChildProcess::Start({"/bin/sh", "-c",
                                absl::StrCat("trap '' TERM; echo a=1 > ", ports,
                                             "; while :; do sleep 1; done")},
                               Log(dir), ports, absl::Seconds(30));
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_THAT((*p)->Wait(absl::Milliseconds(50)).status(),
              StatusIs(absl::StatusCode::kDeadlineExceeded, ""));
  EXPECT_EQ((*p)->Stop(absl::Milliseconds(200)), 128 + SIGKILL);
}

TEST(ChildProcessTest, CpuSecondsOfARunningChild) {
  const std::string dir = Dir();
  auto p = ChildProcess::Spawn({"/bin/sh", "-c", "sleep 60"}, Log(dir));
  ASSERT_TRUE(p.ok());
  auto cpu = (*p)->CpuSeconds();
  ASSERT_TRUE(cpu.ok()) << cpu.status();
  EXPECT_GE(*cpu, 0.0);
}

// A listener on an ephemeral loopback port answering one connection.
class OneShotHttp {
 public:
  explicit OneShotHttp(std::string answer) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr = {};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
    socklen_t len = sizeof(addr);
    getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    listen(fd_, 1);
    thread_ = std::thread([this, answer] {
      const int c = accept(fd_, nullptr, nullptr);
      char buf[1024];
      (void)!read(c, buf, sizeof(buf));
      (void)!write(c, answer.data(), answer.size());
      close(c);
    });
  }
  ~OneShotHttp() {
    thread_.join();
    close(fd_);
  }
  int port() const { return port_; }

 private:
  int fd_ = -1, port_ = 0;
  std::thread thread_;
};

TEST(HttpGetTest, ReturnsTheBodyOfA200) {
  OneShotHttp server(
      "HTTP/1.0 200 OK\r\nContent-Type: text/plain\r\n\r\nup 1\n");
  auto body = HttpGet(server.port(), "/metrics");
  ASSERT_TRUE(body.ok()) << body.status();
  EXPECT_EQ(*body, "up 1\n");
}

TEST(HttpGetTest, RefusesOtherStatusesAndNonHttp) {
  {
    OneShotHttp server("HTTP/1.0 404 Not Found\r\n\r\nno");
    EXPECT_THAT(HttpGet(server.port(), "/x").status(),
                StatusIs(absl::StatusCode::kInternal, ""));
  }
  {
    OneShotHttp server("hello");
    EXPECT_THAT(HttpGet(server.port(), "/x").status(),
                StatusIs(absl::StatusCode::kInternal, ""));
  }
}

TEST(HttpGetTest, NothingListeningIsUnavailable) {
  int port;
  {
    OneShotHttp server("HTTP/1.0 200 OK\r\n\r\n");
    port = server.port();
    ASSERT_TRUE(HttpGet(port, "/").ok());
  }
  EXPECT_THAT(HttpGet(port, "/").status(),
              StatusIs(absl::StatusCode::kUnavailable, ""));
}

}  // namespace
}  // namespace vte
