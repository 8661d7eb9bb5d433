#include "trainer/common.h"

#include "absl/strings/str_cat.h"
#include "vte/util/cli.h"

namespace vte::trainer {

int ExitCodeFor(const absl::Status& status) {
  switch (status.code()) {
    case absl::StatusCode::kInvalidArgument:
    case absl::StatusCode::kNotFound:
    case absl::StatusCode::kFailedPrecondition:
      return kExitBadInput;
    default:
      return kExitFailed;
  }
}

int Fail(absl::string_view command, const absl::Status& status, int exit_code) {
  return PrintCommandError(absl::StrCat("vte-trainer ", command),
                           status.message(), exit_code);
}

int Fail(absl::string_view command, const absl::Status& status) {
  return Fail(command, status, ExitCodeFor(status));
}

absl::Status Prefixed(absl::string_view prefix, const absl::Status& status) {
  return absl::Status(status.code(), absl::StrCat(prefix, status.message()));
}

void DistributedFlagSet::AddTo(FlagSet& flags) {
  flags.Int("rank", &rank_,
            "data-parallel rank (-1: $RANK, else 0; torchrun's conventions)");
  flags.Int("world_size", &world_size_,
            "data-parallel ranks (0: $WORLD_SIZE, else 1)");
  flags.String("master_addr", &master_addr_,
               "rank 0's address (empty: $MASTER_ADDR, else 127.0.0.1)");
  flags.Int("master_port", &master_port_,
            "rank 0's rendezvous port (0: $MASTER_PORT, else 29500)");
  flags.Double("dist_timeout", &timeout_seconds_,
               "seconds before a rendezvous or collective fails (0: 300)");
}

absl::StatusOr<DistributedOptions> DistributedFlagSet::Resolve() const {
  DistributedFlags f;
  if (rank_ >= 0) f.rank = rank_;
  if (world_size_ > 0) f.world_size = world_size_;
  if (master_port_ > 0) f.master_port = master_port_;
  if (!master_addr_.empty()) f.master_addr = master_addr_;
  if (timeout_seconds_ > 0) f.timeout_seconds = timeout_seconds_;
  return ResolveDistributedOptions(f);
}

}  // namespace vte::trainer
