#include "vte/client/benchmark.h"

#include <fstream>
#include <functional>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "vte/util/file_util.h"
#include "vte/util/random.h"

namespace vte::client {

const char* BenchmarkRpcName(BenchmarkRpc rpc) {
  return rpc == BenchmarkRpc::kAct ? "act" : "embed";
}

absl::StatusOr<LoadReport> RunBenchmark(const VteClient& client,
                                        const BenchmarkOptions& options) {
  auto meta = client.GetModelMetadata(options.model);
  if (!meta.ok()) return meta.status();
  const bool act = options.rpc == BenchmarkRpc::kAct;
  // one synthetic request, shared read-only by every call
  Rng rng(7);
  v1::ActRequest act_request;
  v1::EmbedRequest embed_request;
  if (act) {
    act_request.mutable_model_spec()->set_name(options.model);
    act_request.set_num_states(options.states);
    for (int i = 0; i < options.states * meta->obs_dim(); ++i)
      act_request.add_states(rng.Uniform(-1.0, 1.0));
    for (int i = 0; i < meta->embedding_dim(); ++i)
      act_request.add_embeddings(rng.Uniform(-1.0, 1.0));
    act_request.set_sample(options.sample);
  } else {
    embed_request.mutable_model_spec()->set_name(options.model);
    for (int k = 0; k < options.trajectories; ++k) {
      v1::Trajectory* t = embed_request.add_trajectories();
      t->set_steps(options.steps);
      for (int i = 0; i < options.steps * meta->obs_dim(); ++i)
        t->add_observations(rng.Uniform(-1.0, 1.0));
      for (int i = 0; i < options.steps * meta->act_dim(); ++i)
        t->add_actions(rng.Uniform(-1.0, 1.0));
    }
  }
  std::vector<v1::ActResponse> act_out(options.load.concurrency);
  std::vector<v1::EmbedResponse> embed_out(options.load.concurrency);
  v1::VteService::Stub::async_interface* async = client.stub().async();
  return RunClosedLoop(
      options.load, [&](int slot, grpc::ClientContext* context,
                        std::function<void(grpc::Status)> done) {
        if (act) {
          act_out[slot].Clear();
          async->Act(context, &act_request, &act_out[slot], std::move(done));
        } else {
          embed_out[slot].Clear();
          async->Embed(context, &embed_request, &embed_out[slot],
                       std::move(done));
        }
      });
}

std::string FormatBenchmark(const BenchmarkOptions& options,
                            const LoadReport& report) {
  return absl::StrFormat(
      "%s %s concurrency %d%s: %s", BenchmarkRpcName(options.rpc),
      options.model, options.load.concurrency,
      options.rpc == BenchmarkRpc::kAct
          ? absl::StrFormat(" states %d", options.states)
          : absl::StrFormat(" trajectories %d x steps %d", options.trajectories,
                            options.steps),
      FormatReport(report));
}

absl::Status AppendBenchmarkCsv(const std::string& path,
                                const BenchmarkOptions& options,
                                const LoadReport& report) {
  const bool fresh = !FileExists(path);
  std::ofstream f(path, std::ios::app);
  if (fresh) {
    f << "rpc,concurrency,rows,calls_per_second,p50_ms,p90_ms,p99_ms,p999_ms,"
         "errors\n";
  }
  f << absl::StrFormat(
      "%s,%d,%d,%.1f,%.4f,%.4f,%.4f,%.4f,%d\n", BenchmarkRpcName(options.rpc),
      options.load.concurrency,
      options.rpc == BenchmarkRpc::kAct ? options.states : options.steps,
      report.calls_per_second(), report.Percentile(50) / 1e3,
      report.Percentile(90) / 1e3, report.Percentile(99) / 1e3,
      report.Percentile(99.9) / 1e3, report.errors);
  f.close();
  if (!f)
    return absl::UnavailableError(absl::StrCat("cannot append to ", path));
  return absl::OkStatus();
}

}  // namespace vte::client
