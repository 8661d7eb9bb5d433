// love_bench: seconds per epoch of the LOVE skill extractor for a pipeline
// config, on a synthetic dataset of the paper's size (900 trajectories as long
// as the task's episodes, with its dimensions; bench/synthetic_dataset.h),
// timed through the real training loop (TrainLove) for a few steps.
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
#include "bench/synthetic_dataset.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/models/love_training.h"
#include "vte/util/cli.h"
#include "vte/util/malloc_tuning.h"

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
  vte::KeepFreedMemoryForReuse();  // as vte-trainer runs
  auto input = vte::bench::LoadTrainingBenchInput(config_path, trajectories,
                                                  short_fraction);
  if (!input.ok()) {
    std::cerr << input.status().message() << "\n";
    return 2;
  }
  auto* config = &input->config;
  const vte::EnvSpec& spec = input->spec;
  const vte::TrajectoryDataset& ds = input->dataset;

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
      static_cast<long long>(vte::PreprocessedLength(spec.max_episode_steps,
                                                     config->preprocessing())),
      config->preprocessing().time_stride(), config->love().hidden(),
      config->love().batch_size(), static_cast<long long>(r->steps_per_epoch),
      r->train_trajectories, r->seconds_per_epoch, cpu_per_epoch,
      cpu_per_epoch * config->love().epochs() / 60.0, config->love().epochs());
  return 0;
}
