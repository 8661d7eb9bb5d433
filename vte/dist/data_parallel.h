// Data-parallel training of one module over a ProcessGroup, the way
// PyTorch's DistributedDataParallel does it: the weights start equal (rank
// 0's are broadcast), and the gradients are averaged over the ranks in
// buckets during the backward pass: a hook on each parameter copies its
// gradient into its bucket, and a full bucket's all-reduce (c10d Gloo,
// asynchronous) starts at once, overlapping the rest of the backward pass.
// (c10d's own Reducer needs torch/csrc/distributed/autograd headers that
// Debian's libtorch does not ship.) Buckets are filled in reverse parameter
// order, the order the backward pass produces gradients in; every rank must
// run the same graph, as with DDP. Each rank trains on its shard of every
// global batch (ShardOf); a loss that is a mean over the shard's units is
// scaled by LossScale so that the averaged gradient is the global batch's.
//
// At world size 1 (or without a group) nothing is shared and Backward is
// loss.backward(): the single-process run is unchanged.
//
// Threading: the training thread only. Ownership: refers to the group and
// the module, which must outlive it. Errors: Backward's Unavailable names
// the ranks that stopped (ProcessGroup::CollectiveError).
#ifndef VTE_DIST_DATA_PARALLEL_H_
#define VTE_DIST_DATA_PARALLEL_H_

#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/dist/process_group.h"

namespace vte {

// The rows [begin, end) of a global batch of `n` rows that `rank` of
// `world` trains on: contiguous, sizes differing by at most one.
struct Shard {
  int64_t begin = 0, end = 0;
  int64_t size() const { return end - begin; }
};
Shard ShardOf(int64_t n, int rank, int world);

// The factor for a rank's mean loss over `local` of `global` units so that
// averaging the ranks' gradients gives the gradient of the global mean:
// world x local / global (1 at world size 1).
double LossScale(int64_t local, int64_t global, int world);

class DataParallel {
 public:
  // Broadcasts rank 0's parameters and buffers and builds the reducer.
  // `group` may be null (single process).
  static absl::StatusOr<std::unique_ptr<DataParallel>> Create(
      ProcessGroup* group, torch::nn::Module& module,
      int64_t bucket_bytes = 25 << 20);
  // One process: Backward is loss.backward(inputs), nothing is shared.
  static std::unique_ptr<DataParallel> Local(torch::nn::Module& module);
  ~DataParallel();

  int rank() const { return group_ == nullptr ? 0 : group_->rank(); }
  int world_size() const {
    return group_ == nullptr ? 1 : group_->world_size();
  }
  bool is_root() const { return rank() == 0; }
  ProcessGroup* group() const { return group_; }

  // loss.backward() with the gradients averaged over the ranks. With
  // `inputs` (e.g. the module's parameters, to skip others' gradients),
  // only their gradients are formed, as loss.backward(inputs) does.
  absl::Status Backward(const torch::Tensor& loss,
                        const std::vector<at::Tensor>& inputs = {});

  // Sums each value over the ranks in place (float64), e.g. the shares of
  // an epoch's loss that the log reports. Nothing at world size 1.
  absl::Status SumOverRanks(std::vector<double>& values);

  // Bytes all-reduced per step (all parameters' gradients).
  int64_t gradient_bytes() const { return gradient_bytes_; }

  // Seconds spent waiting for the all-reduces after the backward pass, over
  // all steps (the communication the backward pass did not hide).
  double wait_seconds() const { return wait_seconds_; }

  struct Bucket;
  class Passkey {
    explicit Passkey() = default;
    friend class DataParallel;
  };
  DataParallel(Passkey, ProcessGroup* group, std::vector<at::Tensor> params,
               int64_t gradient_bytes);

 private:
  // The hook of parameter `index`: its gradient into its bucket.
  void OnGradient(size_t index, const at::Tensor& grad);
  void Launch(Bucket& b);

  ProcessGroup* group_;
  std::vector<at::Tensor> params_;
  int64_t gradient_bytes_;
  std::vector<std::unique_ptr<Bucket>> buckets_;
  std::vector<std::pair<size_t, size_t>> where_;  // param -> (bucket, slot)
  std::vector<unsigned> hooks_;
  double wait_seconds_ = 0;
};

}  // namespace vte

#endif  // VTE_DIST_DATA_PARALLEL_H_
