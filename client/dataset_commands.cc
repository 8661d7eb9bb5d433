// vte-client embed, classify, predict-return: one CSV row per episode of a
// dataset file, computed in batched calls. With --shard_index/--shard_count
// several processes (a Kubernetes Indexed Job) split one dataset.
#include <cstdio>
#include <memory>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/commands.h"
#include "client/common.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/progress.h"

namespace vte::client_cli {
namespace {

enum class Task { kEmbed, kClassify, kPredictReturn };

int RunDatasetCommand(const std::string& name, Task task, const Args& args) {
  ServerFlags server;
  std::string model, dataset, out, split = "all";
  int batch = 64, shard_index = 0, shard_count = 1;
  FlagSet flags;
  server.Register(flags);
  flags.String("model", &model, "model name (required)");
  flags.String("dataset", &dataset, "trajectory dataset (.h5, required)");
  flags.String("out", &out,
               "CSV file to write (replaced atomically; required)");
  flags.String("split", &split, "episodes to process: all, train or heldout");
  flags.Int("batch", &batch,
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
  auto episodes = SelectEpisodes(*ds, split, shard_index, shard_count);
  if (!episodes.ok()) return Fail(name, episodes.status());

  auto connected = server.Connect();
  if (!connected.ok()) return Fail(name, connected.status());
  client::VteClient& client = *connected;
  auto meta = client.GetModelMetadata(model);
  if (!meta.ok()) return Fail(name, meta.status());
  const int64_t version =
      meta->model_spec().version();  // one version for the whole file

  std::vector<std::string> columns = {"episode", "level", "return", "length"};
  if (task == Task::kEmbed) {
    for (int i = 0; i < meta->embedding_dim(); ++i)
      columns.push_back(absl::StrCat("mean_", i));
    for (int i = 0; i < meta->embedding_dim(); ++i) {
      columns.push_back(absl::StrCat("log_variance_", i));
    }
  } else if (task == Task::kClassify) {
    columns.push_back("predicted_level");
    for (const std::string& l : meta->level_names())
      columns.push_back("p_" + l);
  } else {
    columns.push_back("predicted_return");
  }
  columns.push_back("model_version");
  const std::string tmp = TemporaryPathFor(out);
  auto csv = CsvWriter::Open(tmp, columns);
  if (!csv.ok()) return Fail(name, csv.status());

  auto calls = PlanCalls(*ds, *episodes, batch, meta->limits());
  ProgressLine progress(name, static_cast<int64_t>(episodes->size()));
  int64_t done = 0;
  for (const std::vector<int>& call : calls) {
    v1::TrajectoryList list;
    for (int e : call) FillTrajectory(*ds, e, list.add_trajectories());
    std::vector<std::vector<double>> outputs;
    int64_t answered_by = 0;
    absl::Status s;
    if (task == Task::kEmbed) {
      v1::EmbedRequest r;
      r.mutable_model_spec()->set_name(model);
      r.mutable_model_spec()->set_version(version);
      *r.mutable_trajectories() = std::move(*list.mutable_trajectories());
      auto a = client.Embed(r);
      s = a.status();
      if (a.ok()) {
        answered_by = a->model_spec().version();
        for (const v1::Embedding& e : a->embeddings()) {
          std::vector<double> row(e.mean().begin(), e.mean().end());
          row.insert(row.end(), e.log_variance().begin(),
                     e.log_variance().end());
          outputs.push_back(std::move(row));
        }
      }
    } else if (task == Task::kClassify) {
      v1::ClassifyRequest r;
      r.mutable_model_spec()->set_name(model);
      r.mutable_model_spec()->set_version(version);
      *r.mutable_trajectories() = std::move(list);
      auto a = client.Classify(r);
      s = a.status();
      if (a.ok()) {
        answered_by = a->model_spec().version();
        for (const v1::Classification& c : a->classifications()) {
          std::vector<double> row = {static_cast<double>(c.level())};
          row.insert(row.end(), c.probabilities().begin(),
                     c.probabilities().end());
          outputs.push_back(std::move(row));
        }
      }
    } else {
      v1::PredictReturnRequest r;
      r.mutable_model_spec()->set_name(model);
      r.mutable_model_spec()->set_version(version);
      *r.mutable_trajectories() = std::move(list);
      auto a = client.PredictReturn(r);
      s = a.status();
      if (a.ok()) {
        answered_by = a->model_spec().version();
        for (float x : a->returns()) outputs.push_back({x});
      }
    }
    if (s.ok() && outputs.size() != call.size()) {
      s = absl::InternalError(
          absl::StrFormat("the server answered %d rows for %d trajectories",
                          outputs.size(), call.size()));
    }
    if (!s.ok()) {
      std::remove(tmp.c_str());
      return Fail(name, s);
    }
    for (size_t i = 0; i < call.size(); ++i) {
      const EpisodeInfo& info = ds->episodes[call[i]];
      std::vector<double> row = {static_cast<double>(call[i]),
                                 static_cast<double>(info.level), info.ret,
                                 static_cast<double>(info.length)};
      row.insert(row.end(), outputs[i].begin(), outputs[i].end());
      row.push_back(static_cast<double>(answered_by));
      if (auto w = (*csv)->Append(row); !w.ok()) return Fail(name, w);
    }
    done += static_cast<int64_t>(call.size());
    progress.Update(done);
  }
  csv->reset();
  if (auto s = CommitTemporaryFile(tmp, out); !s.ok()) return Fail(name, s);
  progress.Finish(absl::StrFormat("%d episodes in %d calls -> %s", done,
                                  calls.size(), out));
  return 0;
}

}  // namespace

int Embed(const Args& args) {
  return RunDatasetCommand("embed", Task::kEmbed, args);
}
int Classify(const Args& args) {
  return RunDatasetCommand("classify", Task::kClassify, args);
}
int PredictReturn(const Args& args) {
  return RunDatasetCommand("predict-return", Task::kPredictReturn, args);
}

}  // namespace vte::client_cli
