// Conditional IQ-Learn update cost: milliseconds per update (critic update
// on an online and an expert batch, actor step, target Polyak step) at the
// configs' network (2 x 256, 10-dimensional conditioning) for the three
// environments' sizes and per-buffer batches 32 (the paper's) to 256. One
// torch and one OpenBLAS thread, as the training jobs run. Both work on the
// calling thread, whose CPU time is printed first: it is less disturbed by
// other jobs sharing the cores than the wall time printed beside it. Beside
// it, the same update in plain PyTorch (bench/off_policy_pytorch_peer.py
// --algo iq, in CPU time too, run right after each case) and the ratio, with
// the goal: 1.5x at 128 + 128 rows, 2x at 32 + 32.
#include <time.h>
#include <torch/torch.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <vector>

#include "absl/time/clock.h"
#include "bench/python_peer.h"
#include "vte/nn/compute_threads.h"
#include "vte/rl/iq_learn.h"
#include "vte/train/replay_buffer.h"
#include "vte/util/malloc_tuning.h"
#include "vte/util/random.h"

namespace vte {
namespace {

constexpr int kCond = 10;

double ThreadCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

double MedianOf(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void Fill(ReplayBuffer& buffer, int obs, int act, Rng& rng) {
  std::vector<float> o(obs), a(act), n(obs), c(kCond);
  for (int i = 0; i < buffer.capacity(); ++i) {
    for (auto& x : o) x = static_cast<float>(rng.Normal());
    for (auto& x : a) x = static_cast<float>(rng.Uniform(-1, 1));
    for (auto& x : n) x = static_cast<float>(rng.Normal());
    for (auto& x : c) x = static_cast<float>(rng.Normal());
    buffer.Add(o, a, 0.0f, n, rng.Uniform() < 0.01, c);
  }
}

void Run(const char* name, int obs, int act, int batch, bool with_peer) {
  IqLearnHyper hyper;  // the defaults: 2 x 256, Hopper's rates
  torch::manual_seed(0);
  IqLearn iq(obs, kCond, act, hyper);
  ReplayBuffer online(10000, obs, act, kCond), expert(10000, obs, act, kCond);
  Rng rng(1);
  Fill(online, obs, act, rng);
  Fill(expert, obs, act, rng);
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(2);
  auto update = [&] {
    const ReplayBatch& p = online.Sample(batch, rng);
    const ReplayBatch& e = expert.Sample(batch, rng);
    iq.Update(p, e, gen).status().IgnoreError();  // one process: no error
  };
  for (int i = 0; i < 50; ++i) update();
  std::vector<double> wall_ms, cpu_ms;
  auto measure = [&] {
    for (int r = 0; r < 5; ++r) {
      const int iters = batch >= 128 ? 50 : 100;
      const absl::Time t0 = absl::Now();
      const double c0 = ThreadCpuSeconds();
      for (int i = 0; i < iters; ++i) update();
      cpu_ms.push_back(1000.0 * (ThreadCpuSeconds() - c0) / iters);
      wall_ms.push_back(1000.0 * absl::ToDoubleSeconds(absl::Now() - t0) /
                        iters);
    }
    return 1000.0 / MedianOf(cpu_ms);
  };
  const PeerComparison c = CompareWithPeer("iq", {name, obs, act, batch}, "cpu",
                                           with_peer ? 3 : 0, measure);
  if (!c.why.empty()) std::fprintf(stderr, "%s\n", c.why.c_str());
  const double cpu = MedianOf(cpu_ms);
  const double goal = batch == 128 ? 1.5 : batch == 32 ? 2.0 : 0.0;
  std::printf("| %-11s | %3d + %3d | %7.2f | %7.0f | %7.2f | %s\n", name, batch,
              batch, cpu, 1000.0 / cpu, MedianOf(wall_ms),
              PeerCells(c, with_peer, goal).c_str());
  std::fflush(stdout);
}

}  // namespace
}  // namespace vte

int main(int argc, char** argv) {
  // as the training loop runs (malloc_tuning.h); --default_malloc measures
  // glibc's defaults instead
  bool tuned = true, with_peer = true;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--default_malloc") == 0) tuned = false;
    if (std::strcmp(argv[i], "--no_peer") == 0) with_peer = false;
  }
  if (tuned) vte::KeepFreedMemoryForReuse();
  vte::SetComputeThreads(1);
  std::printf("malloc: %s\n",
              tuned ? "freed memory kept for reuse" : "glibc defaults");
  std::printf("threads: %s\n\n", vte::DescribeComputeThreads().c_str());
  std::printf(
      "| env | batch (online + expert) | CPU ms/update | updates/s | wall "
      "ms/update | PyTorch updates/s | ratio |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (int batch : {32, 64, 128, 256}) {
    vte::Run("Hopper", 11, 3, batch, with_peer);
    vte::Run("Walker2d", 17, 6, batch, with_peer);
    vte::Run("HalfCheetah", 17, 6, batch, with_peer);
  }
  return 0;
}
