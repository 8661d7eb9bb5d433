// vte_bench: the cost of the VTE stage for a pipeline config, on a synthetic
// dataset of the paper's size (900 trajectories as long as the task's episodes,
// bench/synthetic_dataset.h), timed through the real training loop (TrainVte)
// for a few epochs: the one-off feature caching (an untrained LOVE extractor
// of the config's size, or the (x, a) features of VTE-MLP) and the seconds
// per optimiser step and per epoch.
//
//   vte_bench --config configs/pipeline_hopper.pbtxt [--epochs 2]
//   [--baseline vte-mlp]
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <limits>

#include "absl/strings/str_format.h"
#include "bench/synthetic_dataset.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/models/love.h"
#include "vte/models/vte_training.h"
#include "vte/util/cli.h"
#include "vte/util/csv_writer.h"
#include "vte/util/malloc_tuning.h"

namespace {
double Cpu() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }
}  // namespace

int main(int argc, char** argv) {
  std::string config_path, baseline;
  int64_t epochs = 2, trajectories = 900;
  double short_fraction = 0.3;
  vte::FlagSet flags;
  flags.String("config", &config_path, "PipelineConfig text proto");
  flags.String("baseline", &baseline, "\"vte-mlp\" for the VTE-MLP input");
  flags.Int("epochs", &epochs, "epochs to time");
  flags.Int("trajectories", &trajectories,
            "synthetic trajectories (900 in the paper)");
  flags.Double("short", &short_fraction,
               "fraction of trajectories that end early (falls)");
  std::vector<std::string> args(argv + 1, argv + argc);
  if (auto s = flags.Parse(args); !s.ok() || config_path.empty()) {
    std::cerr << "vte_bench --config FILE [--epochs N] [--baseline vte-mlp]\n"
              << flags.Usage();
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

  vte::VteTrainingInputs in;
  in.dataset = &ds;
  in.config = *config;
  in.dims = {spec.obs_dim, spec.act_dim, 0};
  auto& vc = *in.config.mutable_vte();
  vc.set_epochs(static_cast<int>(epochs));
  vc.set_stop_mu_change(0.0);
  if (baseline == "vte-mlp") {
    vc.set_input(vte::v1::VteConfig::OBS_ACTION_MLP);
    in.features =
        [](const vte::TrajectoryBatch& b) -> absl::StatusOr<torch::Tensor> {
      return vte::ObsActionFeatures(b);
    };
  } else {
    vc.set_input(vte::v1::VteConfig::SKILL_LOGITS);
    auto love = vte::MakeLove(spec.obs_dim, spec.act_dim, config->love());
    if (!love.ok()) {
      std::cerr << love.status().message() << "\n";
      return 2;
    }
    vte::Love extractor = *love;
    extractor->eval();
    in.dims.num_skills = config->love().num_skills();
    in.features = [extractor](const vte::TrajectoryBatch& b) mutable
        -> absl::StatusOr<torch::Tensor> {
      const vte::SkillLogits s = extractor->Extract(b);
      return vte::SkillLogitFeatures(s.skill_logits, s.boundary_logits);
    };
  }

  const std::string out = (std::filesystem::temp_directory_path() /
                           absl::StrFormat("vte_bench_%d", getpid()))
                              .string();
  // the one-off feature cache alone (TrainVte computes it again)
  std::vector<int> all(ds.num_episodes());
  for (int i = 0; i < ds.num_episodes(); ++i) all[i] = i;
  const double c0 = Cpu();
  const auto w0 = std::chrono::steady_clock::now();
  auto cache = vte::ComputeFeatures(ds, all, config->preprocessing(), nullptr,
                                    in.features);
  const double cache_cpu = Cpu() - c0;
  const double cache_wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - w0)
          .count();
  if (!cache.ok()) {
    std::cerr << cache.status().message() << "\n";
    return 1;
  }

  vte::VteRunOptions options;
  options.out_dir = out;
  options.progress = false;
  const double c1 = Cpu();
  const auto t0 = std::chrono::steady_clock::now();
  const absl::Status s = vte::TrainVte(in, options);
  const double total =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  const double train_cpu = Cpu() - c1 - cache_cpu;
  auto log = vte::CsvWriter::Read(out + "/train.csv");
  std::error_code ec;
  std::filesystem::remove_all(out, ec);
  if (!s.ok() || !log.ok() || log->rows.empty()) {
    std::cerr << (s.ok() ? log.status().message() : s.message()) << "\n";
    return 1;
  }
  const auto& last = log->rows.back();
  const double steps = last[log->Column("step")];
  const double rate = last[log->Column("steps_per_second")];
  const double epoch_seconds = (last[log->Column("wall_seconds")] -
                                log->rows[0][log->Column("wall_seconds")]) /
                               std::max<double>(1, log->rows.size() - 1);
  const double cpu_epoch = train_cpu / log->rows.size();
  std::printf(
      "%s %s: T <= %lld, width %d, %d layers, %d heads, batch %d x %d "
      "transitions, %g steps per epoch\n"
      "  feature cache (once): %.1f s CPU, %.1f s wall\n"
      "  training: %.3f s CPU per step, %.1f s CPU per epoch (incl. monitor "
      "pass and checkpoint); wall %.3f s per step, %.1f s per epoch; "
      "%.0f min CPU per 100 epochs (%.0f s wall in all)\n",
      spec.id.c_str(), baseline.empty() ? "VTE" : "VTE-MLP",
      static_cast<long long>(vte::PreprocessedLength(spec.max_episode_steps,
                                                     config->preprocessing())),
      vc.model_width(), vc.layers(), vc.heads(), vc.batch_trajectories(),
      vc.transitions_per_trajectory(), steps / log->rows.size(), cache_cpu,
      cache_wall, cpu_epoch / (steps / log->rows.size()), cpu_epoch, 1.0 / rate,
      epoch_seconds, cpu_epoch * 100 / 60.0, total);
  return 0;
}
