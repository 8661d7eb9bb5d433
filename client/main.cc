// vte-client: drives vte-server. MuJoCo rollouts conditioned on a
// demonstration's embedding, batch embedding / classification / return
// prediction of dataset files, model listing, health probes, load tests.
#include "client/commands.h"
#include "vte/util/cli.h"

int main(int argc, char** argv) {
  vte::CommandLineApp app("vte-client", "call a vte-server");
  app.AddCommand(
      "rollout",
      "embed a demonstration, then run episodes calling Act every step",
      vte::client_cli::Rollout);
  app.AddCommand("embed", "embed a dataset's trajectories (CSV)",
                 vte::client_cli::Embed);
  app.AddCommand("classify", "classify a dataset's trajectories by level (CSV)",
                 vte::client_cli::Classify);
  app.AddCommand("predict-return", "predict a dataset's returns (CSV)",
                 vte::client_cli::PredictReturn);
  app.AddCommand("search",
                 "the dataset trajectories nearest to a demonstration or an "
                 "embedding",
                 vte::client_cli::Search);
  app.AddCommand("models", "list the served models and their metadata",
                 vte::client_cli::Models);
  app.AddCommand("health", "grpc.health.v1 check; exit 0 if SERVING",
                 vte::client_cli::Health);
  app.AddCommand("reload",
                 "ask the server to re-read its model repository now (an "
                 "admin call: --server defaults to the admin listener)",
                 vte::client_cli::Reload);
  app.AddCommand("bench", "closed-loop load test of Act or Embed",
                 vte::client_cli::Bench);
  return app.Run(argc, argv);
}
