// vte-client embed, classify, predict-return: one CSV row per episode of a
// dataset file, computed in batched calls. With --shard_index/--shard_count
// several processes (a Kubernetes Indexed Job) split one dataset.
#include "absl/strings/str_format.h"
#include "client/commands.h"
#include "client/common.h"
#include "vte/client/dataset_csv.h"
#include "vte/client/dataset_trajectories.h"
#include "vte/util/progress.h"

namespace vte::client_cli {
namespace {

int RunDatasetCommand(const std::string& name, client::EpisodeOutput output,
                      const Args& args) {
  ServerFlags server;
  std::string dataset, out, split = "all";
  int shard_index = 0, shard_count = 1;
  client::DatasetCsvOptions options;
  options.output = output;
  FlagSet flags;
  server.Register(flags);
  flags.String("model", &options.model, "model name (required)");
  flags.String("dataset", &dataset, "trajectory dataset (.h5, required)");
  flags.String("out", &out,
               "CSV file to write (replaced atomically; required)");
  flags.String("split", &split, "episodes to process: all, train or heldout");
  flags.Int("batch", &options.batch,
            "trajectories per call (capped by the server's limits)");
  flags.Int("shard_index", &shard_index,
            "this process's shard (e.g. $JOB_COMPLETION_INDEX)");
  flags.Int("shard_count", &shard_count, "number of shards");
  flags.Require("model", "dataset", "out");
  const std::string command = "vte-client " + name;
  if (int rc = ParseCommandFlags(
          command, "--model <name> --dataset <file.h5> --out <file.csv>", args,
          flags);
      rc >= 0) {
    return rc;
  }
  auto ds = ReadDataset(dataset);
  if (!ds.ok()) return Fail(name, ds.status());
  auto episodes = client::SelectEpisodes(*ds, split, shard_index, shard_count);
  if (!episodes.ok()) return Fail(name, episodes.status());
  auto connected = server.Connect();
  if (!connected.ok()) return Fail(name, connected.status());
  ProgressLine progress(name, static_cast<int64_t>(episodes->size()));
  auto written =
      client::WriteDatasetCsv(*connected, *ds, *episodes, options, out,
                              [&](int64_t done) { progress.Update(done); });
  if (!written.ok()) return Fail(name, written.status());
  progress.Finish(absl::StrFormat("%d episodes in %d calls -> %s",
                                  written->episodes, written->calls, out));
  return 0;
}

}  // namespace

int Embed(const Args& args) {
  return RunDatasetCommand("embed", client::EpisodeOutput::kEmbedding, args);
}
int Classify(const Args& args) {
  return RunDatasetCommand("classify", client::EpisodeOutput::kClassification,
                           args);
}
int PredictReturn(const Args& args) {
  return RunDatasetCommand("predict-return", client::EpisodeOutput::kReturn,
                           args);
}

}  // namespace vte::client_cli
