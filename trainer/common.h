// What every vte-trainer command shares: its exit codes and its one error
// line, "vte-trainer <command>: <message>" on stderr.
#ifndef VTE_TRAINER_COMMON_H_
#define VTE_TRAINER_COMMON_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "vte/dist/distributed_options.h"
#include "vte/util/cli.h"

namespace vte::trainer {

// The work failed (a training loop, a rollout, a file that cannot be
// written).
inline constexpr int kExitFailed = 1;
// A flag or an input (config, dataset, bundle) was refused.
inline constexpr int kExitBadInput = 2;

// kExitBadInput for InvalidArgument, NotFound and FailedPrecondition (an
// input that lacks what the command needs), kExitFailed otherwise.
int ExitCodeFor(const absl::Status& status);

// Prints "vte-trainer <command>: <status.message()>" to stderr and returns
// `exit_code`.
int Fail(absl::string_view command, const absl::Status& status, int exit_code);

// The same with ExitCodeFor(status).
int Fail(absl::string_view command, const absl::Status& status);

// `status` (same code) with `prefix` in front of its message, e.g. the flag
// or the file it concerns.
absl::Status Prefixed(absl::string_view prefix, const absl::Status& status);

// The data-parallel flags of a training command (--rank, --world_size,
// --master_addr, --master_port, --dist_timeout), which override torchrun's
// environment (RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT).
class DistributedFlagSet {
 public:
  void AddTo(FlagSet& flags);
  // The environment overridden by the flags given; their errors.
  absl::StatusOr<DistributedOptions> Resolve() const;

 private:
  int64_t rank_ = -1, world_size_ = 0, master_port_ = 0;
  std::string master_addr_;
  double timeout_seconds_ = 0;
};

}  // namespace vte::trainer

#endif  // VTE_TRAINER_COMMON_H_
