// vte-client bench's load test: one synthetic Act or Embed request of a
// served model's dimensions (uniform [-1, 1] values from a fixed seed, so
// every run sends the same request), sent by RunClosedLoop, and the result
// as a text line and as a CSV row.
//
// RunBenchmark blocks the caller for options.load's warm-up and duration;
// the closed loop's gRPC callback threads only touch per-slot responses and
// the shared read-only request, which live until it returns.
#ifndef VTE_CLIENT_BENCHMARK_H_
#define VTE_CLIENT_BENCHMARK_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/client/load_generator.h"
#include "vte/client/vte_client.h"

namespace vte::client {

enum class BenchmarkRpc { kAct, kEmbed };

struct BenchmarkOptions {
  std::string model;  // its latest version
  BenchmarkRpc rpc = BenchmarkRpc::kAct;
  int states = 1;        // Act: states per call
  bool sample = false;   // Act: sampled actions
  int steps = 1000;      // Embed: steps of each trajectory
  int trajectories = 1;  // Embed: trajectories per call
  LoadOptions load;
};

// "act" or "embed".
const char* BenchmarkRpcName(BenchmarkRpc rpc);

// Fetches the model's metadata (its errors as they come), builds the
// request and runs the closed loop; failed calls are counted in the
// report, not returned.
absl::StatusOr<LoadReport> RunBenchmark(const VteClient& client,
                                        const BenchmarkOptions& options);

// "<rpc> <model> concurrency <c> states <s>: <FormatReport>" (or
// "trajectories <t> x steps <s>" for Embed), without a newline.
std::string FormatBenchmark(const BenchmarkOptions& options,
                            const LoadReport& report);

// Appends "rpc,concurrency,rows,calls_per_second,p50_ms,p90_ms,p99_ms,
// p999_ms,errors" values to `path`, writing that header first if the file
// does not exist. Unavailable if the file cannot be written.
absl::Status AppendBenchmarkCsv(const std::string& path,
                                const BenchmarkOptions& options,
                                const LoadReport& report);

}  // namespace vte::client

#endif  // VTE_CLIENT_BENCHMARK_H_
