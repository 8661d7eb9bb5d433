#include "vte/client/demonstration.h"

#include <utility>

#include "absl/strings/str_format.h"
#include "vte/client/dataset_trajectories.h"

namespace vte::client {

std::string Demonstration::level_name() const {
  const int level = info().level;
  return level >= 0 &&
                 level < static_cast<int>(dataset.attrs.level_names.size())
             ? dataset.attrs.level_names[level]
             : "unknown";
}

absl::StatusOr<Demonstration> ReadDemonstration(const std::string& path,
                                                int episode) {
  auto ds = ReadDataset(path);
  if (!ds.ok()) return ds.status();
  if (episode < 0 || episode >= ds->num_episodes()) {
    return absl::InvalidArgumentError(
        absl::StrFormat("--demo: %s has %d episodes, no episode %d", path,
                        ds->num_episodes(), episode));
  }
  Demonstration demo;
  demo.path = path;
  demo.dataset = *std::move(ds);
  demo.episode = episode;
  return demo;
}

absl::StatusOr<DemonstrationEmbedding> EmbedDemonstration(
    const VteClient& client, const std::string& model,
    const Demonstration& demo) {
  auto meta = client.GetModelMetadata(model);
  if (!meta.ok()) return meta.status();
  const DatasetAttributes& attrs = demo.dataset.attrs;
  if (meta->obs_dim() != attrs.obs_dim || meta->act_dim() != attrs.act_dim) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "model %s takes obs_dim %d / act_dim %d, %s has %d / %d", model,
        meta->obs_dim(), meta->act_dim(), demo.path, attrs.obs_dim,
        attrs.act_dim));
  }
  v1::EmbedRequest request;
  request.mutable_model_spec()->set_name(model);
  request.mutable_model_spec()->set_version(meta->model_spec().version());
  FillTrajectory(demo.dataset, demo.episode, request.add_trajectories());
  auto embedded = client.Embed(request);
  if (!embedded.ok()) return embedded.status();
  if (embedded->embeddings_size() != 1) {
    return absl::InternalError(
        absl::StrFormat("the server answered %d embeddings for 1 trajectory",
                        embedded->embeddings_size()));
  }
  const v1::Embedding& e = embedded->embeddings(0);
  DemonstrationEmbedding out;
  out.model = model;
  out.metadata = *std::move(meta);
  out.version = embedded->model_spec().version();
  out.embedding.assign(e.mean().begin(), e.mean().end());
  return out;
}

}  // namespace vte::client
