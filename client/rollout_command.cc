// vte-client rollout.
#include <cstdio>

#include "absl/strings/str_format.h"
#include "client/commands.h"
#include "client/common.h"
#include "vte/client/demonstration.h"
#include "vte/client/rollout_report.h"
#include "vte/client/rollout_series.h"
#include "vte/env/tasks.h"

namespace vte::client_cli {
namespace {

void PrintStreamUpdate(const v1::StreamEmbedResponse& update) {
  absl::PrintF("%s", client::FormatStreamUpdate(update));
  std::fflush(stdout);
}

}  // namespace

int Rollout(const Args& args) {
  ServerFlags server;
  std::string model, demo_spec, out;
  client::RolloutSeriesOptions series;
  FlagSet flags;
  server.Register(flags);
  flags.String("model", &model, "model name, e.g. hopper (required)");
  flags.String("demo", &demo_spec,
               "demonstration: <dataset.h5>:<episode index> (required)");
  flags.Int("episodes", &series.episodes, "episodes to run");
  flags.Int("seed", &series.first_seed,
            "reset seed of the first episode (then seed+1, ...)");
  flags.Bool("sample", &series.sample,
             "sample actions instead of the deterministic policy");
  flags.Int("max_steps", &series.max_steps,
            "steps per episode at most (0 = time limit)");
  flags.String("out", &out, "also write the rollouts here as an HDF5 dataset");
  flags.Bool("stream", &series.stream,
             "stream each episode's steps to StreamEmbed and print the live "
             "level estimate");
  flags.Int("stream_every", &series.stream_every,
            "with --stream: steps between live updates");
  flags.Require("model", "demo");
  if (int rc = ParseCommandFlags(
          "vte-client rollout",
          "--model <name> --demo <file.h5>:<episode> [flags]", args, flags);
      rc >= 0) {
    return rc;
  }
  if (series.stream && series.stream_every < 1) {
    return UsageError("rollout", "--stream_every must be >= 1");
  }
  client::Demonstration demo;
  if (int rc = LoadDemo("rollout", demo_spec, &demo); rc >= 0) return rc;
  auto connected = server.Connect();
  if (!connected.ok()) return Fail("rollout", connected.status());
  auto embedded = client::EmbedDemonstration(*connected, model, demo);
  if (!embedded.ok()) return Fail("rollout", embedded.status());
  absl::PrintF("%s", client::FormatDemonstration(demo_spec, demo, *embedded));
  auto env = MakeEnv(embedded->metadata.env_id());
  if (!env.ok()) return Fail("rollout", env.status());
  series.on_stream_update = PrintStreamUpdate;
  series.record = !out.empty();
  series.creator = absl::StrFormat("vte-client rollout --model %s --demo %s",
                                   model, demo_spec);
  series.demo_label = demo_spec;
  auto done = client::RunRolloutSeries(
      *connected, **env, demo, *embedded, series,
      [&](int i, const client::RolloutEpisode& ep) {
        absl::PrintF("%s", client::FormatEpisode(i, series.episodes, ep));
      });
  if (!done.ok()) return Fail("rollout", done.status());
  absl::PrintF("%s", client::FormatRolloutSummary(*done));
  if (out.empty()) return 0;
  if (auto s = WriteDataset(out, done->rollouts); !s.ok()) {
    return Fail("rollout", s);
  }
  absl::PrintF("wrote %d episodes to %s\n", series.episodes, out);
  return 0;
}

}  // namespace vte::client_cli
