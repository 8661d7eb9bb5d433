// A closed-loop load generator: `concurrency` calls are always outstanding
// (each completion issues the next one) for `duration`, through the gRPC
// callback API, so a handful of client threads can keep many calls in flight.
// Latencies of calls that complete during the warm-up are not recorded.
#ifndef VTE_CLIENT_LOAD_GENERATOR_H_
#define VTE_CLIENT_LOAD_GENERATOR_H_

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "absl/time/time.h"

namespace vte::client {

struct LoadOptions {
  int concurrency = 1;
  absl::Duration duration = absl::Seconds(10);
  absl::Duration warmup = absl::Seconds(1);
  absl::Duration timeout = absl::Seconds(10);  // per call
};

struct LoadReport {
  int64_t calls = 0;   // started after the warm-up, completed in the window
  int64_t errors = 0;  // of those, non-OK
  // Every call that completed within the measured window, including those
  // started during the warm-up: the throughput, unbiased even when calls
  // take a good part of the window (`calls` misses the ones in flight at
  // either end).
  int64_t completions = 0;
  std::map<std::string, int64_t> errors_by_code;
  std::string first_error;
  double seconds = 0.0;              // measured window
  std::vector<double> latencies_us;  // of OK calls, sorted
  double calls_per_second() const {
    return seconds > 0 ? completions / seconds : 0.0;
  }
  // Nearest-rank percentile, q in [0, 100]; 0 without samples.
  double Percentile(double q) const;
};

// Issues one call for `slot` (0 <= slot < concurrency): start it on
// `context` and call `done` with its status when it completes. A slot's
// calls never overlap, so per-slot request/response objects are safe.
using AsyncCall = std::function<void(int slot, grpc::ClientContext* context,
                                     std::function<void(grpc::Status)> done)>;

LoadReport RunClosedLoop(const LoadOptions& options, const AsyncCall& call);

// "p50 0.21 ms  p90 ... calls/s 3812 (errors 0)".
std::string FormatReport(const LoadReport& report);

}  // namespace vte::client

#endif  // VTE_CLIENT_LOAD_GENERATOR_H_
