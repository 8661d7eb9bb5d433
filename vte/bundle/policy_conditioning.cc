#include "vte/bundle/policy_conditioning.h"

#include "absl/strings/str_cat.h"
#include "vte/util/status_macros.h"

namespace vte {

using vte::v1::ModelManifest;

std::vector<float> ZScoreEmbeddings(const vte::v1::Standardization& stats,
                                    absl::Span<const float> raw) {
  const int dim = stats.mean_size();
  std::vector<float> out(raw.begin(), raw.end());
  for (size_t i = 0; i < out.size(); ++i) {
    const int d = static_cast<int>(i % dim);
    out[i] = (out[i] - stats.mean(d)) / stats.std(d);
  }
  return out;
}

absl::StatusOr<ConditioningTable> EmbeddingConditioning(
    const Bundle& bundle, const TrajectoryDataset& ds) {
  const ModelManifest& m = bundle.manifest();
  if (!m.has_embedding_stats()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "bundle ", m.name(), " version ", m.version(),
        " has no embedding_stats to z-score the conditioning with"));
  }
  if (ds.attrs.env_id != m.env_id() || ds.attrs.obs_dim != m.obs_dim() ||
      ds.attrs.act_dim != m.act_dim()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the dataset (", ds.attrs.env_id, ", ", ds.attrs.obs_dim, "/",
        ds.attrs.act_dim, ") does not fit bundle ", m.name(), " (", m.env_id(),
        ", ", m.obs_dim(), "/", m.act_dim(), ")"));
  }
  VTE_ASSIGN_OR_RETURN(const DatasetEmbeddings raw,
                       EmbedDataset(bundle, ds, /*batch_size=*/16));
  ConditioningTable t;
  t.kind = v1::ModelManifest::EMBEDDING;
  t.dim = m.embedding_dim();
  t.values = ZScoreEmbeddings(m.embedding_stats(), raw.mu);
  return t;
}

vte::v1::IqLearnRunInfo RunInfoFromBundle(const Bundle& bundle,
                                          const std::string& bundle_dir) {
  const ModelManifest& m = bundle.manifest();
  vte::v1::IqLearnRunInfo info;
  info.set_bundle_dir(bundle_dir);
  info.set_bundle_name(m.name());
  info.set_bundle_version(m.version());
  const char* encoder_role = "vte";
  if (m.encoder() == ModelManifest::SKILL_POOLING) encoder_role = "love";
  if (m.encoder() == ModelManifest::GCPC ||
      m.encoder() == ModelManifest::GCPC_NR)
    encoder_role = "gcpc";
  if (auto it = m.files().find(encoder_role); it != m.files().end())
    info.set_encoder_fnv1a64(it->second.fnv1a64());
  if (m.has_embedding_stats())
    *info.mutable_embedding_stats() = m.embedding_stats();
  if (m.preprocessing().standardize_observations()) {
    info.set_standardize_observations(true);
    *info.mutable_observation_stats() = m.observation_stats();
  }
  return info;
}

absl::StatusOr<ConditioningTable> ConditioningFor(ActConditioning kind,
                                                  const Bundle& bundle,
                                                  const TrajectoryDataset& ds) {
  if (kind == v1::ModelManifest::ONE_HOT_LEVEL)
    return OneHotLevelConditioning(ds);
  return EmbeddingConditioning(bundle, ds);
}

absl::Status CheckSameTask(const std::string& env_id,
                           const TrajectoryDataset& ds,
                           const std::string& dataset_path,
                           const Bundle& bundle,
                           const std::string& bundle_dir) {
  if (ds.attrs.env_id != env_id) {
    return absl::InvalidArgumentError(absl::StrCat(
        dataset_path, " is for ", ds.attrs.env_id, ", not ", env_id));
  }
  if (bundle.manifest().env_id() != env_id) {
    return absl::InvalidArgumentError(
        absl::StrCat(bundle_dir, " is a model of ", bundle.manifest().env_id(),
                     ", not ", env_id));
  }
  return absl::OkStatus();
}

}  // namespace vte
