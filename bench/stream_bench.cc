// StreamEmbed's cost and use, in process through the served Bundle
// interface (what a stream update runs):
//  1. update latency as the trajectory grows to 1000 steps: one update
//     (Embed + Classify + PredictReturn of all steps so far) at each length,
//     and the mean cost per update of a whole 1000-step stream with an
//     update every step, recomputing every time versus reusing the last
//     update while the steps the encoder sees do not change
//     (Bundle::EncodedSteps; exact);
//  2. how many steps a held-out trajectory needs before its level is
//     classified correctly: the accuracy of the level read from each
//     prefix of the held-out demonstrations (split 1), per level, as an SVG
//     line plot, and the steps after which the classification stays right.
//
//   stream_bench --bundle DIR --dataset FILE [--lengths=1,10,...,1000]
//                [--reps=5] [--grid=8] [--svg=FILE] [--title=...]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/nn/compute_threads.h"
#include "vte/plot/plot.h"
#include "vte/serving/servable.h"
#include "vte/util/cli.h"

namespace vte {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point a, Clock::time_point b) {
  return 1e3 * std::chrono::duration<double>(b - a).count();
}

// One stream update of the first `steps` steps of episode `e`.
absl::Status Update(const Bundle& b, const TrajectoryDataset& ds, int e,
                    int64_t steps, int* level) {
  const int obs = ds.attrs.obs_dim, act = ds.attrs.act_dim;
  const TrajectoryInput t{ds.EpisodeObservations(e).subspan(0, steps * obs),
                          ds.EpisodeActions(e).subspan(0, steps * act), steps,
                          ds.EpisodeRewards(e).subspan(0, steps)};
  std::vector<float> mu, logvar, probs, ret;
  if (auto s = b.Embed({t}, &mu, &logvar); !s.ok()) return s;
  if (auto s = b.Classify(mu, &probs); !s.ok()) return s;
  if (auto s = b.PredictReturn(mu, &ret); !s.ok()) return s;
  *level = static_cast<int>(std::max_element(probs.begin(), probs.end()) -
                            probs.begin());
  return absl::OkStatus();
}

int Main(int argc, char** argv) {
  std::string bundle_dir, dataset, lengths = "1,10,50,100,250,500,750,1000",
                                   svg, title;
  int reps = 5, grid = 8;
  FlagSet flags;
  flags.String("bundle", &bundle_dir, "bundle version folder (required)");
  flags.String("dataset", &dataset, "its dataset (required)");
  flags.String("lengths", &lengths, "trajectory lengths to time an update at");
  flags.Int("reps", &reps, "repetitions per length (median reported)");
  flags.Int("grid", &grid, "prefix step of the classification curve");
  flags.String("svg", &svg, "write the accuracy-vs-steps plot here");
  flags.String("title", &title, "plot title");
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (int rc = ParseCommandFlags(
          "stream_bench", "--bundle DIR --dataset FILE [--flag=value ...]",
          args, flags);
      rc >= 0) {
    return rc;
  }
  if (bundle_dir.empty() || dataset.empty() || reps < 1 || grid < 1) {
    std::fprintf(stderr, "stream_bench: --bundle and --dataset are required\n");
    return 2;
  }
  SetComputeThreads(1);
  auto bundle = LoadBundle(bundle_dir);
  auto ds = ReadDataset(dataset);
  if (!bundle.ok() || !ds.ok()) {
    std::fprintf(
        stderr, "stream_bench: %s\n",
        (bundle.ok() ? ds.status() : bundle.status()).ToString().c_str());
    return 1;
  }
  const Bundle& b = **bundle;
  const auto& m = b.manifest();
  // the longest episode
  int longest = 0;
  for (int e = 0; e < ds->num_episodes(); ++e)
    if (ds->episodes[e].length > ds->episodes[longest].length) longest = e;
  const int64_t max_len = ds->episodes[longest].length;
  std::printf("# %s version %d (%s), episode %d of %s (%lld steps)\n\n",
              m.name().c_str(), static_cast<int>(m.version()),
              m.env_id().c_str(), longest, dataset.c_str(),
              static_cast<long long>(max_len));
  std::printf("preprocessing: every %d-th step, at most %d encoded steps\n\n",
              m.preprocessing().time_stride(), m.preprocessing().max_steps());
  std::printf(
      "| steps | encoded steps | update ms (median of %d) |\n|---|---|---|\n",
      reps);
  int level = 0;
  for (absl::string_view part : absl::StrSplit(lengths, ',')) {
    int64_t t = 0;
    if (!absl::SimpleAtoi(part, &t) || t < 1) continue;
    t = std::min(t, max_len);
    std::vector<double> ms;
    for (int r = 0; r < reps; ++r) {
      const auto a = Clock::now();
      if (auto s = Update(b, *ds, longest, t, &level); !s.ok()) {
        std::fprintf(stderr, "stream_bench: %s\n", s.ToString().c_str());
        return 1;
      }
      ms.push_back(Ms(a, Clock::now()));
    }
    std::sort(ms.begin(), ms.end());
    std::printf("| %lld | %lld | %.2f |\n", static_cast<long long>(t),
                static_cast<long long>(b.EncodedSteps(t)), ms[ms.size() / 2]);
  }
  // a whole stream with an update every step
  double recompute_ms = 0, cached_ms = 0;
  int recomputes = 0;
  int64_t last_encoded = -1;
  for (int64_t t = 1; t <= max_len; ++t) {
    const auto a = Clock::now();
    if (auto s = Update(b, *ds, longest, t, &level); !s.ok()) return 1;
    const double ms = Ms(a, Clock::now());
    recompute_ms += ms;
    if (b.EncodedSteps(t) != last_encoded) {
      cached_ms += ms;
      ++recomputes;
      last_encoded = b.EncodedSteps(t);
    }
  }
  std::printf(
      "\nA %lld-step stream with an update every step: %.2f ms per update "
      "recomputing every time; %.2f ms per update reusing the last one while "
      "the encoded steps are unchanged (%d recomputes).\n\n",
      static_cast<long long>(max_len), recompute_ms / max_len,
      cached_ms / max_len, recomputes);

  // steps to a correct level on the held-out demonstrations
  const int levels = m.level_names_size();
  std::vector<int> demos;
  for (int e = 0; e < ds->num_episodes(); ++e)
    if (ds->episodes[e].split == 1 && ds->episodes[e].level >= 0)
      demos.push_back(e);
  int64_t longest_demo = 0;
  for (int e : demos)
    longest_demo = std::max(longest_demo, ds->episodes[e].length);
  std::vector<int64_t> prefixes;
  for (int64_t t = grid; t < longest_demo; t += grid) prefixes.push_back(t);
  prefixes.push_back(longest_demo);
  // correct[e][i]: prefix i (or the whole episode when shorter) right
  std::vector<std::vector<double>> acc(levels + 1,
                                       std::vector<double>(prefixes.size()));
  std::vector<int> count(levels + 1, 0);
  std::vector<std::vector<int64_t>> settle(levels + 1);
  for (int e : demos) {
    const int truth = ds->episodes[e].level;
    ++count[truth];
    ++count[levels];
    std::vector<bool> right(prefixes.size());
    for (size_t i = 0; i < prefixes.size(); ++i) {
      const int64_t t = std::min(prefixes[i], ds->episodes[e].length);
      if (i > 0 && t == std::min(prefixes[i - 1], ds->episodes[e].length)) {
        right[i] = right[i - 1];
      } else if (auto s = Update(b, *ds, e, t, &level); !s.ok()) {
        std::fprintf(stderr, "stream_bench: %s\n", s.ToString().c_str());
        return 1;
      } else {
        right[i] = level == truth;
      }
      acc[truth][i] += right[i];
      acc[levels][i] += right[i];
    }
    // the first prefix from which every later one is right
    int64_t from = -1;
    for (size_t i = prefixes.size(); i-- > 0 && right[i];)
      from = std::min(prefixes[i], ds->episodes[e].length);
    settle[truth].push_back(from);
    settle[levels].push_back(from);
  }
  std::vector<Series> series;
  for (int l = 0; l <= levels; ++l) {
    if (count[l] == 0) continue;
    Series s;
    s.name = l < levels ? m.level_names(l) : "all";
    for (size_t i = 0; i < prefixes.size(); ++i) {
      s.x.push_back(static_cast<double>(prefixes[i]));
      s.y.push_back(acc[l][i] / count[l]);
    }
    series.push_back(std::move(s));
  }
  std::printf(
      "| level | held-out episodes | accuracy at 25 / 100 / 250 / "
      "all steps | median steps until right for good | never |\n"
      "|---|---|---|---|---|\n");
  for (int l = 0; l <= levels; ++l) {
    if (count[l] == 0) continue;
    auto at = [&](int64_t t) {
      size_t i = 0;
      while (i + 1 < prefixes.size() && prefixes[i] < t) ++i;
      return acc[l][i] / count[l];
    };
    std::vector<int64_t> ok;
    int never = 0;
    for (int64_t v : settle[l]) {
      if (v < 0) {
        ++never;
      } else {
        ok.push_back(v);
      }
    }
    std::sort(ok.begin(), ok.end());
    std::printf("| %s | %d | %.2f / %.2f / %.2f / %.2f | %s | %d |\n",
                l < levels ? m.level_names(l).c_str() : "all", count[l], at(25),
                at(100), at(250), acc[l].back() / count[l],
                ok.empty() ? "-" : absl::StrCat(ok[ok.size() / 2]).c_str(),
                never);
  }
  if (!svg.empty()) {
    ChartOptions opt;
    opt.title =
        title.empty()
            ? absl::StrCat(m.env_id(), ": level accuracy of held-out prefixes")
            : title;
    opt.x_label = "steps streamed";
    opt.y_label = "fraction classified correctly";
    opt.y_min = 0;
    opt.y_max = 1;
    if (auto s = WriteSvg(svg, LinePlotSvg(series, opt)); !s.ok()) {
      std::fprintf(stderr, "stream_bench: %s\n", s.ToString().c_str());
      return 1;
    }
    std::printf("\nwrote %s\n", svg.c_str());
  }
  return 0;
}

}  // namespace
}  // namespace vte

int main(int argc, char** argv) { return vte::Main(argc, argv); }
