// The training benchmarks' input (love_bench, vte_bench): a pipeline config,
// its task's spec, and a synthetic dataset of the paper's size with the
// task's dimensions, so that the real training loops can be timed on any
// clone without data/*.h5.
#ifndef VTE_BENCH_SYNTHETIC_DATASET_H_
#define VTE_BENCH_SYNTHETIC_DATASET_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/env/env.h"
#include "vte/v1/pipeline_config.pb.h"

namespace vte::bench {

struct TrainingBenchInput {
  vte::v1::PipelineConfig config;
  EnvSpec spec;
  TrajectoryDataset dataset;
};

// Reads the PipelineConfig at `config_path`, makes its task, and fills
// `trajectories` episodes of standard-normal observations and tanh-normal
// actions (seed 1): full length (the task's episode limit) except a
// `short_fraction` that end between 1/10 and 4/10 of it, as falls do;
// levels cycle low / medium / expert, the first 30 are held-out
// demonstrations, returns are NaN. Errors name the config.
absl::StatusOr<TrainingBenchInput> LoadTrainingBenchInput(
    const std::string& config_path, int64_t trajectories,
    double short_fraction);

}  // namespace vte::bench

#endif  // VTE_BENCH_SYNTHETIC_DATASET_H_
