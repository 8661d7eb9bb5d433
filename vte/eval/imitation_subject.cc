#include "vte/eval/imitation_subject.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "vte/bundle/bundle_policy.h"
#include "vte/bundle/dataset_embedding.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/rl/conditioning_table.h"
#include "vte/rl/iq_learn_training.h"
#include "vte/util/file_util.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

using v1::ModelManifest;

// The held-out demonstrations, conditioning still empty.
absl::StatusOr<std::vector<Demonstration>> HeldOutDemonstrations(
    const TrajectoryDataset& data, const std::string& dataset_path) {
  std::vector<Demonstration> demos;
  for (int e : DemonstrationEpisodes(data))
    demos.push_back({e, data.episodes[e].level, data.episodes[e].ret, {}});
  if (demos.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(dataset_path, " has no held-out demonstrations"));
  }
  return demos;
}

}  // namespace

absl::StatusOr<std::unique_ptr<ImitationSubject>> BundleImitationSubject(
    const std::string& bundle_dir, const TrajectoryDataset& data,
    const std::string& dataset_path) {
  auto s = std::make_unique<ImitationSubject>();
  VTE_ASSIGN_OR_RETURN(s->demos, HeldOutDemonstrations(data, dataset_path));
  VTE_ASSIGN_OR_RETURN(s->bundle, LoadBundle(bundle_dir));
  const ModelManifest& m = s->bundle->manifest();
  if (m.env_id() != data.attrs.env_id) {
    return absl::InvalidArgumentError(
        absl::StrCat(bundle_dir, " is a model of ", m.env_id(), ", ",
                     dataset_path, " a dataset of ", data.attrs.env_id));
  }
  // the served path: each demonstration's raw embedding into Act
  VTE_ASSIGN_OR_RETURN(const DatasetEmbeddings raw,
                       EmbedDataset(*s->bundle, data, /*batch_size=*/16));
  const int dim = m.embedding_dim();
  for (Demonstration& d : s->demos) {
    const auto row = raw.mu.begin() + static_cast<size_t>(d.episode) * dim;
    d.cond.assign(row, row + dim);
  }
  s->policy = BundleActPolicy(*s->bundle, &s->act_error);
  s->description = absl::StrCat(
      m.name(), " version ", m.version(), ", ",
      ModelManifest::ActPolicy_Name(m.act_policy()),
      m.act_policy() == ModelManifest::CONDITIONAL_IQ
          ? absl::StrCat(" (", ActConditioningName(m.act_conditioned_on()), ")")
          : "");
  return s;
}

absl::StatusOr<std::unique_ptr<ImitationSubject>> RunImitationSubject(
    const std::string& run_dir, const std::string& actor_path,
    const TrajectoryDataset& data, const std::string& dataset_path) {
  auto s = std::make_unique<ImitationSubject>();
  VTE_ASSIGN_OR_RETURN(s->demos, HeldOutDemonstrations(data, dataset_path));
  VTE_ASSIGN_OR_RETURN(const v1::IqLearnRunInfo info,
                       ReadIqLearnRunInfo(run_dir));
  VTE_ASSIGN_OR_RETURN(
      const ConditioningTable table,
      ReadConditioningCsv(run_dir + "/conditioning.csv", info.conditioning()));
  VTE_RETURN_IF_ERROR(ValidateConditioning(table, data));
  for (Demonstration& d : s->demos) {
    const auto row = table.Row(d.episode);
    d.cond.assign(row.begin(), row.end());
  }
  VTE_ASSIGN_OR_RETURN(
      s->policy,
      IqRunActorPolicy(
          info, actor_path.empty() ? run_dir + "/policy.pt" : actor_path));
  s->description = absl::StrCat("run ", run_dir, " (",
                                ActConditioningName(info.conditioning()), ")");
  return s;
}

absl::StatusOr<std::string> WriteImitationReport(
    const std::string& out_dir, const ImitationResult& result,
    const std::vector<std::string>& level_names, const std::string& title) {
  VTE_RETURN_IF_ERROR(MakeDirectories(out_dir));
  VTE_RETURN_IF_ERROR(WriteImitationCsv(out_dir + "/imitation.csv", result));
  std::string md = ImitationMarkdown(result, level_names, title);
  VTE_RETURN_IF_ERROR(WriteFileAtomically(out_dir + "/imitation.md", md));
  return md;
}

}  // namespace vte
