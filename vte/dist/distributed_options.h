// Where a training process sits in a data-parallel run: torchrun's
// conventions. RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT and LOCAL_RANK
// come from the environment (torchrun, scripts/train-distributed.sh, a
// Kubernetes Indexed Job) and the --rank / --world_size / --master_addr /
// --master_port flags override them. No variable and no flag: world size 1,
// a single process that opens no socket.
//
// Torch-free values; thread-compatible.
#ifndef VTE_DIST_DISTRIBUTED_OPTIONS_H_
#define VTE_DIST_DISTRIBUTED_OPTIONS_H_

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "absl/status/statusor.h"

namespace vte {

struct DistributedOptions {
  int rank = 0;
  int world_size = 1;
  int local_rank = 0;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  // Every rendezvous wait and collective fails after this long (a rank that
  // died or never came).
  std::chrono::milliseconds timeout{std::chrono::minutes(5)};

  bool distributed() const { return world_size > 1; }
};

// What a command line asked for; unset fields leave the environment's.
struct DistributedFlags {
  std::optional<int64_t> rank, world_size, master_port;
  std::optional<std::string> master_addr;
  std::optional<double> timeout_seconds;
};

// The environment (looked up through `getenv`, default ::getenv) overridden
// by `flags`. InvalidArgument naming the variable or flag for a value that
// is not a number, a world size below 1, a rank outside [0, world size), a
// port outside [1, 65535] or a non-positive timeout.
absl::StatusOr<DistributedOptions> ResolveDistributedOptions(
    const DistributedFlags& flags,
    const std::function<const char*(const char*)>& getenv = nullptr);

}  // namespace vte

#endif  // VTE_DIST_DISTRIBUTED_OPTIONS_H_
