#include "vte/rollout/imitation_evaluation.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "vte/rollout/policy_evaluation.h"
#include "vte/util/file_util.h"

namespace vte {
namespace {

ImitationSummary Summarize(const std::vector<const ImitationEpisode*>& eps,
                           const std::vector<Demonstration>& demos) {
  ImitationSummary s;
  s.episodes = static_cast<int>(eps.size());
  if (eps.empty()) return s;
  for (const auto* e : eps) {
    s.error_mean += e->error;
    s.return_mean += e->ret;
    s.demo_return_mean += demos[e->demo].demo_return;
  }
  s.error_mean /= eps.size();
  s.return_mean /= eps.size();
  s.demo_return_mean /= eps.size();
  for (const auto* e : eps) {
    s.error_std += (e->error - s.error_mean) * (e->error - s.error_mean);
    s.return_std += (e->ret - s.return_mean) * (e->ret - s.return_mean);
  }
  s.error_std = std::sqrt(s.error_std / eps.size());
  s.return_std = std::sqrt(s.return_std / eps.size());
  return s;
}

}  // namespace

absl::StatusOr<ImitationResult> EvaluateImitation(
    const std::string& env_id, const std::vector<Demonstration>& demos,
    int episodes_per_demo, uint64_t base_seed, int num_levels,
    const ConditionalPolicy& policy) {
  if (demos.empty()) return absl::InvalidArgumentError("no demonstrations");
  if (episodes_per_demo <= 0)
    return absl::InvalidArgumentError("episodes_per_demo must be positive");
  const int64_t cond_dim = static_cast<int64_t>(demos[0].cond.size());
  const int64_t n = static_cast<int64_t>(demos.size()) * episodes_per_demo;
  // slot i of the vector environment imitates demonstration i / k
  torch::Tensor cond = torch::empty({n, cond_dim});
  float* c = cond.data_ptr<float>();
  for (size_t d = 0; d < demos.size(); ++d) {
    if (static_cast<int64_t>(demos[d].cond.size()) != cond_dim) {
      return absl::InvalidArgumentError(
          absl::StrCat("demonstration ", d, " has a conditioning of width ",
                       demos[d].cond.size(), ", not ", cond_dim));
    }
    for (int j = 0; j < episodes_per_demo; ++j) {
      std::copy(demos[d].cond.begin(), demos[d].cond.end(),
                c + (d * episodes_per_demo + j) * cond_dim);
    }
  }
  auto stats =
      RunEpisodes(env_id, static_cast<int>(n), base_seed,
                  [&](const torch::Tensor& obs) { return policy(obs, cond); });
  if (!stats.ok()) return stats.status();

  ImitationResult r;
  r.demos = demos;
  for (int64_t i = 0; i < n; ++i) {
    ImitationEpisode e;
    e.demo = static_cast<int>(i / episodes_per_demo);
    e.seed = base_seed + static_cast<uint64_t>(i);
    e.ret = stats->returns[i];
    e.length = stats->lengths[i];
    const double target = demos[e.demo].demo_return;
    e.error = std::abs(target - e.ret) / std::max(std::abs(target), 1e-8);
    r.episodes.push_back(e);
  }
  std::vector<const ImitationEpisode*> all;
  std::vector<std::vector<const ImitationEpisode*>> by_level(
      std::max(num_levels, 0));
  for (const auto& e : r.episodes) {
    all.push_back(&e);
    const int level = demos[e.demo].level;
    if (level >= 0 && level < num_levels) by_level[level].push_back(&e);
  }
  r.overall = Summarize(all, demos);
  for (const auto& eps : by_level) r.per_level.push_back(Summarize(eps, demos));
  return r;
}

absl::Status WriteImitationCsv(const std::string& path,
                               const ImitationResult& result) {
  std::string text =
      "demo_episode,level,demo_return,seed,return,length,error\n";
  for (const auto& e : result.episodes) {
    const Demonstration& d = result.demos[e.demo];
    absl::StrAppend(&text, d.episode, ",", d.level, ",",
                    absl::StrFormat("%.10g", d.demo_return), ",", e.seed, ",",
                    absl::StrFormat("%.10g", e.ret), ",", e.length, ",",
                    absl::StrFormat("%.10g", e.error), "\n");
  }
  return WriteFileAtomically(path, text);
}

std::string ImitationMarkdown(const ImitationResult& result,
                              const std::vector<std::string>& level_names,
                              const std::string& title) {
  std::string md = absl::StrCat("### ", title, "\n\n");
  md +=
      "| level | demos | episodes | demo return | achieved return | error "
      "(%) |\n|---|---|---|---|---|---|\n";
  auto row = [&](const std::string& name, int demos,
                 const ImitationSummary& s) {
    absl::StrAppend(
        &md, absl::StrFormat(
                 "| %s | %d | %d | %.1f | %.1f +- %.1f | %.1f +- %.1f |\n",
                 name, demos, s.episodes, s.demo_return_mean, s.return_mean,
                 s.return_std, 100.0 * s.error_mean, 100.0 * s.error_std));
  };
  for (size_t l = 0; l < result.per_level.size(); ++l) {
    int demos = 0;
    for (const auto& d : result.demos) demos += d.level == static_cast<int>(l);
    row(l < level_names.size() ? level_names[l] : absl::StrCat("level ", l),
        demos, result.per_level[l]);
  }
  row("all", static_cast<int>(result.demos.size()), result.overall);
  return md;
}

}  // namespace vte
