// A local TCP port no one listens on now, for tests that start servers or
// rendezvous stores on a port they must name in advance (bound to port 0 on
// the loopback, the kernel's choice read back, the socket closed). Another
// process may take it before the test does; that is rare and fails loudly.
#ifndef VTE_TESTS_TEST_UTIL_FREE_PORT_H_
#define VTE_TESTS_TEST_UTIL_FREE_PORT_H_

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

namespace vte::testing {

inline int FreePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return 0;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof(a);
  const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0 &&
                  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0;
  ::close(fd);
  return ok ? ntohs(a.sin_port) : 0;
}

}  // namespace vte::testing

#endif  // VTE_TESTS_TEST_UTIL_FREE_PORT_H_
