#include "vte/datagen/level_targets.h"

#include <torch/torch.h>

#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "vte/env/action_box.h"
#include "vte/env/tasks.h"
#include "vte/rollout/policy_evaluation.h"
#include "vte/util/csv_writer.h"
#include "vte/util/proto_text.h"
#include "vte/util/status_macros.h"
#include "vte/v1/sac_config.pb.h"

namespace vte {

absl::StatusOr<RandomToExpertTargets> DeriveRandomToExpertTargets(
    const std::string& run_dir, int random_episodes, uint64_t seed) {
  if (random_episodes < 1) {
    return absl::InvalidArgumentError("random_episodes must be at least 1");
  }
  VTE_ASSIGN_OR_RETURN(auto config, ReadTextProto<vte::v1::SacConfig>(
                                        run_dir + "/config.pbtxt"));
  RandomToExpertTargets out;
  VTE_ASSIGN_OR_RETURN(out.env_id, CanonicalEnvId(config.off_policy().env()));
  VTE_ASSIGN_OR_RETURN(const MujocoTask task, TaskFor(out.env_id));

  // the expert: the steadiest of the best logged evaluations
  const std::string log_path = run_dir + "/eval.csv";
  VTE_ASSIGN_OR_RETURN(auto log, CsvWriter::Read(log_path));
  const int c_step = log.Column("step"), c_det = log.Column("eval_return_mean"),
            c_mean = log.Column("sample_return_mean"),
            c_std = log.Column("sample_return_std");
  if (c_step < 0 || c_det < 0 || c_mean < 0 || c_std < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        log_path,
        ": needs the columns step, eval_return_mean, sample_return_mean and "
        "sample_return_std"));
  }
  double best = -std::numeric_limits<double>::infinity();
  for (const auto& row : log.rows) {
    const double score =
        row[c_mean] - row[c_std] - std::abs(row[c_det] - row[c_mean]);
    if (!(score > best)) continue;
    best = score;
    out.expert_step = static_cast<int64_t>(row[c_step]);
    out.expert_return = row[c_mean];
    out.expert_std = row[c_std];
  }
  if (!std::isfinite(best)) {
    return absl::InvalidArgumentError(
        absl::StrCat(log_path, ": no finite evaluation row"));
  }

  // the random policy, uniform in the action box
  const EnvSpec& spec = task.spec;
  torch::Tensor low = torch::empty({spec.act_dim}),
                high = torch::empty({spec.act_dim});
  for (int i = 0; i < spec.act_dim; ++i) {
    low[i] = ActionLow(spec, i);
    high[i] = ActionHigh(spec, i);
  }
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  VTE_ASSIGN_OR_RETURN(
      EpisodeStats random,
      RunEpisodes(out.env_id, random_episodes, seed,
                  [&](const torch::Tensor& obs) {
                    auto u = torch::rand({obs.size(0), spec.act_dim}, gen);
                    return low + u * (high - low);
                  }));
  out.random_return = random.mean_return();
  out.random_std = random.std_return();
  if (!(out.expert_return > out.random_return)) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "%s: the best evaluation (step %d, %.1f) is not above a random "
        "policy's return (%.1f): train longer",
        log_path, out.expert_step, out.expert_return, out.random_return));
  }
  const double span = out.expert_return - out.random_return;
  out.targets = {{"low", out.random_return + span / 4},
                 {"medium", out.random_return + span / 2},
                 {"expert", out.expert_return}};
  return out;
}

}  // namespace vte
