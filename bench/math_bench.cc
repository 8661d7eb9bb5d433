// Time of the embedding-analysis math on report-sized inputs: exact t-SNE of
// N points (default 930, the size of a report's embedding set) in dimension
// 10, and for reference its input-affinity stage alone, PCA of the same
// points and the exact W2 distance between two such sets (Hungarian).
//
// The points are Gaussian clusters (unit spread, centres 6 apart on distinct
// axes) so that t-SNE sees structure like real embeddings. Each figure is
// the median over repetitions of this thread's CPU time (--clock=wall for
// elapsed time).
//
//   math_bench [--n=930] [--dim=10] [--clusters=6] [--reps=3] [--seed=1]
//              [--clock=cpu|wall]
#include <time.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "vte/math/pca.h"
#include "vte/math/tsne.h"
#include "vte/math/wasserstein.h"
#include "vte/util/cli.h"
#include "vte/util/random.h"

namespace vte {
namespace {

using Matrix = std::vector<std::vector<double>>;

struct Config {
  int n = 930;
  int dim = 10;
  int clusters = 6;
  int reps = 3;
  int64_t seed = 1;
  std::string clock = "cpu";
};

double Now(clockid_t id) {
  timespec ts;
  clock_gettime(id, &ts);
  return static_cast<double>(ts.tv_sec) +
         1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Timing {
  double median = 0.0, min = 0.0, max = 0.0;
};

// Runs `work` `reps` times; false from `work` aborts.
bool Time(const Config& cfg, const std::function<bool()>& work, Timing* t) {
  const clockid_t id =
      cfg.clock == "cpu" ? CLOCK_THREAD_CPUTIME_ID : CLOCK_MONOTONIC;
  std::vector<double> seconds;
  for (int r = 0; r < cfg.reps; ++r) {
    const double start = Now(id);
    if (!work()) return false;
    seconds.push_back(Now(id) - start);
  }
  std::sort(seconds.begin(), seconds.end());
  t->median = seconds[seconds.size() / 2];
  t->min = seconds.front();
  t->max = seconds.back();
  return true;
}

Matrix Clusters(const Config& cfg, Rng& rng) {
  Matrix points(cfg.n, std::vector<double>(cfg.dim));
  for (int i = 0; i < cfg.n; ++i) {
    for (double& v : points[i]) v = rng.Normal();
    points[i][(i % cfg.clusters) % cfg.dim] += 6.0;
  }
  return points;
}

void PrintRow(const char* what, const Timing& t) {
  std::printf("| %s | %.1f | %.1f-%.1f |\n", what, 1e3 * t.median, 1e3 * t.min,
              1e3 * t.max);
}

int Main(int argc, char** argv) {
  Config cfg;
  FlagSet flags;
  flags.Int("n", &cfg.n, "points per set");
  flags.Int("dim", &cfg.dim, "dimension of the points");
  flags.Int("clusters", &cfg.clusters, "Gaussian clusters in the points");
  flags.Int("reps", &cfg.reps, "repetitions of each measurement");
  flags.Int("seed", &cfg.seed, "seed of the points and of t-SNE");
  flags.String("clock", &cfg.clock,
               "cpu (this thread's CPU time) or wall (elapsed time)");
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (int rc =
          ParseCommandFlags("math_bench", "[--flag=value ...]", args, flags);
      rc >= 0) {
    return rc;
  }
  if (cfg.n < 32 || cfg.dim <= 0 || cfg.clusters <= 0 || cfg.reps <= 0) {
    std::fprintf(stderr,
                 "math_bench: --n must be >= 32 and --dim, --clusters, --reps "
                 "positive\n");
    return 2;
  }
  if (cfg.clock != "cpu" && cfg.clock != "wall") {
    std::fprintf(stderr, "math_bench: --clock must be cpu or wall, not '%s'\n",
                 cfg.clock.c_str());
    return 2;
  }

  Rng rng(static_cast<uint64_t>(cfg.seed));
  const Matrix a = Clusters(cfg, rng), b = Clusters(cfg, rng);
  TsneOptions tsne;
  tsne.seed = static_cast<uint64_t>(cfg.seed);
  std::string error;
  auto fail = [&](const absl::Status& s) {
    error = s.ToString();
    return false;
  };

  Timing affinities, full, pca, w2;
  const bool ok =
      Time(
          cfg,
          [&] {
            auto p = internal::ConditionalProbabilities(a, tsne.perplexity);
            return p.ok() || fail(p.status());
          },
          &affinities) &&
      Time(
          cfg,
          [&] {
            auto y = Tsne(a, tsne);
            return y.ok() || fail(y.status());
          },
          &full) &&
      Time(
          cfg,
          [&] {
            auto r = Pca(a, 2);
            return r.ok() || fail(r.status());
          },
          &pca) &&
      Time(
          cfg,
          [&] {
            auto w = WassersteinDistance(a, b, 2);
            return w.ok() || fail(w.status());
          },
          &w2);
  if (!ok) {
    std::fprintf(stderr, "math_bench: %s\n", error.c_str());
    return 1;
  }

  std::printf(
      "N = %d points of dimension %d (%d Gaussian clusters); %d repetitions; "
      "%s clock; t-SNE perplexity %g, %d iterations\n\n",
      cfg.n, cfg.dim, cfg.clusters, cfg.reps,
      cfg.clock == "cpu" ? "thread CPU" : "wall", tsne.perplexity,
      tsne.iterations);
  std::printf("| Step | median ms | min-max ms |\n|---|--:|--:|\n");
  PrintRow("t-SNE (exact, affinities + optimisation)", full);
  PrintRow("t-SNE input affinities alone", affinities);
  PrintRow("PCA to 2 components", pca);
  PrintRow("W2 between two sets of N (Hungarian)", w2);
  std::printf("\nt-SNE: %.2f ms per gradient iteration (after affinities)\n",
              1e3 * (full.median - affinities.median) / tsne.iterations);
  return 0;
}

}  // namespace
}  // namespace vte

int main(int argc, char** argv) { return vte::Main(argc, argv); }
