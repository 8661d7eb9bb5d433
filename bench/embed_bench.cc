// embed_bench: the cost of Embed for the shipped VTE bundle of each
// environment, beside its FLOP limit. The FLOPs of one Embed (LOVE extractor
// plus VTE encoder at the manifest's config and the encoded length of the
// trajectory) are counted from the layer shapes; the limit is a single-core
// sgemm of the dominant layer's shape in the same run (as sac_bench does).
// Two figures per bundle:
//   batched: 64 trajectories x 1000 steps per call, one worker (one torch
//            and one OpenBLAS thread): the share of the FLOP limit reached;
//   single:  one 1000-step trajectory per call, one call at a time: p50,
//            as a server worker runs it with the other core idle (it may
//            borrow it, vte/util/spare_cores.h), beside the same call kept
//            to one core.
//
//   embed_bench [--models models] [--names hopper,walker2d,halfcheetah]
//               [--steps 1000] [--batch 64] [--calls 40]
#include <torch/torch.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/nn/compute_threads.h"
#include "vte/util/cli.h"
#include "vte/util/malloc_tuning.h"
#include "vte/util/random.h"
#include "vte/util/spare_cores.h"
#include "vte/util/version_folders.h"

namespace vte {
namespace {

using v1::ModelManifest;

// One matrix product of the count: FLOPs per trajectory and its gemm shape
// (M rows per trajectory x K x N).
struct Layer {
  std::string name;
  double flops = 0.0;
  int64_t m = 0, k = 0, n = 0;
};

// 2 M K N per product, per trajectory of `t` encoded steps.
Layer Gemm(const std::string& name, int64_t t, int64_t k, int64_t n,
           double times = 1.0) {
  return {name, times * 2.0 * t * k * n, t, k, n};
}

std::vector<Layer> EmbedLayers(const ModelManifest& m, int64_t t) {
  const auto& l = m.love();
  const auto& v = m.vte();
  const int64_t h = l.hidden(), o = m.obs_dim(), a = m.act_dim();
  const int64_t skills = l.num_skills(), fw = v.feature_width();
  const int64_t w = v.model_width(), f = v.ffn_width();
  std::vector<Layer> layers = {
      // LOVE (Extract): encoders, combine(a_{t-1}, x_t) and combine(a_t, x_t)
      Gemm("love obs/action encoders", t, o + a, h),
      Gemm("love combine", t, 2 * h, h, 2.0),
      Gemm("love boundary convs", t, h * l.boundary_kernel(), h,
           l.boundary_conv_layers()),
      Gemm("love boundary logits", t, 3 * h, 2),
      // the bidirectional GRU: input and recurrent products, two directions
      Gemm("love GRU", t, h, 3 * h, 4.0),
      Gemm("love skill features", t, 2 * h, 128),
      Gemm("love skill features 2", t, 128, h),
      Gemm("love codebook distances", t, h, skills),
      // VTE encoder
      Gemm("vte input MLPs", t, skills + 2, fw),
      Gemm("vte input MLPs 2", t, fw, fw, 2.0),
  };
  if (2 * fw != w) layers.push_back(Gemm("vte input projection", t, 2 * fw, w));
  const double blocks = v.layers();
  layers.push_back(Gemm("vte qkv", t, w, 3 * w, blocks));
  layers.push_back(
      Gemm("vte attention scores and values", t, w, t, 2.0 * blocks));
  layers.push_back(Gemm("vte attention out", t, w, w, blocks));
  layers.push_back(Gemm("vte ffn", t, w, f, 2.0 * blocks));
  return layers;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Single-core sgemm GFLOP/s of [m, k] x [k, n].
double SgemmGflops(int64_t m, int64_t k, int64_t n) {
  auto x = torch::randn({m, k}), y = torch::randn({k, n});
  auto out = torch::empty({m, n});
  const double flops = 2.0 * m * k * n;
  const int iters = std::max<int64_t>(3, static_cast<int64_t>(2e9 / flops));
  torch::mm_out(out, x, y);
  std::vector<double> rates;
  for (int r = 0; r < 5; ++r) {
    const absl::Time t0 = absl::Now();
    for (int i = 0; i < iters; ++i) torch::mm_out(out, x, y);
    rates.push_back(flops * iters / absl::ToDoubleSeconds(absl::Now() - t0) /
                    1e9);
  }
  return Median(rates);
}

struct Options {
  std::string models;
  std::vector<std::string> names;
  int64_t steps = 1000, batch = 64, calls = 40;
};

int BenchOne(const Options& o, const std::string& name) {
  auto folders = ListVersionFolders(o.models + "/" + name);
  if (!folders.ok() || folders->empty()) {
    absl::PrintF("%s: no bundle under %s/%s\n", name, o.models, name);
    return 1;
  }
  const std::string dir = folders->back().path;
  auto bundle = LoadBundle(dir);
  if (!bundle.ok()) {
    absl::PrintF("%s: %s\n", dir, bundle.status().message());
    return 1;
  }
  const ModelManifest& m = (*bundle)->manifest();
  if (m.encoder() != ModelManifest::VTE) {
    absl::PrintF("%s: encoder %s, not VTE: skipped\n", dir,
                 ModelManifest::Encoder_Name(m.encoder()));
    return 0;
  }
  const int64_t t = (*bundle)->EncodedSteps(o.steps);
  const std::vector<Layer> layers = EmbedLayers(m, t);
  double flops = 0.0;
  const Layer* dominant = &layers[0];
  for (const Layer& l : layers) {
    flops += l.flops;
    if (l.flops > dominant->flops) dominant = &l;
  }

  // random trajectories of the task's sizes
  Rng rng(7);
  std::vector<std::vector<float>> obs(o.batch), act(o.batch);
  std::vector<TrajectoryInput> inputs;
  for (int64_t i = 0; i < o.batch; ++i) {
    obs[i].resize(o.steps * m.obs_dim());
    act[i].resize(o.steps * m.act_dim());
    for (float& x : obs[i]) x = static_cast<float>(rng.Normal());
    for (float& x : act[i]) x = static_cast<float>(rng.Uniform(-1, 1));
    inputs.push_back({obs[i], act[i], o.steps, {}});
  }
  std::vector<float> mu, logvar;
  auto embed = [&](int64_t n) {
    const absl::Time t0 = absl::Now();
    const absl::Status s = (*bundle)->Embed(
        absl::MakeConstSpan(inputs).subspan(0, n), &mu, &logvar);
    if (!s.ok()) {
      std::cerr << "Embed: " << s.message() << "\n";
      std::exit(1);
    }
    return absl::ToDoubleSeconds(absl::Now() - t0);
  };
  // single calls as a server worker runs them: holding a core, and with the
  // other one idle to borrow (vte/util/spare_cores.h), alternating with
  // calls that may not borrow
  std::vector<double> single, single_alone;
  {
    vte::SpareCores::Busy worker;
    embed(1);
    for (int64_t c = 0; c < o.calls; ++c) {
      vte::SpareCores::Enable(2);
      single.push_back(embed(1));
      vte::SpareCores::Enable(0);
      single_alone.push_back(embed(1));
    }
  }
  std::vector<double> batched;
  for (int r = 0; r < 5; ++r) batched.push_back(embed(o.batch));
  const double single_s = Median(single), batched_s = Median(batched),
               alone_s = Median(single_alone);
  // the limit: the faster of the dominant shape per trajectory and stacked
  // over the batch (the stricter yardstick)
  const double limit_single =
      SgemmGflops(dominant->m, dominant->k, dominant->n);
  const double limit_batched =
      std::max(limit_single,
               SgemmGflops(o.batch * dominant->m, dominant->k, dominant->n));
  const double rate_batched = flops * o.batch / batched_s / 1e9;
  const double rate_single = flops / single_s / 1e9;

  absl::PrintF("## %s (%s; %d steps -> %d encoded)\n", name, dir, o.steps, t);
  absl::PrintF(
      "one Embed: %.1f MFLOP; dominant layer %s (%.0f%%): sgemm "
      "[%d (or %d) x %d] x [%d x %d]\n",
      flops / 1e6, dominant->name, 100.0 * dominant->flops / flops, dominant->m,
      o.batch * dominant->m, dominant->k, dominant->k, dominant->n);
  absl::PrintF(
      "| call | ms per call | trajectories/s | GFLOP/s | sgemm "
      "GFLOP/s | of the limit |\n|---|---|---|---|---|---|\n");
  absl::PrintF("| %d x %d steps | %.1f | %.1f | %.1f | %.1f | %.0f%% |\n",
               o.batch, o.steps, 1e3 * batched_s, o.batch / batched_s,
               rate_batched, limit_batched,
               100.0 * rate_batched / limit_batched);
  absl::PrintF(
      "| 1 x %d steps (p50), one core | %.1f | %.1f | %.1f | %.1f | "
      "%.0f%% |\n",
      o.steps, 1e3 * alone_s, 1.0 / alone_s, flops / alone_s / 1e9,
      limit_single, 100.0 * flops / alone_s / 1e9 / limit_single);
  absl::PrintF(
      "| 1 x %d steps (p50), an idle core to borrow | %.1f | %.1f | "
      "%.1f | %.1f | %.0f%% |\n",
      o.steps, 1e3 * single_s, 1.0 / single_s, rate_single, limit_single,
      100.0 * rate_single / limit_single);
  absl::PrintF("batched: %.0f %% of the FLOP limit (goal >= 50 %%)\n",
               100.0 * rate_batched / limit_batched);
  absl::PrintF(
      "single: p50 %.1f ms (goal <= 8 ms; %.1f ms on one core, "
      "%.2fx)\n\n",
      1e3 * single_s, 1e3 * alone_s, alone_s / single_s);
  return 0;
}

}  // namespace
}  // namespace vte

int main(int argc, char** argv) {
  vte::Options o;
  o.models = std::string(VTE_SOURCE_ROOT) + "/models";
  std::string names = "hopper,walker2d,halfcheetah";
  vte::FlagSet flags;
  flags.String("models", &o.models, "model repository root");
  flags.String("names", &names, "models to time, comma separated");
  flags.Int("steps", &o.steps, "steps per trajectory");
  flags.Int("batch", &o.batch, "trajectories per batched call");
  flags.Int("calls", &o.calls, "single calls timed");
  bool default_malloc = false;
  flags.Bool("default_malloc", &default_malloc,
             "glibc's malloc defaults (page-faults large tensors back in)");
  std::vector<std::string> args(argv + 1, argv + argc);
  if (auto s = flags.Parse(args);
      !s.ok() || o.steps < 1 || o.batch < 1 || o.calls < 1) {
    std::cerr << "embed_bench [flags]\n" << flags.Usage();
    return 2;
  }
  o.names = absl::StrSplit(names, ',', absl::SkipEmpty());
  const bool tuned = !default_malloc;
  if (tuned) vte::KeepFreedMemoryForReuse();
  vte::SetComputeThreads(1);
  absl::PrintF(
      "malloc: %s\n",
      tuned ? "freed memory kept for reuse (as vte-server)" : "glibc defaults");
  absl::PrintF("threads: %s\n\n", vte::DescribeComputeThreads());
  int rc = 0;
  for (const std::string& name : o.names) rc |= vte::BenchOne(o, name);
  return rc;
}
