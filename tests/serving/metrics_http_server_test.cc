// The /metrics endpoint over real loopback sockets: answers, concurrent
// scrapes beside idle and slow clients, the idle timeout, the per-request
// deadline and the connection limit.
#include "vte/serving/metrics_http_server.h"

#include <arpa/inet.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <prometheus/counter.h>
#include <sys/socket.h>
#include <unistd.h>

#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "tests/test_util/status_matchers.h"

namespace vte::serving {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;
using ::vte::testing::IsOk;

// A loopback TCP connection to the server; closed on destruction.
class Connection {
 public:
  explicit Connection(int port) : fd_(socket(AF_INET, SOCK_STREAM, 0)) {
    sockaddr_in addr = {};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = fd_ >= 0 && connect(fd_, reinterpret_cast<sockaddr*>(&addr),
                                     sizeof(addr)) == 0;
  }
  ~Connection() {
    if (fd_ >= 0) close(fd_);
  }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  bool connected() const { return connected_; }
  bool Send(const std::string& text) {
    return send(fd_, text.data(), text.size(), MSG_NOSIGNAL) ==
           static_cast<ssize_t>(text.size());
  }
  // Reads until the server closes the connection or `deadline` passes;
  // returns whether it closed, with what it sent in `received`.
  bool ReadUntilClosed(absl::Time deadline, std::string* received = nullptr) {
    char buf[4096];
    while (true) {
      const absl::Duration left = deadline - absl::Now();
      if (left <= absl::ZeroDuration()) return false;
      pollfd p = {fd_, POLLIN, 0};
      const int ready = poll(&p, 1, absl::ToInt64Milliseconds(left) + 1);
      if (ready < 0) return false;
      if (ready == 0) continue;
      const ssize_t n = recv(fd_, buf, sizeof(buf), 0);
      if (n <= 0) return true;  // closed (or reset) by the server
      if (received != nullptr) received->append(buf, static_cast<size_t>(n));
    }
  }

 private:
  int fd_;
  bool connected_ = false;
};

// One request on a fresh connection, answered by `deadline`; the whole
// response, or "" when it did not come in time.
std::string Fetch(int port, const std::string& request, absl::Time deadline) {
  Connection c(port);
  if (!c.connected() || !c.Send(request)) return "";
  std::string response;
  return c.ReadUntilClosed(deadline, &response) ? response : "";
}

std::string Get(const std::string& path) {
  return absl::StrCat("GET ", path, " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
}

class MetricsHttpServerTest : public ::testing::Test {
 protected:
  MetricsHttpServerTest()
      : registry_(std::make_shared<prometheus::Registry>()) {
    prometheus::BuildCounter()
        .Name("vte_test_scrapes_total")
        .Help("a counter for the test")
        .Register(*registry_)
        .Add({})
        .Increment(3);
  }

  std::unique_ptr<MetricsHttpServer> Start(
      MetricsHttpServer::Limits limits = MetricsHttpServer::Limits()) {
    auto server = MetricsHttpServer::Start("127.0.0.1:0", registry_, limits);
    EXPECT_THAT(server, IsOk());
    return server.ok() ? *std::move(server) : nullptr;
  }

  std::shared_ptr<prometheus::Registry> registry_;
};

TEST_F(MetricsHttpServerTest, AnswersMetricsAndRefusesOtherPathsAndMethods) {
  auto server = Start();
  ASSERT_NE(server, nullptr);
  const int port = server->port();
  const absl::Time deadline = absl::Now() + absl::Seconds(10);
  const std::string metrics = Fetch(port, Get("/metrics"), deadline);
  EXPECT_THAT(metrics, StartsWith("HTTP/1.1 200"));
  EXPECT_THAT(metrics, HasSubstr("text/plain; version=0.0.4"));
  EXPECT_THAT(metrics, HasSubstr("\nvte_test_scrapes_total 3"));
  EXPECT_THAT(Fetch(port, Get("/metrics?name=x"), deadline),
              HasSubstr("vte_test_scrapes_total 3"));
  EXPECT_THAT(Fetch(port, Get("/"), deadline), StartsWith("HTTP/1.1 404"));
  EXPECT_THAT(Fetch(port,
                    "POST /metrics HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                    "Content-Length: 0\r\n\r\n",
                    deadline),
              StartsWith("HTTP/1.1 405"));
  // HTTP/1.0, as the test helpers and curl -0 send it
  EXPECT_THAT(Fetch(port, "GET /metrics HTTP/1.0\r\n\r\n", deadline),
              HasSubstr("vte_test_scrapes_total 3"));
}

TEST_F(MetricsHttpServerTest, ScrapesAnswerWhileIdleAndSlowClientsHoldOn) {
  auto server = Start();
  ASSERT_NE(server, nullptr);
  const int port = server->port();
  std::vector<std::unique_ptr<Connection>> idle, slow;
  for (int i = 0; i < 10; ++i) {
    idle.push_back(std::make_unique<Connection>(port));
    ASSERT_TRUE(idle.back()->connected());
  }
  for (int i = 0; i < 2; ++i) {
    slow.push_back(std::make_unique<Connection>(port));
    ASSERT_TRUE(slow.back()->connected());
    ASSERT_TRUE(slow.back()->Send("GET /metrics HTTP/1.1\r\nHost: x\r\n"));
  }
  // the slow clients send one more header line every 1.5 s
  std::mutex mu;
  std::condition_variable stop_cv;
  bool stop = false;
  int lines_sent = 0;
  std::thread trickle([&] {
    std::unique_lock<std::mutex> lock(mu);
    while (!stop_cv.wait_for(lock, std::chrono::milliseconds(1500),
                             [&] { return stop; })) {
      for (auto& c : slow)
        c->Send(absl::StrCat("X-Line: ", lines_sent, "\r\n"));
      ++lines_sent;
    }
  });
  // scrapes before and after the slow clients' next line, each within 1 s
  int scrapes = 0;
  while (true) {
    {
      std::lock_guard<std::mutex> lock(mu);
      if (lines_sent >= 1 && scrapes >= 2) break;
    }
    const absl::Time start = absl::Now();
    const std::string answer =
        Fetch(port, Get("/metrics"), start + absl::Seconds(1));
    ASSERT_THAT(answer, HasSubstr("vte_test_scrapes_total 3"))
        << "scrape " << scrapes << " got no answer within 1 s";
    EXPECT_LT(absl::Now() - start, absl::Seconds(1));
    ++scrapes;
  }
  {
    std::lock_guard<std::mutex> lock(mu);
    stop = true;
  }
  stop_cv.notify_all();
  trickle.join();
}

TEST_F(MetricsHttpServerTest, ARequestHeadThatTricklesIsCutAtTheDeadline) {
  MetricsHttpServer::Limits limits;
  limits.request_deadline = absl::Milliseconds(500);
  limits.idle_timeout = absl::Seconds(30);
  auto server = Start(limits);
  ASSERT_NE(server, nullptr);
  Connection slow(server->port());
  ASSERT_TRUE(slow.connected());
  const absl::Time start = absl::Now();
  ASSERT_TRUE(slow.Send("GET /metrics HTTP/1.1\r\n"));
  // never idle: a header line every 100 ms, until the server hangs up
  bool closed = false;
  for (int line = 0; !closed && absl::Now() - start < absl::Seconds(10);
       ++line) {
    slow.Send(absl::StrCat("X-Line: ", line, "\r\n"));
    closed = slow.ReadUntilClosed(absl::Now() + absl::Milliseconds(100));
  }
  EXPECT_TRUE(closed);
  EXPECT_GE(absl::Now() - start, absl::Milliseconds(450));
  EXPECT_LT(absl::Now() - start, absl::Seconds(3));
}

TEST_F(MetricsHttpServerTest, AnIdleConnectionIsClosed) {
  MetricsHttpServer::Limits limits;
  limits.idle_timeout = absl::Seconds(1);
  limits.request_deadline = absl::Seconds(30);
  auto server = Start(limits);
  ASSERT_NE(server, nullptr);
  Connection idle(server->port());
  ASSERT_TRUE(idle.connected());
  const absl::Time start = absl::Now();
  EXPECT_TRUE(idle.ReadUntilClosed(start + absl::Seconds(10)));
  EXPECT_GE(absl::Now() - start, absl::Milliseconds(900));
  EXPECT_LT(absl::Now() - start, absl::Seconds(4));
}

TEST_F(MetricsHttpServerTest, ConnectionsBeyondTheLimitWaitForAFreeSlot) {
  MetricsHttpServer::Limits limits;
  limits.max_connections = 3;
  limits.threads = 1;
  auto server = Start(limits);
  ASSERT_NE(server, nullptr);
  const int port = server->port();
  std::vector<std::unique_ptr<Connection>> held;
  for (int i = 0; i < 3; ++i) {
    held.push_back(std::make_unique<Connection>(port));
    ASSERT_TRUE(held.back()->connected());
  }
  // the fourth stays in the listen backlog, unanswered, while three are
  // open; it is served once one of them goes
  Connection extra(port);
  ASSERT_TRUE(extra.connected());
  ASSERT_TRUE(extra.Send(Get("/metrics")));
  std::string answer;
  EXPECT_FALSE(
      extra.ReadUntilClosed(absl::Now() + absl::Milliseconds(300), &answer));
  EXPECT_EQ(answer, "");
  held.pop_back();
  EXPECT_TRUE(extra.ReadUntilClosed(absl::Now() + absl::Seconds(2), &answer));
  EXPECT_THAT(answer, HasSubstr("vte_test_scrapes_total 3"));
}

TEST(MetricsHttpServerStartTest, BadAndBusyAddressesAreNamed) {
  auto registry = std::make_shared<prometheus::Registry>();
  EXPECT_THAT(MetricsHttpServer::Start("8501", registry),
              ::vte::testing::StatusIs(absl::StatusCode::kInvalidArgument,
                                       "not host:port"));
  auto first = MetricsHttpServer::Start("127.0.0.1:0", registry);
  ASSERT_THAT(first, IsOk());
  EXPECT_THAT(MetricsHttpServer::Start(
                  absl::StrCat("127.0.0.1:", (*first)->port()), registry),
              ::vte::testing::StatusIs(absl::StatusCode::kUnavailable,
                                       "cannot listen on 127.0.0.1:"));
}

}  // namespace
}  // namespace vte::serving
