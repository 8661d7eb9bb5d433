#include "vte/dist/data_parallel.h"

#include <chrono>
#include <exception>
#include <torch/csrc/distributed/c10d/ProcessGroup.hpp>

#include "absl/strings/str_cat.h"
#include "vte/dist/exception_message.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

using dist_internal::CurrentExceptionMessage;

constexpr int64_t kFirstBucketBytes = 1 << 20;

// The parameters that take gradients, and their bytes.
std::vector<at::Tensor> TrainedParameters(torch::nn::Module& module,
                                          int64_t* bytes) {
  std::vector<at::Tensor> params;
  *bytes = 0;
  for (const auto& p : module.parameters()) {
    if (!p.requires_grad()) continue;
    params.push_back(p);
    *bytes += p.numel() * static_cast<int64_t>(p.element_size());
  }
  return params;
}

}  // namespace

struct DataParallel::Bucket {
  std::vector<size_t> params;   // indices into params_
  std::vector<int64_t> offset;  // of each in flat, elements
  at::Tensor flat;
  std::vector<bool> ready;
  size_t pending = 0;
  bool launched = false;
  c10::intrusive_ptr<c10d::Work> work;
};

Shard ShardOf(int64_t n, int rank, int world) {
  const int64_t base = n / world, extra = n % world;
  const int64_t begin = rank * base + std::min<int64_t>(rank, extra);
  return {begin, begin + base + (rank < extra ? 1 : 0)};
}

double LossScale(int64_t local, int64_t global, int world) {
  if (world <= 1 || global <= 0) return 1.0;
  return static_cast<double>(world) * static_cast<double>(local) /
         static_cast<double>(global);
}

DataParallel::DataParallel(Passkey, ProcessGroup* group,
                           std::vector<at::Tensor> params,
                           int64_t gradient_bytes)
    : group_(group),
      params_(std::move(params)),
      gradient_bytes_(gradient_bytes) {}

DataParallel::~DataParallel() {
  for (size_t i = 0; i < hooks_.size(); ++i) params_[i].remove_hook(hooks_[i]);
}

std::unique_ptr<DataParallel> DataParallel::Local(torch::nn::Module& module) {
  int64_t bytes = 0;
  TrainedParameters(module, &bytes);
  return std::make_unique<DataParallel>(Passkey{}, nullptr,
                                        std::vector<at::Tensor>{}, bytes);
}

absl::StatusOr<std::unique_ptr<DataParallel>> DataParallel::Create(
    ProcessGroup* group, torch::nn::Module& module, int64_t bucket_bytes) {
  if (group == nullptr || group->world_size() == 1) return Local(module);
  int64_t bytes = 0;
  std::vector<at::Tensor> params = TrainedParameters(module, &bytes);
  // ALGO: every rank starts from rank 0's weights (and buffers: statistics)
  {
    torch::NoGradGuard no_grad;
    std::vector<at::Tensor> state = module.parameters();
    for (const auto& b : module.buffers()) state.push_back(b);
    VTE_RETURN_IF_ERROR(group->Broadcast(state, 0));
  }
  auto dp = std::make_unique<DataParallel>(Passkey{}, group, params, bytes);
  // ALGO: buckets in reverse parameter order, the first one small so that
  // communication starts early in the backward pass
  dp->where_.resize(params.size());
  int64_t filled = 0;
  for (size_t k = params.size(); k-- > 0;) {
    const int64_t b = params[k].numel() * params[k].element_size();
    const int64_t cap =
        dp->buckets_.size() <= 1 ? kFirstBucketBytes : bucket_bytes;
    if (dp->buckets_.empty() || (filled > 0 && filled + b > cap)) {
      dp->buckets_.push_back(std::make_unique<Bucket>());
      filled = 0;
    }
    Bucket& bucket = *dp->buckets_.back();
    const int64_t at =
        bucket.offset.empty()
            ? 0
            : bucket.offset.back() + params[bucket.params.back()].numel();
    dp->where_[k] = {dp->buckets_.size() - 1, bucket.params.size()};
    bucket.params.push_back(k);
    bucket.offset.push_back(at);
    filled += b;
  }
  for (auto& bucket : dp->buckets_) {
    const int64_t n =
        bucket->offset.back() + params[bucket->params.back()].numel();
    bucket->flat = torch::zeros({n}, params[bucket->params[0]].options());
    bucket->ready.assign(bucket->params.size(), false);
  }
  DataParallel* raw = dp.get();
  for (size_t k = 0; k < params.size(); ++k) {
    dp->hooks_.push_back(params[k].register_hook([raw, k](at::Tensor g) {
      raw->OnGradient(k, g);
      return at::Tensor();
    }));
  }
  return dp;
}

void DataParallel::OnGradient(size_t index, const at::Tensor& grad) {
  auto [b, slot] = where_[index];
  Bucket& bucket = *buckets_[b];
  if (bucket.launched || bucket.ready[slot]) return;
  bucket.flat.narrow(0, bucket.offset[slot], grad.numel())
      .copy_(grad.reshape({-1}));
  bucket.ready[slot] = true;
  if (--bucket.pending == 0) Launch(bucket);
}

void DataParallel::Launch(Bucket& b) {
  std::vector<at::Tensor> one = {b.flat};
  c10d::AllreduceOptions ao;
  ao.timeout = group_->options().timeout;
  b.work = group_->gloo()->allreduce(one, ao);
  b.launched = true;
}

absl::Status DataParallel::Backward(const torch::Tensor& loss,
                                    const std::vector<at::Tensor>& inputs) {
  auto backward = [&] {
    if (inputs.empty()) {
      loss.backward();
    } else {
      loss.backward({}, /*retain_graph=*/false, /*create_graph=*/false, inputs);
    }
  };
  if (group_ == nullptr) {
    backward();
    return absl::OkStatus();
  }
  for (auto& b : buckets_) {
    b->pending = b->params.size();
    b->launched = false;
    std::fill(b->ready.begin(), b->ready.end(), false);
    b->work.reset();
  }
  try {
    backward();
    // parameters without a gradient this step count as zeros, in the same
    // bucket order on every rank
    for (auto& b : buckets_) {
      if (b->launched) continue;
      for (size_t s = 0; s < b->params.size(); ++s) {
        if (!b->ready[s]) {
          b->flat.narrow(0, b->offset[s], params_[b->params[s]].numel())
              .zero_();
        }
      }
      Launch(*b);
    }
    const auto t0 = std::chrono::steady_clock::now();
    for (auto& b : buckets_) WaitForWork(*b->work, group_->options().timeout);
    wait_seconds_ +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count();
  } catch (...) {
    return group_->CollectiveError("the gradient all-reduce",
                                   CurrentExceptionMessage());
  }
  // ALGO: the average over the ranks replaces each rank's own gradient
  torch::NoGradGuard no_grad;
  const double inv = 1.0 / group_->world_size();
  for (auto& b : buckets_) {
    b->flat.mul_(inv);
    for (size_t s = 0; s < b->params.size(); ++s) {
      at::Tensor& p = params_[b->params[s]];
      const at::Tensor avg =
          b->flat.narrow(0, b->offset[s], p.numel()).view_as(p);
      if (p.grad().defined()) {
        p.mutable_grad().copy_(avg);
      } else {
        p.mutable_grad() = avg.clone();
      }
    }
  }
  return absl::OkStatus();
}

absl::Status DataParallel::SumOverRanks(std::vector<double>& values) {
  if (group_ == nullptr || values.empty()) return absl::OkStatus();
  std::vector<at::Tensor> t = {
      torch::tensor(values, torch::kFloat64).contiguous()};
  VTE_RETURN_IF_ERROR(group_->AllReduceSum(t));
  const double* p = t[0].data_ptr<double>();
  for (size_t i = 0; i < values.size(); ++i) values[i] = p[i];
  return absl::OkStatus();
}

}  // namespace vte
