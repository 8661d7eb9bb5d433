// SAC gradient updates per second (2 x 256 hidden, Hopper and Walker2d sizes,
// batches 256 / 128 / 64) and the FLOP rate they achieve, beside a plain
// single-core matmul of the same layer sizes (the sgemm limit) and beside
// the same update written in plain PyTorch (bench/off_policy_pytorch_peer.py,
// CleanRL's SAC, run right after each case), with the goal ratio: 1.5x at
// batch 256, 2x at 64. One torch and one OpenBLAS thread, as the training
// jobs run.
#include <torch/torch.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <vector>

#include "absl/time/clock.h"
#include "bench/python_peer.h"
#include "bench/random_transitions.h"
#include "vte/nn/compute_threads.h"
#include "vte/rl/sac.h"
#include "vte/train/replay_buffer.h"
#include "vte/util/malloc_tuning.h"
#include "vte/util/random.h"

namespace vte {
namespace {

// FLOPs of one update: forward 2*B*in*out per linear layer, backward twice
// that; the actor step needs only input gradients through the critics.
double UpdateFlops(int b, int obs, int act, int h) {
  const double actor = 2.0 * b * (obs * h + h * h + h * 2 * act);
  const double critics = 2.0 * 2.0 * b * ((obs + act) * h + h * h + h);
  const double target = actor + critics;     // no grad
  const double critic_step = 3.0 * critics;  // forward + backward
  const double actor_step =
      3.0 * actor + 2.0 * critics;  // critic fwd + input grads
  return target + critic_step + actor_step;
}

double MedianOf(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// GFLOP/s of a [b, h] x [h, h] matmul (the dominant layer shape).
double MatmulGflops(int b, int h) {
  auto x = torch::randn({b, h});
  auto w = torch::randn({h, h});
  auto y = torch::empty({b, h});
  for (int i = 0; i < 50; ++i) torch::mm_out(y, x, w);
  std::vector<double> rates;
  for (int r = 0; r < 5; ++r) {
    const int iters = 2000;
    const absl::Time t0 = absl::Now();
    for (int i = 0; i < iters; ++i) torch::mm_out(y, x, w);
    const double s = absl::ToDoubleSeconds(absl::Now() - t0);
    rates.push_back(2.0 * b * h * h * iters / s / 1e9);
  }
  return MedianOf(rates);
}

// The goal ratio to the PyTorch peer at this batch (0: none).
double GoalRatio(int batch) {
  return batch == 256 ? 1.5 : batch == 64 ? 2.0 : 0.0;
}

void Run(const char* name, int obs, int act, int batch, bool with_peer) {
  SacHyper hyper;
  hyper.hidden_width = 256;
  torch::manual_seed(0);
  Sac sac(obs, act, hyper);
  ReplayBuffer buffer(10000, obs, act);
  Rng rng(1);
  vte::bench::AddRandomTransitions(buffer, obs, act, 10000, rng);
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(2);
  // one process: an update cannot fail
  for (int i = 0; i < 50; ++i)
    sac.Update(buffer.Sample(batch, rng), gen).status().IgnoreError();
  auto measure = [&] {
    std::vector<double> rates;
    for (int r = 0; r < 5; ++r) {
      const int iters = batch >= 256 ? 200 : 400;
      const absl::Time t0 = absl::Now();
      for (int i = 0; i < iters; ++i)
        sac.Update(buffer.Sample(batch, rng), gen).status().IgnoreError();
      rates.push_back(iters / absl::ToDoubleSeconds(absl::Now() - t0));
    }
    return MedianOf(rates);
  };
  const PeerComparison c = CompareWithPeer("sac", {name, obs, act, batch},
                                           "wall", with_peer ? 3 : 0, measure);
  if (!c.why.empty()) std::fprintf(stderr, "%s\n", c.why.c_str());
  const double ups = c.ours;
  const double gflops = ups * UpdateFlops(batch, obs, act, 256) / 1e9;
  const double limit = MatmulGflops(batch, 256);
  std::printf("| %-8s | %5d | %8.1f | %7.2f | %7.1f | %7.1f | %5.0f%% | %s\n",
              name, batch, ups, 1000.0 / ups, gflops, limit,
              100.0 * gflops / limit,
              PeerCells(c, with_peer, GoalRatio(batch)).c_str());
  std::fflush(stdout);
}

}  // namespace
}  // namespace vte

int main(int argc, char** argv) {
  vte::SetComputeThreads(1);
  // as vte-trainer runs (malloc_tuning.h); --default_malloc measures glibc's
  // defaults, which page-fault the update's buffers back in every update
  bool tuned = true, with_peer = true;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--default_malloc") == 0) tuned = false;
    if (std::strcmp(argv[i], "--no_peer") == 0) with_peer = false;
  }
  if (tuned) vte::KeepFreedMemoryForReuse();
  std::printf("threads: %s; malloc: %s\n\n",
              vte::DescribeComputeThreads().c_str(),
              tuned ? "freed memory kept for reuse" : "glibc defaults");
  std::printf(
      "| env      | batch | updates/s | ms/update | GFLOP/s | sgemm GFLOP/s | "
      "of sgemm | PyTorch updates/s | ratio |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (int batch : {256, 128, 64}) {
    vte::Run("Hopper", 11, 3, batch, with_peer);
    vte::Run("Walker2d", 17, 6, batch, with_peer);
  }
  return 0;
}
