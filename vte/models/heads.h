// The downstream heads of docs/method.md section 5: a level classifier and a
// return regressor over trajectory embeddings, each an MLP (ReLU) that
// carries its own input standardisation (the training split's per-dimension
// mean/std) and, for the regressor, its target standardisation, so that a
// saved head maps raw embeddings to logits or returns by itself.
//
// Checkpoint keys: "net" (the MLP, "net.0", "net.2", ...) and the buffers
// "input_mean", "input_std", "target_mean", "target_std".
#ifndef VTE_MODELS_HEADS_H_
#define VTE_MODELS_HEADS_H_

#include <torch/torch.h>

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "vte/models/heads_split.h"
#include "vte/v1/pipeline_config.pb.h"

namespace vte {

class HeadImpl : public torch::nn::Module {
 public:
  HeadImpl(int64_t in_dim, const std::vector<int64_t>& hidden, int64_t out_dim);

  // Raw embeddings [N, in_dim] -> [N, out_dim]: the network's output on
  // z-scored inputs, mapped back through the target statistics (identity
  // for a classifier: logits).
  torch::Tensor forward(const torch::Tensor& e);
  // The network's output before the target mapping (standardised targets).
  torch::Tensor Standardized(const torch::Tensor& e);

  // Sets the buffers (1-d tensors of in_dim / out_dim values).
  void SetInputStats(const torch::Tensor& mean, const torch::Tensor& std);
  void SetTargetStats(const torch::Tensor& mean, const torch::Tensor& std);

  int64_t in_dim() const { return in_dim_; }
  int64_t out_dim() const { return out_dim_; }
  const torch::Tensor& input_mean() const { return input_mean_; }
  const torch::Tensor& input_std() const { return input_std_; }
  const torch::Tensor& target_mean() const { return target_mean_; }
  const torch::Tensor& target_std() const { return target_std_; }

 private:
  int64_t in_dim_;
  int64_t out_dim_;
  torch::nn::Sequential net_{nullptr};
  torch::Tensor input_mean_, input_std_, target_mean_, target_std_;
};
TORCH_MODULE(Head);

absl::Status SaveHead(Head& head, const std::string& path);  // atomic
// Loads a head of the given shape (eval mode); errors name the path.
absl::StatusOr<Head> LoadHead(const std::string& path, int64_t in_dim,
                              const std::vector<int64_t>& hidden,
                              int64_t out_dim);

// The paper's "relative regression error", also the regression loss:
// mean(|y_hat - y| / |y|) over all entries (|y| floored at 1e-8).
torch::Tensor RelativeError(const torch::Tensor& y_hat, const torch::Tensor& y);

// The collapse check of the skill-pooling baseline: per-dimension statistics
// of a set of embeddings [N, dim] (population std).
struct EmbeddingSpread {
  std::vector<double> mean, std, min, max;
  double mean_std = 0;  // average over dimensions of std
  double min_std = 0;
  double max_std = 0;
};
EmbeddingSpread ComputeSpread(const torch::Tensor& e);

}  // namespace vte

#endif  // VTE_MODELS_HEADS_H_
