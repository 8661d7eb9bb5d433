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
#include "vte/client/demonstration.h"
#include "vte/client/vte_client.h"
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

// --demo's "<path>:<episode>", read (client::ReadDemonstration) into
// `*demo`. Returns -1 to continue, else the exit code after printing the
// error: 2 for a malformed spec (UsageError), 1 for a file that fails
// (Fail).
int LoadDemo(const std::string& command, const std::string& spec,
             client::Demonstration* demo);

}  // namespace vte::client_cli

#endif  // VTE_CLIENT_COMMON_H_
