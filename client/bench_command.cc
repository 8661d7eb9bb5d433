// vte-client bench: closed-loop load on Act or Embed with synthetic inputs
// of the model's dims; latency percentiles and calls/s.
#include <fstream>

#include "absl/strings/str_format.h"
#include "client/commands.h"
#include "client/common.h"
#include "vte/client/load_generator.h"
#include "vte/util/file_util.h"
#include "vte/util/random.h"

namespace vte::client_cli {

int Bench(const Args& args) {
  ServerFlags server;
  std::string model, rpc = "act", csv;
  int concurrency = 1, steps = 1000, states = 1, trajectories = 1;
  double duration = 10.0, warmup = 1.0;
  bool sample = false;
  FlagSet flags;
  server.Register(flags);
  flags.String("model", &model, "model name (required)");
  flags.String("rpc", &rpc, "act or embed");
  flags.Int("concurrency", &concurrency, "calls in flight at all times");
  flags.Double("duration", &duration, "measured seconds");
  flags.Double("warmup", &warmup, "seconds of load before measuring");
  flags.Int("steps", &steps, "embed: steps of the trajectory");
  flags.Int("trajectories", &trajectories, "embed: trajectories per call");
  flags.Int("states", &states, "act: states per call");
  flags.Bool("sample", &sample,
             "act: sampled actions (never batched by the server)");
  flags.String("csv", &csv, "append one result row to this CSV file");
  flags.Require("model");
  if (int rc = ParseCommandFlags("vte-client bench",
                                 "--model <name> --rpc act|embed [flags]", args,
                                 flags);
      rc >= 0) {
    return rc;
  }
  if ((rpc != "act" && rpc != "embed") || concurrency < 1 || steps < 1 ||
      states < 1 || trajectories < 1 || !(duration > 0)) {
    return UsageError("bench",
                      "need --rpc act|embed, positive "
                      "--concurrency/--steps/--trajectories/--states/"
                      "--duration");
  }
  auto connected = server.Connect();
  if (!connected.ok()) return Fail("bench", connected.status());
  client::VteClient& client = *connected;
  auto meta = client.GetModelMetadata(model);
  if (!meta.ok()) return Fail("bench", meta.status());

  // one synthetic request, shared read-only by every call
  Rng rng(7);
  v1::ActRequest act;
  v1::EmbedRequest embed;
  if (rpc == "act") {
    act.mutable_model_spec()->set_name(model);
    act.set_num_states(states);
    for (int i = 0; i < states * meta->obs_dim(); ++i)
      act.add_states(rng.Uniform(-1.0, 1.0));
    for (int i = 0; i < meta->embedding_dim(); ++i)
      act.add_embeddings(rng.Uniform(-1.0, 1.0));
    act.set_sample(sample);
  } else {
    embed.mutable_model_spec()->set_name(model);
    for (int k = 0; k < trajectories; ++k) {
      v1::Trajectory* t = embed.add_trajectories();
      t->set_steps(steps);
      for (int i = 0; i < steps * meta->obs_dim(); ++i)
        t->add_observations(rng.Uniform(-1.0, 1.0));
      for (int i = 0; i < steps * meta->act_dim(); ++i)
        t->add_actions(rng.Uniform(-1.0, 1.0));
    }
  }
  std::vector<v1::ActResponse> act_out(concurrency);
  std::vector<v1::EmbedResponse> embed_out(concurrency);
  client::LoadOptions options;
  options.concurrency = concurrency;
  options.duration = absl::Seconds(duration);
  options.warmup = absl::Seconds(warmup);
  options.timeout = absl::Seconds(server.timeout_seconds);
  v1::VteService::Stub::async_interface* async = client.stub().async();
  client::LoadReport report = client::RunClosedLoop(
      options, [&](int slot, grpc::ClientContext* context,
                   std::function<void(grpc::Status)> done) {
        if (rpc == "act") {
          act_out[slot].Clear();
          async->Act(context, &act, &act_out[slot], std::move(done));
        } else {
          embed_out[slot].Clear();
          async->Embed(context, &embed, &embed_out[slot], std::move(done));
        }
      });
  absl::PrintF("%s %s concurrency %d%s: %s\n", rpc, model, concurrency,
               rpc == "act" ? absl::StrFormat(" states %d", states)
                            : absl::StrFormat(" trajectories %d x steps %d",
                                              trajectories, steps),
               client::FormatReport(report));
  if (!csv.empty()) {
    const bool fresh = !FileExists(csv);
    std::ofstream f(csv, std::ios::app);
    if (fresh)
      f << "rpc,concurrency,rows,calls_per_second,p50_ms,p90_ms,p99_ms,p999_ms,"
           "errors\n";
    f << absl::StrFormat("%s,%d,%d,%.1f,%.4f,%.4f,%.4f,%.4f,%d\n", rpc,
                         concurrency, rpc == "act" ? states : steps,
                         report.calls_per_second(), report.Percentile(50) / 1e3,
                         report.Percentile(90) / 1e3,
                         report.Percentile(99) / 1e3,
                         report.Percentile(99.9) / 1e3, report.errors);
  }
  return report.errors == 0 ? 0 : 1;
}

}  // namespace vte::client_cli
