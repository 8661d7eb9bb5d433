// vte-client search's Search calls: the request for the dataset
// trajectories nearest to one episode of a dataset or to a given
// embedding, and the table of the answer.
//
// Pure functions of their arguments (thread-compatible); nothing is
// retained.
#ifndef VTE_CLIENT_TRAJECTORY_SEARCH_H_
#define VTE_CLIENT_TRAJECTORY_SEARCH_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/v1/vte_service.pb.h"

namespace vte::client {

struct SearchQuery {
  std::string model;
  int64_t version = 0;  // 0 = latest
  int k = 10;           // neighbours to return
};

// The k nearest to episode `episode` (a valid index) of `ds`, which the
// server embeds.
v1::SearchRequest SearchByTrajectory(const SearchQuery& query,
                                     const TrajectoryDataset& ds, int episode);

// The k nearest to `embedding`, comma-separated numbers (a raw posterior
// mean). InvalidArgument "--embedding: '<part>' is not a number" for a part
// that is not a number.
absl::StatusOr<v1::SearchRequest> SearchByEmbedding(
    const SearchQuery& query, absl::string_view embedding);

// "model <m> version <v>, <kind> index of <n> trajectories", the column
// titles and one line per neighbour of the first query's result (none if
// the answer has no result), each ending in '\n'.
std::string FormatSearchResults(const std::string& model,
                                const v1::SearchResponse& response);

}  // namespace vte::client

#endif  // VTE_CLIENT_TRAJECTORY_SEARCH_H_
