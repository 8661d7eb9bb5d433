// vte-client search: the dataset trajectories nearest to a demonstration
// (embedded by the server) or to a given embedding.
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "client/commands.h"
#include "client/common.h"

namespace vte::client_cli {

int Search(const Args& args) {
  ServerFlags server;
  std::string model, demo, embedding;
  int k = 10;
  int64_t version = 0;
  FlagSet flags;
  server.Register(flags);
  flags.String("model", &model, "model name, e.g. hopper (required)");
  flags.Int("version", &version, "model version (0 = latest)");
  flags.String("demo", &demo, "query trajectory: <dataset.h5>:<episode index>");
  flags.String("embedding", &embedding,
               "or a query embedding: comma-separated raw posterior mean");
  flags.Int("k", &k, "neighbours to return");
  flags.Require("model");
  flags.RequireOneOf("demo", "embedding");
  if (int rc = ParseCommandFlags(
          "vte-client search",
          "--model <name> (--demo <file.h5>:<episode> | --embedding v,v,..)",
          args, flags);
      rc >= 0) {
    return rc;
  }

  v1::SearchRequest request;
  request.mutable_model_spec()->set_name(model);
  request.mutable_model_spec()->set_version(version);
  request.set_k(k);
  if (!demo.empty()) {
    std::string path;
    int episode = 0;
    if (auto s = ParseDemo(demo, &path, &episode); !s.ok()) {
      return UsageError("search", s.message());
    }
    auto ds = ReadDataset(path);
    if (!ds.ok()) return Fail("search", ds.status());
    if (episode >= ds->num_episodes()) {
      return Fail("search", absl::InvalidArgumentError(absl::StrFormat(
                                "--demo: %s has %d episodes, no episode %d",
                                path, ds->num_episodes(), episode)));
    }
    FillTrajectory(*ds, episode,
                   request.mutable_trajectories()->add_trajectories());
  } else {
    v1::EmbeddingList* e = request.mutable_embeddings();
    for (absl::string_view part : absl::StrSplit(embedding, ',')) {
      float x = 0;
      if (!absl::SimpleAtof(part, &x)) {
        return UsageError("search", absl::StrCat("--embedding: '", part,
                                                 "' is not a number"));
      }
      e->add_values(x);
    }
    e->set_count(1);
  }
  auto connected = server.Connect();
  if (!connected.ok()) return Fail("search", connected.status());
  client::VteClient& client = *connected;
  auto answer = client.Search(request);
  if (!answer.ok()) return Fail("search", answer.status());
  absl::PrintF("model %s version %d, %s index of %d trajectories\n", model,
               answer->model_spec().version(), answer->index_kind(),
               answer->index_size());
  absl::PrintF("%4s  %10s  %9s  %-8s  %9s  %s\n", "rank", "trajectory",
               "distance", "level", "return", "split");
  int rank = 1;
  for (const v1::Neighbor& n : answer->results(0).neighbors()) {
    absl::PrintF("%4d  %10d  %9.4f  %-8s  %9.1f  %s\n", rank++,
                 n.trajectory_id(), n.distance(),
                 n.level_name().empty() ? "-" : n.level_name(),
                 n.episode_return(), n.split() == 1 ? "held-out" : "train");
  }
  return 0;
}

}  // namespace vte::client_cli
