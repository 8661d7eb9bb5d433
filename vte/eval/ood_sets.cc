#include "vte/eval/ood_sets.h"

#include <algorithm>
#include <filesystem>
#include <utility>

#include "absl/strings/str_format.h"
#include "vte/datagen/collection.h"
#include "vte/env/perturbed_env.h"
#include "vte/env/tasks.h"
#include "vte/util/status_macros.h"

namespace vte {

absl::StatusOr<std::vector<OodSetSource>> LoadOodSetSources(
    const vte::v1::ModelManifest& m, const OodSetOptions& o) {
  const int obs_dim = m.obs_dim(), act_dim = m.act_dim();
  // every set acts in the task's action box, as the dataset's policies did
  const ActionBox box = ManifestActionBox(m);
  std::vector<OodSetSource> sources;
  {
    OodSetSource s;
    s.name = "random_policy";
    s.describe = [](const TrajectoryDataset&) {
      return std::string("uniform random actions");
    };
    s.rollouts.push_back({UniformRandomPolicy(box, act_dim, o.seed), o.episodes,
                          o.seed, "uniform random"});
    sources.push_back(std::move(s));
  }
  if (!o.sac_actor.empty()) {
    VTE_ASSIGN_OR_RETURN(
        StepPolicy policy,
        SacActorPolicy(o.sac_actor, obs_dim, act_dim, o.sac_hidden_layers,
                       o.sac_hidden_width, box, o.seed + 1));
    OodSetSource s;
    s.name = "sac_checkpoint";
    const std::string file =
        std::filesystem::path(o.sac_actor).filename().string();
    const int episodes = o.episodes;
    s.describe = [file, episodes](const TrajectoryDataset& ds) {
      double mean = 0;
      for (const auto& e : ds.episodes) mean += e.ret / episodes;
      return absl::StrFormat("SAC actor %s (mean return %.0f)", file, mean);
    };
    s.rollouts.push_back({std::move(policy), o.episodes, o.seed, o.sac_actor});
    sources.push_back(std::move(s));
  }
  if (!o.level_policies.empty()) {
    OodSetSource s;
    s.name = "perturbed_mass";
    VTE_ASSIGN_OR_RETURN(s.env, MakePerturbedEnv(m.env_id(), {o.mass_scale}));
    const std::string description =
        absl::StrFormat("the level policies with body mass x %g", o.mass_scale);
    s.describe = [description](const TrajectoryDataset&) {
      return description;
    };
    const int per_level = std::max(1, o.episodes / m.level_names_size());
    for (int l = 0; l < m.level_names_size(); ++l) {
      VTE_ASSIGN_OR_RETURN(
          LevelPolicy level,
          ReadLevelPolicy(m.level_names(l),
                          o.level_policies + "/" + m.level_names(l)));
      VTE_ASSIGN_OR_RETURN(
          StepPolicy policy,
          SacActorPolicy(level.dir + "/actor.pt", obs_dim, act_dim,
                         level.manifest.hidden_layers(),
                         level.manifest.hidden_width(), box, o.seed + 2 + l));
      s.rollouts.push_back({std::move(policy), per_level,
                            o.seed + 1000 * static_cast<uint64_t>(l),
                            level.dir});
    }
    sources.push_back(std::move(s));
  }
  return sources;
}

absl::StatusOr<std::vector<OodSet>> RollOutOodSets(
    const std::string& env_id, std::vector<OodSetSource> sources,
    const DatasetAttributes& attrs) {
  VTE_ASSIGN_OR_RETURN(std::unique_ptr<LocomotionEnv> shared, MakeEnv(env_id));
  std::vector<OodSet> sets;
  for (OodSetSource& source : sources) {
    OodSet set{source.name, "", TrajectoryDataset()};
    set.episodes.attrs = attrs;
    Env& env = source.env ? *source.env : *shared;
    for (const OodSetSource::Rollout& r : source.rollouts) {
      VTE_RETURN_IF_ERROR(AppendRollouts(env, r.episodes, r.seed, r.policy,
                                         r.policy_name, &set.episodes));
    }
    set.description = source.describe(set.episodes);
    sets.push_back(std::move(set));
  }
  return sets;
}

}  // namespace vte
