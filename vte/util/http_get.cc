#include "vte/util/http_get.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "absl/strings/str_cat.h"

namespace vte {
namespace {

// Closes the socket on every return path.
struct Socket {
  int fd;
  ~Socket() {
    if (fd >= 0) close(fd);
  }
};

}  // namespace

absl::StatusOr<std::string> HttpGet(int port, const std::string& path,
                                    absl::Duration timeout) {
  Socket s{socket(AF_INET, SOCK_STREAM, 0)};
  if (s.fd < 0)
    return absl::InternalError(absl::StrCat("socket: ", strerror(errno)));
  const timeval tv = absl::ToTimeval(timeout);
  setsockopt(s.fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  setsockopt(s.fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv));
  sockaddr_in addr = {};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(s.fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    return absl::UnavailableError(
        absl::StrCat("connect to 127.0.0.1:", port, ": ", strerror(errno)));
  }
  const std::string request =
      absl::StrCat("GET ", path, " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n");
  if (write(s.fd, request.data(), request.size()) !=
      static_cast<ssize_t>(request.size())) {
    return absl::InternalError(
        absl::StrCat("write to 127.0.0.1:", port, ": ", strerror(errno)));
  }
  std::string response;
  char buf[16384];
  ssize_t n;
  while ((n = read(s.fd, buf, sizeof(buf))) > 0) response.append(buf, n);
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
    return absl::DeadlineExceededError(absl::StrCat(
        "GET ", path, " on port ", port, ": no complete answer within ",
        absl::FormatDuration(timeout)));
  }
  const size_t body = response.find("\r\n\r\n");
  if (response.rfind("HTTP/1.", 0) != 0 || body == std::string::npos) {
    return absl::InternalError(absl::StrCat(
        "GET ", path, ": not an HTTP answer: ", response.substr(0, 200)));
  }
  const std::string status_line = response.substr(0, response.find("\r\n"));
  if (status_line.find(" 200 ") == std::string::npos) {
    return absl::InternalError(
        absl::StrCat("GET ", path, ": ", response.substr(0, body)));
  }
  return response.substr(body + 4);
}

}  // namespace vte
