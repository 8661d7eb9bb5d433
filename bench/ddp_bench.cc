// ddp_bench: data-parallel VTE training steps on this machine, 1 rank
// against 2 (processes on a local port, one torch and one OpenBLAS thread
// each), at a pipeline config's VTE size and batch: samples (trajectories)
// per second, the seconds per step spent waiting for the gradient
// all-reduce after the backward pass, and the bytes all-reduced per step.
// Ends with "speedup N.NNx" (2 ranks over 1) and an estimate for 8 ranks on
// a 10 Gbit/s network from the measured compute and gradient size. With a
// SacConfig (--stage sac), SAC updates instead (Sac::ShareAcross: each rank
// computes half of every global batch), in updates per second.
//
//   ddp_bench --config configs/pipeline_hopper.pbtxt [--steps 40]
//   ddp_bench --stage sac --config configs/sac_hopper.pbtxt [--steps 400]
//   (ddp_bench --worker ... is one rank, started by the above)
#include <torch/torch.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/time/time.h"
#include "bench/random_transitions.h"
#include "vte/dist/data_parallel.h"
#include "vte/dist/distributed_options.h"
#include "vte/dist/process_group.h"
#include "vte/env/tasks.h"
#include "vte/models/vte.h"
#include "vte/nn/compute_threads.h"
#include "vte/rl/sac.h"
#include "vte/rl/sac_training.h"
#include "vte/util/child_process.h"
#include "vte/util/cli.h"
#include "vte/util/malloc_tuning.h"
#include "vte/util/proto_text.h"
#include "vte/util/random.h"
#include "vte/util/status_macros.h"
#include "vte/v1/pipeline_config.pb.h"

namespace {

struct WorkerResult {
  double samples_per_second = 0, wait_per_step = 0;
  int64_t gradient_bytes = 0;
};

// Runs `step` `warmup` + `steps` times; the seconds of the last `steps`,
// which the ranks start together (`on_start` runs then).
absl::StatusOr<double> TimedSteps(vte::ProcessGroup* group, int warmup,
                                  int steps,
                                  const std::function<absl::Status()>& step,
                                  const std::function<void()>& on_start) {
  std::chrono::steady_clock::time_point start;
  for (int s = 0; s < warmup + steps; ++s) {
    if (s == warmup) {
      if (group != nullptr) VTE_RETURN_IF_ERROR(group->Barrier());
      start = std::chrono::steady_clock::now();
      on_start();
    }
    VTE_RETURN_IF_ERROR(step());
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
      .count();
}

// One rank: `steps` optimiser steps (after 3 warm-up steps) on random
// features of the config's shape, global batch = batch_trajectories.
absl::StatusOr<WorkerResult> RunWorker(const vte::v1::PipelineConfig& pc,
                                       vte::ProcessGroup* group, int steps) {
  vte::v1::VteConfig config = pc.vte();
  config.set_input(vte::v1::VteConfig::SKILL_LOGITS);
  const vte::VteDims dims{11, 3, pc.love().num_skills()};
  torch::manual_seed(1);
  vte::Vte model(config, dims);
  torch::optim::Adam opt(model->parameters(),
                         torch::optim::AdamOptions(config.lr()));
  auto dp = vte::DataParallel::Create(group, *model);
  if (!dp.ok()) return dp.status();
  const int64_t batch = config.batch_trajectories(),
                k = config.transitions_per_trajectory(),
                t = pc.preprocessing().max_steps();
  const vte::Shard mine =
      vte::ShardOf(batch, (*dp)->rank(), (*dp)->world_size());
  const torch::Tensor features =
      torch::randn({mine.size(), t, model->feature_dim()});
  const torch::Tensor mask = torch::ones({mine.size(), t}, torch::kBool);
  const torch::Tensor obs = torch::randn({mine.size(), k, dims.obs_dim});
  const torch::Tensor act =
      0.9 * torch::tanh(torch::randn({mine.size(), k, dims.act_dim}));
  model->train();
  double wait_before = 0;
  VTE_ASSIGN_OR_RETURN(
      const double secs,
      TimedSteps(
          group, 3, steps,
          [&]() -> absl::Status {
            const vte::VteLossTerms l =
                model->Loss(features, mask, obs, act, true, mine.begin, batch);
            opt.zero_grad();
            VTE_RETURN_IF_ERROR(
                (*dp)->Backward(l.loss * vte::LossScale(mine.size(), batch,
                                                        (*dp)->world_size())));
            opt.step();
            return absl::OkStatus();
          },
          [&] { wait_before = (*dp)->wait_seconds(); }));
  return WorkerResult{batch * steps / secs,
                      ((*dp)->wait_seconds() - wait_before) / steps,
                      (*dp)->gradient_bytes()};
}

// One rank of SAC: `steps` updates (after 20 warm-up ones) on a replay
// buffer of random transitions of the task's shape, the same on every rank.
absl::StatusOr<WorkerResult> RunSacWorker(const vte::v1::SacConfig& config,
                                          vte::ProcessGroup* group, int steps) {
  auto env = vte::MakeEnv(config.off_policy().env());
  if (!env.ok()) return env.status();
  const int obs = (*env)->spec().obs_dim, act = (*env)->spec().act_dim;
  torch::manual_seed(1);
  vte::Sac sac(obs, act, vte::SacHyper::FromConfig(config));
  if (auto s = sac.ShareAcross(group); !s.ok()) return s;
  vte::ReplayBuffer buffer(20000, obs, act);
  vte::Rng rng(1);
  vte::bench::AddRandomTransitions(buffer, obs, act, 20000, rng);
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(2);
  const int batch = config.off_policy().batch_size();
  double wait_before = 0;
  VTE_ASSIGN_OR_RETURN(
      const double secs,
      TimedSteps(
          group, 20, steps,
          [&] { return sac.Update(buffer.Sample(batch, rng), gen).status(); },
          [&] { wait_before = sac.gradient_wait_seconds(); }));
  return WorkerResult{steps / secs,
                      (sac.gradient_wait_seconds() - wait_before) / steps,
                      sac.gradient_bytes()};
}

int Worker(const std::string& stage, const std::string& config_path, int steps,
           int batch, const std::string& out) {
  vte::SetComputeThreads(1);
  vte::KeepFreedMemoryForReuse();  // as vte-trainer runs
  auto fail = [](const absl::Status& s, int code) {
    std::cerr << s.message() << "\n";
    return code;
  };
  auto options = vte::ResolveDistributedOptions({});
  if (!options.ok()) return fail(options.status(), 2);
  // the stage's config, and its rank's run
  std::function<absl::StatusOr<WorkerResult>(vte::ProcessGroup*)> run;
  if (stage == "sac") {
    auto config = vte::ReadSacConfig(config_path);
    if (!config.ok()) return fail(config.status(), 2);
    if (batch > 0) config->mutable_off_policy()->set_batch_size(batch);
    run = [c = *config, steps](vte::ProcessGroup* g) {
      return RunSacWorker(c, g, steps);
    };
  } else {
    auto pc = vte::ReadTextProto<vte::v1::PipelineConfig>(config_path);
    if (!pc.ok()) return fail(pc.status(), 2);
    run = [c = *pc, steps](vte::ProcessGroup* g) {
      return RunWorker(c, g, steps);
    };
  }
  auto group = vte::ProcessGroup::Join(*options, 1);
  if (!group.ok()) return fail(group.status(), 1);
  auto r = run(options->distributed() ? group->get() : nullptr);
  if (!r.ok()) return fail(r.status(), 1);
  std::ofstream(out) << r->samples_per_second << " " << r->wait_per_step << " "
                     << r->gradient_bytes << "\n";
  return 0;
}

// `world` workers of this binary; rank 0's result.
absl::StatusOr<WorkerResult> Launch(const std::string& self,
                                    const std::string& stage,
                                    const std::string& config, int steps,
                                    int batch, int world, int port) {
  const std::string dir = absl::StrCat("/tmp/ddp_bench_", getpid(), "_", world);
  std::vector<std::unique_ptr<vte::ChildProcess>> ranks;
  // one BLAS thread from the start: a pool created and then shrunk spins
  // and costs a single rank about 10 %
  setenv("OPENBLAS_NUM_THREADS", "1", 1);
  setenv("OMP_NUM_THREADS", "1", 1);
  for (int r = 0; r < world; ++r) {
    setenv("RANK", absl::StrCat(r).c_str(), 1);
    setenv("WORLD_SIZE", absl::StrCat(world).c_str(), 1);
    setenv("MASTER_PORT", absl::StrCat(port).c_str(), 1);
    auto child = vte::ChildProcess::Spawn(
        {self, "--worker", "--stage", stage, "--config", config, "--steps",
         absl::StrCat(steps), "--batch", absl::StrCat(batch), "--out",
         absl::StrCat(dir, ".", r)},
        {absl::StrCat(dir, ".", r, ".log"), absl::StrCat(dir, ".", r, ".log")});
    if (!child.ok()) return child.status();
    ranks.push_back(std::move(*child));
  }
  for (auto& r : ranks) {
    auto code = r->Wait(absl::Minutes(30));
    if (!code.ok()) return code.status();
    if (*code != 0)
      return absl::InternalError(absl::StrCat("a rank failed: ", r->LogTail()));
  }
  std::ifstream in(dir + ".0");
  WorkerResult w;
  in >> w.samples_per_second >> w.wait_per_step >> w.gradient_bytes;
  return w;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_path, out, stage = "vte";
  int64_t steps = 0, port = 29731, repeats = 3, batch = 0;
  bool worker = false;
  vte::FlagSet flags;
  flags.String("stage", &stage, "\"vte\" or \"sac\"");
  flags.String("config", &config_path,
               "PipelineConfig (vte) or SacConfig (sac) text proto");
  flags.Int("steps", &steps,
            "timed optimiser steps per run (0: 40 for vte, 400 for sac)");
  flags.Int("port", &port, "rendezvous port of the 2-rank run");
  flags.Int("batch", &batch, "sac: override the config's batch_size (0: keep)");
  flags.Int("repeats", &repeats,
            "runs of each world size, alternating; the medians are shown");
  flags.Bool("worker", &worker, "run as one rank (internal)");
  flags.String("out", &out, "worker: result file");
  std::vector<std::string> args(argv + 1, argv + argc);
  if (auto s = flags.Parse(args); !s.ok() || config_path.empty()) {
    std::cerr << "ddp_bench --config FILE [--steps N]\n" << flags.Usage();
    return 2;
  }
  if (stage != "vte" && stage != "sac") {
    std::cerr << "--stage must be vte or sac, got " << stage << "\n";
    return 2;
  }
  if (steps <= 0) steps = stage == "sac" ? 400 : 40;
  if (worker) {
    return Worker(stage, config_path, static_cast<int>(steps),
                  static_cast<int>(batch), out);
  }
  const std::string self = "/proc/self/exe";
  char path[4096];
  const ssize_t n = readlink(self.c_str(), path, sizeof(path) - 1);
  const std::string exe = n > 0 ? std::string(path, n) : argv[0];
  // alternate 1 and 2 ranks so that a slow spell of the machine hits both
  std::vector<WorkerResult> ones, twos;
  for (int64_t k = 0; k < std::max<int64_t>(1, repeats); ++k) {
    for (int world : {1, 2}) {
      auto r = Launch(exe, stage, config_path, static_cast<int>(steps),
                      static_cast<int>(batch), world, static_cast<int>(port));
      if (!r.ok()) {
        std::cerr << r.status().message() << "\n";
        return 1;
      }
      (world == 1 ? ones : twos).push_back(*r);
    }
  }
  auto median = [](std::vector<WorkerResult> v) {
    std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
      return a.samples_per_second < b.samples_per_second;
    });
    return v[v.size() / 2];
  };
  const WorkerResult one_median = median(ones), two_median = median(twos);
  const WorkerResult* one = &one_median;
  const WorkerResult* two = &two_median;
  const double speedup = two->samples_per_second / one->samples_per_second;
  if (stage == "sac") {
    std::printf(
        "SAC data-parallel updates, %s, batch %d (one thread per rank; "
        "medians of %d runs)\n"
        "  1 rank : %8.1f updates/s\n"
        "  2 ranks: %8.1f updates/s, %.2f MB all-reduced per update, "
        "gradient all-reduce wait %.2f ms per update\n"
        "speedup %.2fx\n",
        config_path.c_str(), static_cast<int>(batch > 0 ? batch : 256),
        static_cast<int>(ones.size()), one->samples_per_second,
        two->samples_per_second, two->gradient_bytes / 1e6,
        1e3 * two->wait_per_step, speedup);
    return 0;
  }
  // 8 ranks: each computes 1/8 of the batch; a ring all-reduce moves
  // 2 (N - 1) / N of the gradient bytes per rank, here not overlapped
  const double step1 = 1.0 / one->samples_per_second;  // seconds per sample
  auto pc = vte::ReadTextProto<vte::v1::PipelineConfig>(config_path);
  const double vte_batch = pc.ok() ? pc->vte().batch_trajectories() : 16;
  const double compute8 = step1 * vte_batch / 8;
  const double comm8 = 2.0 * 7 / 8 * two->gradient_bytes * 8 / 10e9 + 8 * 50e-6;
  const double speedup8 = (step1 * vte_batch) / (compute8 + comm8);
  std::printf(
      "VTE data-parallel steps, %s (global batch %g trajectories, one thread "
      "per rank; medians of %d runs)\n"
      "  1 rank : %8.1f trajectories/s\n"
      "  2 ranks: %8.1f trajectories/s, all-reduce wait %.2f ms per step "
      "after the backward pass, %.2f MB all-reduced per step\n"
      "  8 ranks on 10 Gbit/s (estimate: compute / 8 + ring all-reduce %.2f "
      "ms, not overlapped): speedup %.1fx\n"
      "speedup %.2fx (goal >= 1.70x)\n",
      config_path.c_str(), vte_batch, static_cast<int>(ones.size()),
      one->samples_per_second, two->samples_per_second,
      1e3 * two->wait_per_step, two->gradient_bytes / 1e6, 1e3 * comm8,
      speedup8, speedup);
  return 0;
}
