// vte-client bench: closed-loop load on Act or Embed with synthetic inputs
// of the model's dims; latency percentiles and calls/s.
#include "absl/strings/str_format.h"
#include "client/commands.h"
#include "client/common.h"
#include "vte/client/benchmark.h"

namespace vte::client_cli {

int Bench(const Args& args) {
  ServerFlags server;
  std::string rpc = "act", csv;
  double duration = 10.0, warmup = 1.0;
  client::BenchmarkOptions options;
  FlagSet flags;
  server.Register(flags);
  flags.String("model", &options.model, "model name (required)");
  flags.String("rpc", &rpc, "act or embed");
  flags.Int("concurrency", &options.load.concurrency,
            "calls in flight at all times");
  flags.Double("duration", &duration, "measured seconds");
  flags.Double("warmup", &warmup, "seconds of load before measuring");
  flags.Int("steps", &options.steps, "embed: steps of the trajectory");
  flags.Int("trajectories", &options.trajectories,
            "embed: trajectories per call");
  flags.Int("states", &options.states, "act: states per call");
  flags.Bool("sample", &options.sample,
             "act: sampled actions (never batched by the server)");
  flags.String("csv", &csv, "append one result row to this CSV file");
  flags.Require("model");
  if (int rc = ParseCommandFlags("vte-client bench",
                                 "--model <name> --rpc act|embed [flags]", args,
                                 flags);
      rc >= 0) {
    return rc;
  }
  if ((rpc != "act" && rpc != "embed") || options.load.concurrency < 1 ||
      options.steps < 1 || options.states < 1 || options.trajectories < 1 ||
      !(duration > 0)) {
    return UsageError("bench",
                      "need --rpc act|embed, positive "
                      "--concurrency/--steps/--trajectories/--states/"
                      "--duration");
  }
  options.rpc =
      rpc == "act" ? client::BenchmarkRpc::kAct : client::BenchmarkRpc::kEmbed;
  options.load.duration = absl::Seconds(duration);
  options.load.warmup = absl::Seconds(warmup);
  options.load.timeout = absl::Seconds(server.timeout_seconds);
  auto connected = server.Connect();
  if (!connected.ok()) return Fail("bench", connected.status());
  auto report = client::RunBenchmark(*connected, options);
  if (!report.ok()) return Fail("bench", report.status());
  absl::PrintF("%s\n", client::FormatBenchmark(options, *report));
  if (!csv.empty()) {
    // the result is on stdout already; a lost row is still an error
    if (auto s = client::AppendBenchmarkCsv(csv, options, *report); !s.ok())
      return Fail("bench", s);
  }
  return report->errors == 0 ? 0 : 1;
}

}  // namespace vte::client_cli
