// love_bench: seconds per epoch of the LOVE skill extractor for a pipeline
// config, on a synthetic dataset of the paper's size (900 trajectories of up
// to 1000 steps with the environment's dimensions), timed through the real
// training loop (TrainLove) for a few steps.
//
//   love_bench --config configs/pipeline_hopper.pbtxt [--steps 20] [--short
//   0.3]
#include <sys/resource.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>

#include "absl/strings/str_format.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/env/tasks.h"
#include "vte/models/love_training.h"
#include "vte/util/cli.h"
#include "vte/util/proto_text.h"
#include "vte/util/random.h"

int main(int argc, char** argv) {
  std::string config_path;
  int64_t steps = 20, trajectories = 900;
  double short_fraction = 0.3;
  vte::FlagSet flags;
  flags.String("config", &config_path, "PipelineConfig text proto");
  flags.Int("steps", &steps, "optimiser steps to time");
  flags.Int("trajectories", &trajectories,
            "synthetic trajectories (900 in the paper)");
  flags.Double("short", &short_fraction,
               "fraction of trajectories that end early (falls)");
  std::vector<std::string> args(argv + 1, argv + argc);
  if (auto s = flags.Parse(args); !s.ok() || config_path.empty()) {
    std::cerr << "love_bench --config FILE [--steps N]\n" << flags.Usage();
    return 2;
  }
  auto config = vte::ReadTextProto<vte::v1::PipelineConfig>(config_path);
  if (!config.ok()) {
    std::cerr << config.status().message() << "\n";
    return 2;
  }
  auto task_env = vte::MakeEnv(config->env());
  if (!task_env.ok()) {
    std::cerr << task_env.status().message() << "\n";
    return 2;
  }
  const vte::EnvSpec spec = (*task_env)->spec();

  // synthetic trajectories: smooth random observations and actions
  vte::TrajectoryDataset ds;
  ds.attrs.env_id = spec.id;
  ds.attrs.obs_dim = spec.obs_dim;
  ds.attrs.act_dim = spec.act_dim;
  ds.attrs.level_names = {"low", "medium", "expert"};
  vte::Rng rng(1);
  for (int64_t e = 0; e < trajectories; ++e) {
    const int len = rng.Uniform() < short_fraction
                        ? 100 + static_cast<int>(rng.UniformInt(300))
                        : 1000;
    std::vector<float> obs(static_cast<size_t>(len) * spec.obs_dim),
        act(static_cast<size_t>(len) * spec.act_dim), rew(len, 0.0f);
    std::vector<uint8_t> term(len, 0), timeout(len, 0);
    for (size_t i = 0; i < obs.size(); ++i)
      obs[i] = static_cast<float>(rng.Normal());
    for (size_t i = 0; i < act.size(); ++i)
      act[i] = static_cast<float>(std::tanh(rng.Normal()));
    timeout[len - 1] = 1;
    vte::EpisodeInfo meta;
    meta.length = len;
    meta.ret = std::numeric_limits<double>::quiet_NaN();
    meta.level = static_cast<int>(e % 3);
    meta.split = e < 30 ? 1 : 0;
    if (auto s = ds.AppendEpisode(obs, obs, act, rew, term, timeout, meta);
        !s.ok()) {
      std::cerr << s.message() << "\n";
      return 1;
    }
  }

  const std::string out = (std::filesystem::temp_directory_path() /
                           absl::StrFormat("love_bench_%d", getpid()))
                              .string();
  vte::LoveRunOptions options;
  options.out_dir = out;
  options.stop_after_steps = steps;
  options.progress = false;
  config->mutable_love()->set_eval_every(1 << 30);  // time training steps only
  config->mutable_love()->set_checkpoint_every(1 << 30);
  auto cpu_seconds = [] {
    rusage u;
    getrusage(RUSAGE_SELF, &u);
    return u.ru_utime.tv_sec + u.ru_stime.tv_sec +
           1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  };
  const double cpu_before = cpu_seconds();
  auto r = vte::TrainLove(ds, *config, options);
  const double cpu = cpu_seconds() - cpu_before;
  std::error_code ec;
  std::filesystem::remove_all(out, ec);
  if (!r.ok()) {
    std::cerr << r.status().message() << "\n";
    return 1;
  }
  // wall time suffers from other jobs on the machine; CPU time does less
  const double cpu_per_epoch = cpu / std::max<int64_t>(1, r->steps) *
                               static_cast<double>(r->steps_per_epoch);
  std::printf(
      "%s: T <= %lld after stride %d, hidden %d, batch %d, %lld steps per "
      "epoch of %d trajectories: %.1f s wall / %.1f s CPU per epoch, %.0f min "
      "CPU for %d epochs\n",
      spec.id.c_str(),
      static_cast<long long>(
          vte::PreprocessedLength(1000, config->preprocessing())),
      config->preprocessing().time_stride(), config->love().hidden(),
      config->love().batch_size(), static_cast<long long>(r->steps_per_epoch),
      r->train_trajectories, r->seconds_per_epoch, cpu_per_epoch,
      cpu_per_epoch * config->love().epochs() / 60.0, config->love().epochs());
  return 0;
}
