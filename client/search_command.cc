// vte-client search: the dataset trajectories nearest to a demonstration
// (embedded by the server) or to a given embedding.
#include "absl/strings/str_format.h"
#include "client/commands.h"
#include "client/common.h"
#include "vte/client/trajectory_search.h"

namespace vte::client_cli {

int Search(const Args& args) {
  ServerFlags server;
  std::string demo, embedding;
  client::SearchQuery query;
  FlagSet flags;
  server.Register(flags);
  flags.String("model", &query.model, "model name, e.g. hopper (required)");
  flags.Int("version", &query.version, "model version (0 = latest)");
  flags.String("demo", &demo, "query trajectory: <dataset.h5>:<episode index>");
  flags.String("embedding", &embedding,
               "or a query embedding: comma-separated raw posterior mean");
  flags.Int("k", &query.k, "neighbours to return");
  flags.Require("model");
  flags.RequireOneOf("demo", "embedding");
  if (int rc = ParseCommandFlags(
          "vte-client search",
          "--model <name> (--demo <file.h5>:<episode> | --embedding v,v,..)",
          args, flags);
      rc >= 0) {
    return rc;
  }
  v1::SearchRequest request;
  if (!demo.empty()) {
    client::Demonstration query_demo;
    if (int rc = LoadDemo("search", demo, &query_demo); rc >= 0) return rc;
    request = client::SearchByTrajectory(query, query_demo.dataset,
                                         query_demo.episode);
  } else {
    auto by_embedding = client::SearchByEmbedding(query, embedding);
    if (!by_embedding.ok()) {
      return UsageError("search", by_embedding.status().message());
    }
    request = *std::move(by_embedding);
  }
  auto connected = server.Connect();
  if (!connected.ok()) return Fail("search", connected.status());
  auto answer = connected->Search(request);
  if (!answer.ok()) return Fail("search", answer.status());
  absl::PrintF("%s", client::FormatSearchResults(query.model, *answer));
  return 0;
}

}  // namespace vte::client_cli
