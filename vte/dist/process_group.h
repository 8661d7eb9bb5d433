// The processes of one data-parallel training run, joined with
// torch.distributed's C++ engine: a c10d TCPStore hosted by rank 0 at
// master_addr:master_port for the rendezvous, and a c10d ProcessGroupGloo
// over TCP for the collectives. World size 1 opens no socket and every
// collective is the identity, so a single process trains exactly as it
// would without this class.
//
// Faults: every wait and collective is bounded by the options' timeout. A
// collective that fails (a peer died, or did not answer in time) comes back
// as Unavailable naming the ranks that stopped: each rank bumps a heartbeat
// counter in the store every `heartbeat` interval, and the ranks whose
// counters stand still are the dead ones (rank 0 dead: the store is gone).
//
// Threading: one training thread calls the collectives; a private thread
// beats the heart. Ownership: the group owns its store connections and the
// Gloo group; destroying it stops the heartbeat.
#ifndef VTE_DIST_PROCESS_GROUP_H_
#define VTE_DIST_PROCESS_GROUP_H_

#include <ATen/core/Tensor.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/dist/distributed_options.h"

namespace c10d {
class ProcessGroup;
class Work;
}  // namespace c10d

namespace google::protobuf {
class Message;
}  // namespace google::protobuf

namespace vte {

class ProcessGroup {
 public:
  // Joins the run. `run_digest` names what this rank trains (its config and
  // dataset): every rank compares with rank 0's before any training, and
  // all ranks refuse (FailedPrecondition naming the rank and both digests)
  // when one differs. DeadlineExceeded when the ranks do not all arrive
  // within the timeout; Unavailable for a store that cannot be reached or
  // hosted (a port in use).
  static absl::StatusOr<std::unique_ptr<ProcessGroup>> Join(
      const DistributedOptions& options, uint64_t run_digest,
      std::chrono::milliseconds heartbeat = std::chrono::milliseconds(500));

  ~ProcessGroup();
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  int rank() const { return options_.rank; }
  int world_size() const { return options_.world_size; }
  bool is_root() const { return options_.rank == 0; }
  const DistributedOptions& options() const { return options_; }

  // Sums each tensor (dense, CPU, contiguous) over the ranks, in place.
  absl::Status AllReduceSum(std::vector<at::Tensor>& tensors);
  // Copies rank `root`'s tensors into every rank's, in place.
  absl::Status Broadcast(std::vector<at::Tensor>& tensors, int root = 0);
  // Returns when every rank has called it.
  absl::Status Barrier();

  // The Gloo group (DataParallel's asynchronous all-reduces); null at
  // world size 1.
  c10d::ProcessGroup* gloo() const;

  // A failed collective as Unavailable naming the ranks whose heartbeats
  // stopped (waits two heartbeat intervals to see), or rank 0's store.
  absl::Status CollectiveError(const std::string& what,
                               const std::string& cause);

  struct Impl;
  // Only Join makes one.
  class Passkey {
    explicit Passkey() = default;
    friend class ProcessGroup;
  };
  ProcessGroup(Passkey, DistributedOptions options, std::unique_ptr<Impl> impl);

 private:
  DistributedOptions options_;
  std::unique_ptr<Impl> impl_;
};

// Joins the run `options` describes, with a digest of what every rank must
// train alike: `config`'s text (null: no config), the bytes of each of
// `files` and each of `extras`. Null at world size 1 (one process: nothing
// read, no socket). Errors: a file that cannot be read (its path named),
// Join's (a rank with another digest: FailedPrecondition).
absl::StatusOr<std::unique_ptr<ProcessGroup>> JoinRun(
    const DistributedOptions& options, const google::protobuf::Message* config,
    const std::vector<std::string>& files,
    const std::vector<std::string>& extras = {});

// Waits for a collective the way its latency is lowest here: polling it
// (yielding the core) for a short while before blocking in work.wait. A
// blocked thread lets its virtual CPU halt, and waking it costs about a
// millisecond on the virtual machines measured (docs/distributed.md), more
// than a small all-reduce itself. Throws what work.wait throws.
void WaitForWork(c10d::Work& work, std::chrono::milliseconds timeout);

}  // namespace vte

#endif  // VTE_DIST_PROCESS_GROUP_H_
