#include "vte/datagen/collection.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "vte/env/tasks.h"
#include "vte/env/vector_env.h"
#include "vte/rl/sac.h"
#include "vte/rollout/policy_evaluation.h"
#include "vte/util/build_info.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/progress.h"
#include "vte/util/proto_text.h"
#include "vte/util/status_macros.h"
#include "vte/v1/sac_config.pb.h"

namespace vte {
namespace {

using vte::v1::PolicyManifest;

// A level's actor, acting in the task's action box.
absl::StatusOr<SquashedGaussianActor> LoadLevelActor(const LevelPolicy& level,
                                                     const EnvSpec& spec) {
  VTE_ASSIGN_OR_RETURN(
      SquashedGaussianActor actor,
      LoadActor(level.dir + "/actor.pt", spec.obs_dim, spec.act_dim,
                level.manifest.hidden_layers(), level.manifest.hidden_width()));
  actor->SetActionBox(spec.action_low, spec.action_high);
  return actor;
}

// Per-slot buffers of the episode in progress.
struct EpisodeBuffer {
  std::vector<float> obs, next_obs, act, rew;
  std::vector<uint8_t> term, timeout;
  double ret = 0.0;
  void Clear() {
    obs.clear();
    next_obs.clear();
    act.clear();
    rew.clear();
    term.clear();
    timeout.clear();
    ret = 0.0;
  }
};

}  // namespace

absl::StatusOr<LevelPolicy> ReadLevelPolicy(const std::string& name,
                                            const std::string& dir) {
  LevelPolicy p;
  p.name = name;
  p.dir = dir;
  VTE_ASSIGN_OR_RETURN(p.manifest,
                       ReadTextProto<PolicyManifest>(dir + "/manifest.pbtxt"));
  if (p.manifest.actor_fnv1a64() != 0) {
    const absl::Status verified = VerifyFileDigest(
        dir + "/actor.pt", /*size=*/-1, p.manifest.actor_fnv1a64());
    if (!verified.ok()) {
      return absl::Status(
          verified.code(),
          absl::StrCat(verified.message(), " (actor_fnv1a64 in ", dir,
                       "/manifest.pbtxt)"));
    }
  }
  if (!(p.manifest.band_low() < p.manifest.band_high())) {
    return absl::InvalidArgumentError(
        absl::StrCat(dir, "/manifest.pbtxt: band_low must be below band_high"));
  }
  return p;
}

absl::StatusOr<TrajectoryDataset> CollectLevels(
    const std::vector<LevelPolicy>& levels, const CollectOptions& options) {
  if (levels.empty()) return absl::InvalidArgumentError("no levels given");
  VTE_ASSIGN_OR_RETURN(std::string env_id,
                       CanonicalEnvId(levels[0].manifest.env_id()));
  for (const auto& l : levels) {
    if (l.manifest.env_id() != env_id) {
      return absl::InvalidArgumentError(
          absl::StrCat("level ", l.name, " is a policy for ",
                       l.manifest.env_id(), ", not ", env_id));
    }
  }
  for (size_t i = 0; i + 1 < levels.size(); ++i) {
    for (size_t j = i + 1; j < levels.size(); ++j) {
      const auto& a = levels[i].manifest;
      const auto& b = levels[j].manifest;
      if (a.band_low() < b.band_high() && b.band_low() < a.band_high()) {
        return absl::InvalidArgumentError(
            absl::StrCat("the return bands of levels ", levels[i].name, " and ",
                         levels[j].name, " overlap"));
      }
    }
  }
  VTE_ASSIGN_OR_RETURN(auto venv, VectorEnv::Create(env_id, options.num_envs));
  const int obs_dim = venv->spec().obs_dim, act_dim = venv->spec().act_dim;
  const int n = venv->size();

  TrajectoryDataset ds;
  ds.attrs.env_id = env_id;
  ds.attrs.obs_dim = obs_dim;
  ds.attrs.act_dim = act_dim;
  for (const auto& l : levels) ds.attrs.level_names.push_back(l.name);
  ds.attrs.creator = options.creator;
  ds.attrs.git_commit = GitCommit();
  ds.attrs.created = UtcNowIso8601();

  torch::InferenceMode inference;
  const int needed = options.train_episodes + options.demo_episodes;
  for (size_t li = 0; li < levels.size(); ++li) {
    const LevelPolicy& level = levels[li];
    VTE_ASSIGN_OR_RETURN(SquashedGaussianActor actor,
                         LoadLevelActor(level, venv->spec()));
    at::Generator gen =
        at::make_generator<at::CPUGeneratorImpl>(options.seed * 7919 + li);
    // disjoint episode-seed ranges per level
    venv->Reset((options.seed << 24) + li * 1'000'000);
    std::vector<EpisodeBuffer> buf(n);
    std::vector<double> actions(static_cast<size_t>(n) * act_dim), next_obs;
    std::vector<VectorEnv::SlotStep> steps;
    torch::Tensor obs_t = torch::empty({n, obs_dim});
    int accepted = 0, attempts = 0;
    ProgressLine progress(absl::StrCat("collect ", env_id, " ", level.name),
                          needed);
    while (accepted < needed) {
      const auto& obs = venv->observations();
      float* o = obs_t.data_ptr<float>();
      for (size_t i = 0; i < obs.size(); ++i) o[i] = static_cast<float>(obs[i]);
      // ALGO: sampled actions from the stochastic policy, as the reference does
      torch::Tensor a =
          actor->forward(obs_t, gen).action.to(torch::kFloat64).contiguous();
      std::copy(a.data_ptr<double>(), a.data_ptr<double>() + actions.size(),
                actions.begin());
      VTE_RETURN_IF_ERROR(venv->Step(actions, &steps, &next_obs));
      for (int i = 0; i < n && accepted < needed; ++i) {
        EpisodeBuffer& b = buf[i];
        b.obs.insert(b.obs.end(), o + i * obs_dim, o + (i + 1) * obs_dim);
        for (int k = 0; k < obs_dim; ++k)
          b.next_obs.push_back(static_cast<float>(next_obs[i * obs_dim + k]));
        for (int k = 0; k < act_dim; ++k)
          b.act.push_back(static_cast<float>(actions[i * act_dim + k]));
        b.rew.push_back(static_cast<float>(steps[i].result.reward));
        b.term.push_back(steps[i].result.terminated ? 1 : 0);
        b.timeout.push_back(steps[i].result.truncated ? 1 : 0);
        b.ret += steps[i].result.reward;
        if (!steps[i].episode_ended) continue;
        ++attempts;
        // the stored return is the float32 rewards' sum, as readers recompute
        // it
        double ret32 = 0.0;
        for (float r : b.rew) ret32 += r;
        if (ret32 > level.manifest.band_low() &&
            ret32 < level.manifest.band_high()) {
          EpisodeInfo meta;
          meta.length = static_cast<int64_t>(b.rew.size());
          meta.ret = ret32;
          meta.level = static_cast<int32_t>(li);
          meta.split = accepted < options.train_episodes ? 0 : 1;
          meta.seed = static_cast<int64_t>(steps[i].episode_seed);
          meta.policy = level.dir;
          VTE_RETURN_IF_ERROR(ds.AppendEpisode(b.obs, b.next_obs, b.act, b.rew,
                                               b.term, b.timeout, meta));
          ++accepted;
        }
        b.Clear();
      }
      if (attempts > options.max_attempts_per_level) {
        return absl::ResourceExhaustedError(absl::StrFormat(
            "level %s: only %d of %d episodes in the band (%.1f, %.1f) after "
            "%d rollouts",
            level.name, accepted, needed, level.manifest.band_low(),
            level.manifest.band_high(), attempts));
      }
      if (options.progress) {
        progress.Update(
            accepted,
            absl::StrFormat("%d rollouts, acceptance %.1f%%", attempts,
                            attempts ? 100.0 * accepted / attempts : 0.0));
      }
    }
    if (options.progress) {
      progress.Finish(
          absl::StrFormat("%d rollouts, acceptance %.1f%%", attempts,
                          100.0 * accepted / std::max(1, attempts)));
    }
  }
  return ds;
}

namespace {

// The options PickLevels refuses (InvalidArgument naming the field).
absl::Status ValidatePickOptions(const PickOptions& options) {
  if (options.candidates < 1 || options.sample_episodes < 1) {
    return absl::InvalidArgumentError(
        "candidates and sample_episodes must be at least 1");
  }
  if (options.std_weight < 0 || options.det_weight < 0) {
    return absl::InvalidArgumentError(
        "std_weight and det_weight must not be negative");
  }
  if (options.run_dirs.empty())
    return absl::InvalidArgumentError("run_dirs: no SAC run given");
  if (!options.band_half_widths.empty()) {
    if (options.band_half_widths.size() != options.targets.size()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "band_half_widths: ", options.band_half_widths.size(),
          " half-widths for ", options.targets.size(), " targets"));
    }
    for (double w : options.band_half_widths) {
      if (!(w > 0)) {
        return absl::InvalidArgumentError(
            "band_half_widths: every half-width must be positive");
      }
    }
  }
  return absl::OkStatus();
}

// An evaluated actor of a SAC run: a level candidate.
struct Candidate {
  int64_t step;
  double eval, eval_std, sample, sample_std;
  std::string actor;
  std::string run;
  int64_t seed;
};

// The evaluated actors of every run of `options.run_dirs` (all of the task
// and widths of `config`, the first run's), a step that runs of one seed
// both logged taken from the first of them.
absl::StatusOr<std::vector<Candidate>> GatherCandidates(
    const PickOptions& options, const vte::v1::SacConfig& config) {
  const std::string& first_run = options.run_dirs.front();
  std::vector<Candidate> candidates;
  std::set<std::pair<int64_t, int64_t>> seen;  // (seed, step)
  for (const std::string& run : options.run_dirs) {
    VTE_ASSIGN_OR_RETURN(
        auto other, ReadTextProto<vte::v1::SacConfig>(run + "/config.pbtxt"));
    if (other.off_policy().env() != config.off_policy().env() ||
        other.off_policy().hidden_width() !=
            config.off_policy().hidden_width() ||
        other.off_policy().hidden_layers() !=
            config.off_policy().hidden_layers()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "run_dirs: ", run, " is not a SAC run of the same task as ",
          first_run, " (env and widths must agree)"));
    }
    const int64_t seed = other.off_policy().seed();
    VTE_ASSIGN_OR_RETURN(auto log, CsvWriter::Read(run + "/eval.csv"));
    const int c_step = log.Column("step"),
              c_eval = log.Column("eval_return_mean"),
              c_sample = log.Column("sample_return_mean"),
              c_sample_std = log.Column("sample_return_std"),
              c_eval_std = log.Column("eval_return_std");
    if (c_step < 0 || c_eval < 0 || c_sample < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(run, "/eval.csv lacks step/eval/sample columns"));
    }
    for (const auto& row : log.rows) {
      const auto step = static_cast<int64_t>(row[c_step]);
      const std::string actor =
          absl::StrFormat("%s/actors/actor-%010d.pt", run, step);
      if (seen.count({seed, step}) || !FileExists(actor)) continue;
      seen.insert({seed, step});
      candidates.push_back(
          {step, row[c_eval], c_eval_std < 0 ? 0.0 : row[c_eval_std],
           row[c_sample], c_sample_std < 0 ? 0.0 : row[c_sample_std], actor,
           run, seed});
    }
  }
  if (candidates.empty()) {
    return absl::NotFoundError(absl::StrCat(
        "no evaluated actors in ", absl::StrJoin(options.run_dirs, ", ")));
  }
  return candidates;
}

// The levels' bands: target +- the given half-widths, or around the
// measured means (half-width the measured std, clamped); then made disjoint
// in the order of the measured means.
std::pair<std::vector<double>, std::vector<double>> LevelBands(
    const PickOptions& options, const std::vector<double>& target,
    const std::vector<double>& mean, const std::vector<double>& spread) {
  const size_t n = target.size();
  std::vector<size_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return mean[a] < mean[b]; });
  std::vector<double> lo(n), hi(n);
  for (size_t i = 0; i < n; ++i) {
    if (!options.band_half_widths.empty()) {
      lo[i] = target[i] - options.band_half_widths[i];
      hi[i] = target[i] + options.band_half_widths[i];
      continue;
    }
    const double scale = std::max(1.0, std::abs(mean[i]));
    const double half = std::clamp(spread[i], options.min_band_fraction * scale,
                                   options.max_band_fraction * scale);
    lo[i] = mean[i] - half;
    hi[i] = mean[i] + half;
  }
  for (size_t k = 0; k + 1 < n; ++k) {
    const size_t a = order[k], b = order[k + 1];
    if (hi[a] > lo[b]) {
      const double mid = 0.5 * (mean[a] + mean[b]);
      hi[a] = std::min(hi[a], mid);
      lo[b] = std::max(lo[b], mid);
    }
  }
  return {lo, hi};
}

}  // namespace

absl::StatusOr<std::vector<PolicyManifest>> PickLevels(
    const PickOptions& options, const std::string& out_dir) {
  VTE_RETURN_IF_ERROR(ValidatePickOptions(options));
  const std::string& first_run = options.run_dirs.front();
  VTE_ASSIGN_OR_RETURN(auto config, ReadTextProto<vte::v1::SacConfig>(
                                        first_run + "/config.pbtxt"));
  VTE_ASSIGN_OR_RETURN(std::string env_id,
                       CanonicalEnvId(config.off_policy().env()));

  VTE_ASSIGN_OR_RETURN(const std::vector<Candidate> candidates,
                       GatherCandidates(options, config));
  VTE_ASSIGN_OR_RETURN(auto probe, MakeEnv(env_id));
  const int obs_dim = probe->spec().obs_dim, act_dim = probe->spec().act_dim;

  struct Choice {
    std::string level;
    double target;
    const Candidate* picked;
    EpisodeStats stats;
    EpisodeStats det;
  };
  std::vector<Choice> choices;
  torch::InferenceMode inference;
  for (size_t li = 0; li < options.targets.size(); ++li) {
    const auto& [name, target] = options.targets[li];
    std::vector<const Candidate*> rows;
    for (const Candidate& c : candidates) rows.push_back(&c);
    const bool banded = !options.band_half_widths.empty();
    const double half = banded ? options.band_half_widths[li] : 0.0;
    // the chance that an episode of return ~ N(mean, std) lands in the band
    auto in_band = [&](double mean, double std) {
      const double s = std::max(std, 1e-6) * std::sqrt(2.0);
      return 0.5 * (std::erf((target + half - mean) / s) -
                    std::erf((target - half - mean) / s));
    };
    auto score = [&](double sample_mean, double sample_std, double det_mean,
                     double det_std) {
      // with a fixed band: the sampled episodes' acceptance, and (the
      // imitation protocol) the deterministic episodes' chance to match
      if (banded) {
        return (1.0 - in_band(sample_mean, sample_std)) +
               options.det_weight * (1.0 - in_band(det_mean, det_std));
      }
      return std::abs(sample_mean - target) + options.std_weight * sample_std +
             options.det_weight * (std::abs(det_mean - sample_mean) + det_std);
    };
    auto logged_score = [&](const Candidate& c) {
      return score(c.sample, c.sample_std, c.eval, c.eval_std);
    };
    std::sort(rows.begin(), rows.end(), [&](auto* a, auto* b) {
      return logged_score(*a) < logged_score(*b);
    });
    Choice best{name, target, nullptr, {}, {}};
    double best_gap = INFINITY;
    for (int k = 0; k < options.candidates && k < static_cast<int>(rows.size());
         ++k) {
      const int64_t step = rows[k]->step;
      VTE_ASSIGN_OR_RETURN(auto actor,
                           LoadActor(rows[k]->actor, obs_dim, act_dim,
                                     config.off_policy().hidden_layers(),
                                     config.off_policy().hidden_width()));
      actor->SetActionBox(probe->spec().action_low, probe->spec().action_high);
      at::Generator gen =
          at::make_generator<at::CPUGeneratorImpl>(options.seed + step);
      const uint64_t seed_base = (options.seed << 20) + 77 * (k + 1);
      VTE_ASSIGN_OR_RETURN(EpisodeStats stats,
                           RunEpisodes(env_id, options.sample_episodes,
                                       seed_base, [&](const torch::Tensor& o) {
                                         return actor->forward(o, gen).action;
                                       }));
      VTE_ASSIGN_OR_RETURN(EpisodeStats det,
                           RunEpisodes(env_id, options.sample_episodes,
                                       seed_base, [&](const torch::Tensor& o) {
                                         return actor->Deterministic(o);
                                       }));
      const double gap = score(stats.mean_return(), stats.std_return(),
                               det.mean_return(), det.std_return());
      if (gap < best_gap) {
        best_gap = gap;
        best = {name, target, rows[k], stats, det};
      }
    }
    if (best.picked == nullptr) {
      return absl::InternalError(absl::StrCat(
          "level ", name, ": no candidate measured a finite score"));
    }
    choices.push_back(best);
  }

  std::vector<double> target(choices.size()), mean(choices.size()),
      spread(choices.size());
  for (size_t i = 0; i < choices.size(); ++i) {
    target[i] = choices[i].target;
    mean[i] = choices[i].stats.mean_return();
    spread[i] = choices[i].stats.std_return();
  }
  const auto [lo, hi] = LevelBands(options, target, mean, spread);

  std::vector<PolicyManifest> out;
  for (size_t i = 0; i < choices.size(); ++i) {
    const Choice& c = choices[i];
    const std::string dir = out_dir + "/" + c.level;
    VTE_RETURN_IF_ERROR(MakeDirectories(dir));
    VTE_ASSIGN_OR_RETURN(std::string bytes, ReadFile(c.picked->actor));
    VTE_RETURN_IF_ERROR(WriteFileAtomically(dir + "/actor.pt", bytes));
    PolicyManifest m;
    m.set_env_id(env_id);
    m.set_level(c.level);
    m.set_level_index(static_cast<int>(i));
    m.set_training_steps(c.picked->step);
    m.set_seed(c.picked->seed);
    m.set_hidden_width(config.off_policy().hidden_width());
    m.set_hidden_layers(config.off_policy().hidden_layers());
    m.set_eval_return(c.picked->eval);
    m.set_sample_return_mean(c.stats.mean_return());
    m.set_sample_return_std(c.stats.std_return());
    m.set_sample_episodes(options.sample_episodes);
    m.set_det_return_mean(c.det.mean_return());
    m.set_det_return_std(c.det.std_return());
    m.set_target_return(c.target);
    m.set_band_low(lo[i]);
    m.set_band_high(hi[i]);
    m.set_source_run(c.picked->run);
    m.set_actor_fnv1a64(Fnv1a64(bytes));
    VTE_RETURN_IF_ERROR(WriteTextProto(dir + "/manifest.pbtxt", m));
    out.push_back(m);
  }
  return out;
}

absl::StatusOr<std::vector<LevelPolicy>> ReadLevelPolicies(
    const std::vector<std::pair<std::string, std::string>>& levels,
    const std::string& env) {
  std::optional<std::string> env_id;
  if (!env.empty()) {
    VTE_ASSIGN_OR_RETURN(std::string id, CanonicalEnvId(env));
    env_id = id;
  }
  std::vector<LevelPolicy> out;
  for (const auto& [name, dir] : levels) {
    auto p = ReadLevelPolicy(name, dir);
    if (!p.ok()) {
      return absl::Status(
          p.status().code(),
          absl::StrCat("--levels ", name, ": ", p.status().message()));
    }
    if (env_id && p->manifest.env_id() != *env_id) {
      return absl::InvalidArgumentError(
          absl::StrCat("--env ", env, " does not match policy ", dir, " (",
                       p->manifest.env_id(), ")"));
    }
    out.push_back(*std::move(p));
  }
  return out;
}

std::string FormatPickedLevels(
    const std::vector<vte::v1::PolicyManifest>& picked) {
  std::string text =
      absl::StrFormat("%-8s %8s %10s %12s %18s %20s\n", "level", "target",
                      "step", "eval (det)", "sampled mean+-std", "band");
  for (const auto& m : picked) {
    absl::StrAppendFormat(
        &text, "%-8s %8.1f %10d %12.1f %10.1f +- %5.1f   (%.1f, %.1f)\n",
        m.level(), m.target_return(), m.training_steps(), m.eval_return(),
        m.sample_return_mean(), m.sample_return_std(), m.band_low(),
        m.band_high());
  }
  return text;
}

}  // namespace vte
