#include "vte/client/episode_outputs.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "vte/client/dataset_trajectories.h"

namespace vte::client {
namespace {

absl::StatusOr<EpisodeOutputs> Embeddings(const VteClient& client,
                                          v1::EmbedRequest request) {
  auto answer = client.Embed(request);
  if (!answer.ok()) return answer.status();
  EpisodeOutputs out;
  out.model_version = answer->model_spec().version();
  for (const v1::Embedding& e : answer->embeddings()) {
    std::vector<double> row(e.mean().begin(), e.mean().end());
    row.insert(row.end(), e.log_variance().begin(), e.log_variance().end());
    out.rows.push_back(std::move(row));
  }
  return out;
}

absl::StatusOr<EpisodeOutputs> Classifications(const VteClient& client,
                                               v1::ClassifyRequest request) {
  auto answer = client.Classify(request);
  if (!answer.ok()) return answer.status();
  EpisodeOutputs out;
  out.model_version = answer->model_spec().version();
  for (const v1::Classification& c : answer->classifications()) {
    std::vector<double> row = {static_cast<double>(c.level())};
    row.insert(row.end(), c.probabilities().begin(), c.probabilities().end());
    out.rows.push_back(std::move(row));
  }
  return out;
}

absl::StatusOr<EpisodeOutputs> Returns(const VteClient& client,
                                       v1::PredictReturnRequest request) {
  auto answer = client.PredictReturn(request);
  if (!answer.ok()) return answer.status();
  EpisodeOutputs out;
  out.model_version = answer->model_spec().version();
  for (float x : answer->returns()) out.rows.push_back({x});
  return out;
}

absl::StatusOr<EpisodeOutputs> Call(const VteClient& client,
                                    EpisodeOutput output,
                                    const v1::ModelSpec& model,
                                    v1::TrajectoryList list) {
  switch (output) {
    case EpisodeOutput::kEmbedding: {
      v1::EmbedRequest r;
      *r.mutable_model_spec() = model;
      *r.mutable_trajectories() = std::move(*list.mutable_trajectories());
      return Embeddings(client, std::move(r));
    }
    case EpisodeOutput::kClassification: {
      v1::ClassifyRequest r;
      *r.mutable_model_spec() = model;
      *r.mutable_trajectories() = std::move(list);
      return Classifications(client, std::move(r));
    }
    case EpisodeOutput::kReturn: {
      v1::PredictReturnRequest r;
      *r.mutable_model_spec() = model;
      *r.mutable_trajectories() = std::move(list);
      return Returns(client, std::move(r));
    }
  }
  return absl::InvalidArgumentError("unknown EpisodeOutput");
}

}  // namespace

std::vector<std::string> EpisodeOutputColumns(
    EpisodeOutput output, const v1::GetModelMetadataResponse& metadata) {
  std::vector<std::string> columns;
  switch (output) {
    case EpisodeOutput::kEmbedding:
      for (int i = 0; i < metadata.embedding_dim(); ++i)
        columns.push_back(absl::StrCat("mean_", i));
      for (int i = 0; i < metadata.embedding_dim(); ++i)
        columns.push_back(absl::StrCat("log_variance_", i));
      break;
    case EpisodeOutput::kClassification:
      columns.push_back("predicted_level");
      for (const std::string& l : metadata.level_names())
        columns.push_back("p_" + l);
      break;
    case EpisodeOutput::kReturn:
      columns.push_back("predicted_return");
      break;
  }
  return columns;
}

absl::StatusOr<EpisodeOutputs> FetchEpisodeOutputs(
    const VteClient& client, EpisodeOutput output, const v1::ModelSpec& model,
    const TrajectoryDataset& ds, const std::vector<int>& episodes) {
  v1::TrajectoryList list;
  for (int e : episodes) FillTrajectory(ds, e, list.add_trajectories());
  auto out = Call(client, output, model, std::move(list));
  if (out.ok() && out->rows.size() != episodes.size()) {
    return absl::InternalError(
        absl::StrFormat("the server answered %d rows for %d trajectories",
                        out->rows.size(), episodes.size()));
  }
  return out;
}

}  // namespace vte::client
