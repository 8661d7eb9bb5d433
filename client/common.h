// Helpers shared by the vte-client commands.
#ifndef VTE_CLIENT_COMMON_H_
#define VTE_CLIENT_COMMON_H_

#include <cstdint>
#include <iostream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "vte/client/vte_client.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/util/cli.h"

namespace vte::client_cli {

// The data plane's default address, and the admin listener's (the admin
// commands' default; it speaks plaintext).
inline constexpr char kDefaultServer[] = "localhost:8500";
inline constexpr char kDefaultAdminServer[] = "127.0.0.1:8502";

// --server, --timeout and the --tls_* flags, common to every command.
struct ServerFlags {
  std::string server = kDefaultServer;
  double timeout_seconds = 30.0;
  client::ChannelSecurity tls;
  void Register(FlagSet& flags);
  // Errors name the flag (a TLS file that does not check out).
  absl::StatusOr<client::VteClient> Connect() const;
};

// Prints "vte-client <command>: <status>" (code and message: the client's
// failures are mostly RPC errors, whose code matters) to stderr and
// returns 1.
int Fail(const std::string& command, const absl::Status& status);

// Prints "vte-client <command>: <message>" to stderr and returns 2: a flag
// was refused.
int UsageError(const std::string& command, absl::string_view message);

// "<path>:<episode>" -> (path, episode).
absl::Status ParseDemo(const std::string& spec, std::string* path,
                       int* episode);

// Episode i of `ds` as a request trajectory.
void FillTrajectory(const TrajectoryDataset& ds, int episode,
                    v1::Trajectory* t);

// The episodes to process: split "all" | "train" | "heldout", then the
// shard (index i of count: every count-th episode from i).
absl::StatusOr<std::vector<int>> SelectEpisodes(const TrajectoryDataset& ds,
                                                const std::string& split,
                                                int shard_index,
                                                int shard_count);

// Splits `episodes` into calls of at most `batch` trajectories that keep
// within the server's limits (trajectories, total steps, message bytes).
std::vector<std::vector<int>> PlanCalls(const TrajectoryDataset& ds,
                                        const std::vector<int>& episodes,
                                        int batch,
                                        const v1::ServingLimits& limits);

}  // namespace vte::client_cli

#endif  // VTE_CLIENT_COMMON_H_
