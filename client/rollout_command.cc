// vte-client rollout.
#include <cmath>
#include <cstdio>

#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/commands.h"
#include "client/common.h"
#include "vte/client/rollout.h"
#include "vte/env/tasks.h"

namespace vte::client_cli {
namespace {

// One live (or the final) StreamEmbed estimate of an episode.
void PrintStreamUpdate(const v1::StreamEmbedResponse& u) {
  const v1::Classification& c = u.classification();
  const float p =
      c.level() < c.probabilities_size() ? c.probabilities(c.level()) : 0.0f;
  absl::PrintF(
      "  %s step %4d: level %-8s p=%.2f  [%s]  predicted return %.1f\n",
      u.final() ? "final" : "live ", u.steps(), c.level_name(), p,
      absl::StrJoin(
          c.probabilities(), " ",
          [](std::string* o, float x) { absl::StrAppendFormat(o, "%.2f", x); }),
      u.predicted_return());
  std::fflush(stdout);
}

}  // namespace

int Rollout(const Args& args) {
  ServerFlags server;
  std::string model, demo, out;
  int episodes = 1, max_steps = 0;
  int64_t seed = 0;
  bool sample = false, stream = false;
  int stream_every = 50;
  FlagSet flags;
  server.Register(flags);
  flags.String("model", &model, "model name, e.g. hopper (required)");
  flags.String("demo", &demo,
               "demonstration: <dataset.h5>:<episode index> (required)");
  flags.Int("episodes", &episodes, "episodes to run");
  flags.Int("seed", &seed,
            "reset seed of the first episode (then seed+1, ...)");
  flags.Bool("sample", &sample,
             "sample actions instead of the deterministic policy");
  flags.Int("max_steps", &max_steps,
            "steps per episode at most (0 = time limit)");
  flags.String("out", &out, "also write the rollouts here as an HDF5 dataset");
  flags.Bool("stream", &stream,
             "stream each episode's steps to StreamEmbed and print the live "
             "level estimate");
  flags.Int("stream_every", &stream_every,
            "with --stream: steps between live updates");
  flags.Require("model", "demo");
  if (int rc = ParseCommandFlags(
          "vte-client rollout",
          "--model <name> --demo <file.h5>:<episode> [flags]", args, flags);
      rc >= 0) {
    return rc;
  }
  if (stream && stream_every < 1) {
    return UsageError("rollout", "--stream_every must be >= 1");
  }
  std::string demo_path;
  int demo_episode = 0;
  if (auto s = ParseDemo(demo, &demo_path, &demo_episode); !s.ok()) {
    return UsageError("rollout", s.message());
  }
  auto ds = ReadDataset(demo_path);
  if (!ds.ok()) return Fail("rollout", ds.status());
  if (demo_episode >= ds->num_episodes()) {
    return Fail("rollout", absl::InvalidArgumentError(absl::StrFormat(
                               "--demo: %s has %d episodes, no episode %d",
                               demo_path, ds->num_episodes(), demo_episode)));
  }

  auto connected = server.Connect();
  if (!connected.ok()) return Fail("rollout", connected.status());
  client::VteClient& client = *connected;
  auto meta = client.GetModelMetadata(model);
  if (!meta.ok()) return Fail("rollout", meta.status());
  if (meta->obs_dim() != ds->attrs.obs_dim ||
      meta->act_dim() != ds->attrs.act_dim) {
    return Fail("rollout",
                absl::InvalidArgumentError(absl::StrFormat(
                    "model %s takes obs_dim %d / act_dim %d, %s has %d / %d",
                    model, meta->obs_dim(), meta->act_dim(), demo_path,
                    ds->attrs.obs_dim, ds->attrs.act_dim)));
  }

  // embed the demonstration, then pin the version that embedded it
  v1::EmbedRequest embed;
  embed.mutable_model_spec()->set_name(model);
  embed.mutable_model_spec()->set_version(meta->model_spec().version());
  FillTrajectory(*ds, demo_episode, embed.add_trajectories());
  auto embedded = client.Embed(embed);
  if (!embedded.ok()) return Fail("rollout", embedded.status());
  const v1::Embedding& e = embedded->embeddings(0);
  std::vector<float> embedding(e.mean().begin(), e.mean().end());
  const EpisodeInfo& info = ds->episodes[demo_episode];
  const std::string level =
      info.level >= 0 &&
              info.level < static_cast<int>(ds->attrs.level_names.size())
          ? ds->attrs.level_names[info.level]
          : "unknown";
  absl::PrintF("demo %s: level %s, return %.1f, length %d\n", demo, level,
               info.ret, info.length);
  absl::PrintF("model %s version %d (%s), embedding [%s]\n", model,
               embedded->model_spec().version(), meta->env_id(),
               absl::StrJoin(embedding, ", ", [](std::string* o, float x) {
                 absl::StrAppendFormat(o, "%.3f", x);
               }));

  auto env = MakeEnv(meta->env_id());
  if (!env.ok()) return Fail("rollout", env.status());
  client::RolloutOptions options;
  options.model = model;
  options.version = embedded->model_spec().version();
  options.sample = sample;
  options.max_steps = max_steps;
  if (stream) {
    options.stream_every = stream_every;
    options.on_stream_update = PrintStreamUpdate;
  }

  TrajectoryDataset rollouts;
  rollouts.attrs = ds->attrs;
  rollouts.attrs.creator =
      absl::StrFormat("vte-client rollout --model %s --demo %s", model, demo);
  rollouts.attrs.created.clear();
  double sum = 0.0, sum_sq = 0.0, sum_rel_error = 0.0;
  for (int i = 0; i < episodes; ++i) {
    const uint64_t episode_seed = static_cast<uint64_t>(seed + i);
    auto ep =
        client::RunEpisode(client, **env, embedding, options, episode_seed);
    if (!ep.ok()) return Fail("rollout", ep.status());
    absl::PrintF("episode %d/%d seed %d: return %.1f  length %d  (%s)\n", i + 1,
                 episodes, episode_seed, ep->ret, ep->length,
                 ep->terminated ? "terminated" : "time limit");
    sum += ep->ret;
    sum_sq += ep->ret * ep->ret;
    sum_rel_error +=
        std::abs(ep->ret - info.ret) / std::max(1e-9, std::abs(info.ret));
    if (!out.empty()) {
      EpisodeInfo meta_out;
      meta_out.length = ep->length;
      meta_out.ret = ep->ret;
      meta_out.level =
          -1;  // produced by the conditioned policy, not a level's policy
      meta_out.seed = static_cast<int64_t>(episode_seed);
      meta_out.policy = absl::StrFormat("vte-server %s v%d demo=%s", model,
                                        ep->model_version, demo);
      if (auto s = rollouts.AppendEpisode(
              ep->observations, ep->next_observations, ep->actions, ep->rewards,
              ep->terminals, ep->timeouts, meta_out);
          !s.ok()) {
        return Fail("rollout", s);
      }
    }
  }
  const double mean = sum / episodes;
  const double std = std::sqrt(std::max(0.0, sum_sq / episodes - mean * mean));
  // the paper's imitation error: mean over episodes of |R_demo - R| / |R_demo|
  absl::PrintF(
      "mean return %.1f +- %.1f over %d episodes; demo return %.1f; relative "
      "error %.1f %%\n",
      mean, std, episodes, info.ret, 100.0 * sum_rel_error / episodes);
  if (!out.empty()) {
    if (auto s = WriteDataset(out, rollouts); !s.ok())
      return Fail("rollout", s);
    absl::PrintF("wrote %d episodes to %s\n", episodes, out);
  }
  return 0;
}

}  // namespace vte::client_cli
