#include "vte/client/trajectory_search.h"

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "vte/client/dataset_trajectories.h"

namespace vte::client {
namespace {

v1::SearchRequest Request(const SearchQuery& query) {
  v1::SearchRequest request;
  request.mutable_model_spec()->set_name(query.model);
  request.mutable_model_spec()->set_version(query.version);
  request.set_k(query.k);
  return request;
}

}  // namespace

v1::SearchRequest SearchByTrajectory(const SearchQuery& query,
                                     const TrajectoryDataset& ds, int episode) {
  v1::SearchRequest request = Request(query);
  FillTrajectory(ds, episode,
                 request.mutable_trajectories()->add_trajectories());
  return request;
}

absl::StatusOr<v1::SearchRequest> SearchByEmbedding(
    const SearchQuery& query, absl::string_view embedding) {
  v1::SearchRequest request = Request(query);
  v1::EmbeddingList* e = request.mutable_embeddings();
  for (absl::string_view part : absl::StrSplit(embedding, ',')) {
    float x = 0;
    if (!absl::SimpleAtof(part, &x)) {
      return absl::InvalidArgumentError(
          absl::StrCat("--embedding: '", part, "' is not a number"));
    }
    e->add_values(x);
  }
  e->set_count(1);
  return request;
}

std::string FormatSearchResults(const std::string& model,
                                const v1::SearchResponse& response) {
  std::string text =
      absl::StrFormat("model %s version %d, %s index of %d trajectories\n",
                      model, response.model_spec().version(),
                      response.index_kind(), response.index_size());
  absl::StrAppendFormat(&text, "%4s  %10s  %9s  %-8s  %9s  %s\n", "rank",
                        "trajectory", "distance", "level", "return", "split");
  if (response.results_size() == 0) return text;
  int rank = 1;
  for (const v1::Neighbor& n : response.results(0).neighbors()) {
    absl::StrAppendFormat(
        &text, "%4d  %10d  %9.4f  %-8s  %9.1f  %s\n", rank++, n.trajectory_id(),
        n.distance(), n.level_name().empty() ? "-" : n.level_name(),
        n.episode_return(), n.split() == 1 ? "held-out" : "train");
  }
  return text;
}

}  // namespace vte::client
