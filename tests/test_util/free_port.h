// A local TCP port no one listens on now, for tests that start servers or
// rendezvous stores on a port they must name in advance. It is drawn at
// random below the kernel's ephemeral range (32768-60999 on Linux), where
// the ports of outgoing connections and of listeners bound to port 0 (Gloo's,
// gRPC clients') come from: a port the kernel chose, closed and read back
// can be handed to another process's connection before the test binds it.
// Each candidate is bound once on the loopback to check it is free; after
// 100 taken ones the kernel's choice is returned. Another test may still
// take the port first; that is rare and fails loudly. Call it from one
// thread at a time.
#ifndef VTE_TESTS_TEST_UTIL_FREE_PORT_H_
#define VTE_TESTS_TEST_UTIL_FREE_PORT_H_

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <random>

namespace vte::testing {

// Binds a loopback socket to `port` (0: the kernel's choice); the port bound,
// or 0 when it is taken.
inline int BindLoopback(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return 0;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<uint16_t>(port));
  socklen_t len = sizeof(a);
  const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0 &&
                  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0;
  ::close(fd);
  return ok ? ntohs(a.sin_port) : 0;
}

inline int FreePort() {
  static std::mt19937 draw(static_cast<unsigned>(
      ::getpid() ^
      std::chrono::steady_clock::now().time_since_epoch().count()));
  std::uniform_int_distribution<int> below_ephemeral(20000, 32000);
  for (int attempt = 0; attempt < 100; ++attempt) {
    if (const int port = BindLoopback(below_ephemeral(draw)); port != 0)
      return port;
  }
  return BindLoopback(0);
}

}  // namespace vte::testing

#endif  // VTE_TESTS_TEST_UTIL_FREE_PORT_H_
