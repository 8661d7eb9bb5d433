// A plain-HTTP GET on the loopback interface: how the tests and the serving
// benchmark read vte-server's /metrics (a Prometheus text page). HTTP/1.0,
// one request per connection, no TLS (the TLS metrics tests use curl).
//
// Threading: any thread. Errors: Unavailable when nothing listens,
// DeadlineExceeded when the answer stalls past `timeout`, Internal for an
// answer that is not HTTP or not 200 (quoting its start).
#ifndef VTE_UTIL_HTTP_GET_H_
#define VTE_UTIL_HTTP_GET_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/time/time.h"

namespace vte {

// GET http://127.0.0.1:<port><path>: the body of a 200 answer.
absl::StatusOr<std::string> HttpGet(int port, const std::string& path,
                                    absl::Duration timeout = absl::Seconds(5));

}  // namespace vte

#endif  // VTE_UTIL_HTTP_GET_H_
