#include "bench/metrics_scrape.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace vte::bench {
namespace {

absl::StatusOr<std::string> HttpGet(int port, const std::string& path) {
  int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return absl::InternalError("socket");
  timeval timeout = {5, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  sockaddr_in addr = {};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    const int e = errno;
    close(fd);
    return absl::UnavailableError(
        absl::StrCat("connect to port ", port, ": ", strerror(e)));
  }
  const std::string request =
      absl::StrCat("GET ", path, " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n");
  if (write(fd, request.data(), request.size()) !=
      static_cast<ssize_t>(request.size())) {
    close(fd);
    return absl::InternalError("write to the metrics endpoint");
  }
  std::string response;
  char buf[16384];
  ssize_t n;
  while ((n = read(fd, buf, sizeof(buf))) > 0) response.append(buf, n);
  close(fd);
  const size_t body = response.find("\r\n\r\n");
  if (response.rfind("HTTP/1.", 0) != 0 || body == std::string::npos ||
      response.substr(0, response.find("\r\n")).find(" 200 ") ==
          std::string::npos) {
    return absl::InternalError(
        absl::StrCat("metrics endpoint answered: ", response.substr(0, 200)));
  }
  return response.substr(body + 4);
}

}  // namespace

absl::StatusOr<MetricSamples> ScrapeMetrics(int port) {
  auto text = HttpGet(port, "/metrics");
  if (!text.ok()) return text.status();
  MetricSamples samples;
  for (absl::string_view line : absl::StrSplit(*text, '\n')) {
    if (line.empty() || line[0] == '#') continue;
    const size_t space = line.rfind(' ');
    if (space == absl::string_view::npos) continue;
    double value = 0;
    if (!absl::SimpleAtod(line.substr(space + 1), &value)) continue;
    samples[std::string(line.substr(0, space))] = value;
  }
  return samples;
}

double SumOf(const MetricSamples& samples, const std::string& name,
             const std::vector<std::string>& labels) {
  double sum = 0;
  for (const auto& [series, value] : samples) {
    absl::string_view rest = series;
    if (!absl::ConsumePrefix(&rest, name)) continue;
    if (!rest.empty() && rest[0] != '{') continue;  // a longer name
    bool match = true;
    for (const std::string& l : labels) match &= rest.find(l) != rest.npos;
    if (match) sum += value;
  }
  return sum;
}

}  // namespace vte::bench
