// The LOVE skill extractor (Jiang et al. 2022, "Learning Options via
// Compression"), a hierarchical state-space model over state-action
// trajectories, as used by VTE (docs/method.md section 3). Per step t it infers
// a boundary m_t (read = a new skill starts, copy = the previous one goes on),
// a skill z_t from a vector-quantised codebook and an abstract state s_t from
// which the action a_t is reconstructed.
//
//   q(m_t | x_{<=t}, a_{<t})   causal Conv1d stack over combine(a_{t-1}, x_t)
//   q(z_t | x_{1:T}, a_{1:T})  bidirectional GRU over combine(a_t, x_t), then
//                              concat(fwd[t-1], bwd[t]) -> MLP -> codebook
//   abstract state             z_t where m_t = read, else the previous one
//   q(s_t | z, x_t)            Normal(mean, sigmoid std) of state_size
//   p(a_t | s_t)               MLP decoder (MSE)
//   p(m_t | s_{t-1})           Linear prior, forced to copy after
//                              max_segments reads and to read once a
//                              segment reaches max_segment_length
//   p(z_t | x_t) at reads      Linear prior over the codebook (for KL(z))
//   p(s_t)                     learned Normal (for KL(s))
//
// Loss = recon + kl_z_weight KL(z) + kl_s_weight KL(s) + kl_m_weight KL(m)
//        + infocost_coef InfoCost + vq_weight VQ,
// every term masked by the valid-step mask, so padding never contributes.
//
// Where the paper (P) and the reference code (C) disagree, or the reference
// does something our variable-length setting cannot, we chose:
//  - Padding: C zero-pads every trajectory to 1000 steps and trains on the
//    padding; we mask it out of every loss, statistic and output: BatchNorm
//    statistics are taken over valid steps only, the GRU's backward
//    direction runs on each trajectory reversed within its length (so it
//    starts at the trajectory's own last valid step, as with packing) and
//    the conv stack is causal.
//  - Forced reads: C forces reads at its first init_size + 1 positions and
//    its last init_size positions (which include context/padding steps); we
//    force a read at the first and at the last valid step of each
//    trajectory. Extract reports those two steps as saturated read logits.
//  - Minimum segment length: C drops a read at distance <= 2 from the
//    previous kept read; we drop reads at distance < min_segment_length (so
//    3 reproduces C), before the forced reads are applied.
//  - a_{-1}: C zeroes the *encoded* previous action at t = 0; so do we.
//  - KL(z): P's generative model has p(z_t | x_t, z_{t-1}, m_{t-1}); C never
//    computes it (its prior is unused). We implement it as a Linear prior on
//    the encoded observation at read steps (KL is 0 on copies), weight
//    kl_z_weight (0 reproduces C).
//  - KL(s): C's prior is a Linear layer on a zeroed belief, i.e. a learned
//    constant Normal; we keep that as two learned vectors.
//  - KL(m): as C, a single-sample estimate with the relaxed-Bernoulli
//    (concrete) densities at the sampled logit; we skip the two forced steps.
//  - InfoCost: P defines -E[sum_t log p_z(z_t) m_t] with p_z the marginal of
//    skills over read steps; C computes that marginal from softmax(-d) on
//    separate boundary samples but samples skills from softmax(-d / 0.1).
//    We use the sampling distribution q = softmax(-d / skill_temperature)
//    and the same boundary sample for both.
//  - InfoCost coefficient and KL weights: the reference VTE code zeroes the
//    coefficient after the first step and the KL weights; here they are
//    configuration (see configs/pipeline_<env>.pbtxt for the shipped choice).
//  - The state posterior's standard deviation is sigmoid(.) + 1e-4 (C has no
//    floor; the floor keeps KL(s) finite).
//  - Evaluation: C divides the boundary logits by the temperature and takes
//    the argmax; we take the argmax of the logits (the same decision), the
//    most probable skill (not a sample) and the state mean.
//  - SE-Logit (what VTE consumes): P says logits, C feeds hard sampled
//    boundaries; Extract returns the logits (skill logit = -squared
//    distance to each code, boundary logits [read, copy]).
#ifndef VTE_MODELS_LOVE_H_
#define VTE_MODELS_LOVE_H_

#include <torch/torch.h>

#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/models/trajectory_batch.h"
#include "vte/v1/pipeline_config.pb.h"

namespace vte {

// The extractor's per-step output consumed by VTE (SE-Logit). Both are
// float32 and zero on padding steps.
struct SkillLogits {
  torch::Tensor
      skill_logits;  // [B, T, num_skills]: -squared distance to each code
  torch::Tensor boundary_logits;  // [B, T, 2]: [read, copy]
};

// One evaluation of the objective on a batch. `total` carries gradients;
// the doubles are the (unweighted) terms, each a mean over valid steps,
// except infocost and segments, which are per trajectory.
struct LoveLoss {
  torch::Tensor total;
  double recon = 0.0;     // action MSE
  double kl_z = 0.0;      // KL(q(z) || p(z | x)) at read steps
  double kl_s = 0.0;      // KL(q(s) || p(s)), summed over state dimensions
  double kl_m = 0.0;      // KL(q(m) || p(m)) estimate at non-forced steps
  double infocost = 0.0;  // -sum_t log p_z(z_t) m_t, mean over trajectories
  double vq = 0.0;        // codebook + commitment MSE
  double neg_elbo = 0.0;  // recon + kl_z + kl_s + kl_m
  double segments = 0.0;  // reads per trajectory
};

// Everything one pass infers, for inspection and tests (float32, [B, T, .]).
struct LoveForward {
  torch::Tensor boundary_logits;  // posterior logits [read, copy] (raw)
  torch::Tensor boundaries;    // hard one-hot [read, copy] used; 0 on padding
  torch::Tensor skill_logits;  // -squared distances [B, T, num_skills]
  torch::Tensor skills;        // int64 [B, T]: the code chosen at each step
  torch::Tensor action_recon;  // decoded actions [B, T, act_dim]
};

// A batch that is one rank's share of a global batch in data-parallel
// training (vte/dist/data_parallel.h). Loss then takes every statistic that
// spans the batch over the global one: BatchNorm's mean and variance, the
// skill marginal of InfoCost and every count a term is divided by; and it
// draws the noise of every global row (in order, from the same generator on
// every rank) and keeps its own rows'. Each term it returns, `total`
// included, is then this rank's share: the shares summed over the ranks are
// the global batch's terms, equal to one process's up to the order of float
// sums, so a rank backpropagates world_size x total for DataParallel's
// average to be the global batch's gradient.
struct LoveShard {
  std::vector<int64_t> global_lengths;  // preprocessed length of every row
  int64_t begin = 0;  // where this batch's rows start among them
  int world_size = 1;
  // Sums a float tensor over the ranks, differentiably
  // (vte/dist/all_reduce_with_grad.h); throws when the collective fails.
  std::function<torch::Tensor(const torch::Tensor&)> sum;
};

// Checks every field the module and the training loop read; InvalidArgument
// naming the field.
absl::Status ValidateLoveConfig(const vte::v1::LoveConfig& c);

class LoveImpl : public torch::nn::Module {
 public:
  // `config` must pass ValidateLoveConfig (use MakeLove to check it).
  LoveImpl(int64_t obs_dim, int64_t act_dim, const vte::v1::LoveConfig& config);

  // The objective on a batch. In training mode boundaries are Gumbel-softmax
  // samples at `gumbel_temperature` (hard, straight-through), skills are
  // sampled from softmax(-d / skill_temperature), states are sampled and
  // BatchNorm uses (and updates) batch statistics over valid steps; in eval
  // mode every choice is the most probable one and BatchNorm uses its
  // running statistics. Noise is drawn from `gen`, row by row over each
  // row's valid steps only, so extra padding changes nothing. With `shard`,
  // `b` is its rows of a global batch (see LoveShard; training mode only).
  LoveLoss Loss(const TrajectoryBatch& b, double gumbel_temperature,
                double infocost_coef, at::Generator& gen,
                const LoveShard* shard = nullptr);

  // One pass without the loss (same sampling rules as Loss).
  LoveForward Forward(const TrajectoryBatch& b, double gumbel_temperature,
                      at::Generator& gen);

  // SE-Logit: deterministic, as in eval mode whatever the module's mode
  // (running BatchNorm statistics), under NoGradGuard; does not change the
  // module, so concurrent calls are safe. The returned tensors are ordinary
  // (not inference-mode) tensors.
  SkillLogits Extract(const TrajectoryBatch& b);

  int64_t obs_dim() const { return obs_dim_; }
  int64_t act_dim() const { return act_dim_; }
  const vte::v1::LoveConfig& config() const { return config_; }

 private:
  struct Pass;
  struct Encoded {
    torch::Tensor enc_obs;          // [B, T, H]
    torch::Tensor boundary_logits;  // [B, T, 2]
    torch::Tensor skill_embedding;  // [B, T, H] before quantisation
    torch::Tensor skill_logits;     // [B, T, L]
  };
  Encoded Encode(const TrajectoryBatch& b, bool batch_stats,
                 const LoveShard* shard);
  Pass Run(const TrajectoryBatch& b, double gumbel_temperature,
           double infocost_coef, at::Generator& gen, bool with_loss_terms,
           const LoveShard* shard);

  int64_t obs_dim_;
  int64_t act_dim_;
  vte::v1::LoveConfig config_;

  torch::nn::Linear obs_encoder_{nullptr}, action_encoder_{nullptr},
      combine_{nullptr};
  std::vector<torch::nn::Conv1d> boundary_convs_;
  std::vector<torch::Tensor> bn_weight_, bn_bias_, bn_mean_, bn_var_;
  torch::nn::Conv1d boundary_out_{nullptr};
  torch::nn::GRU skill_gru_{nullptr};
  torch::nn::Sequential skill_feat_{nullptr};
  torch::Tensor codebook_;
  torch::nn::Linear skill_prior_{nullptr};
  torch::nn::Linear abstract_feat_{nullptr};
  torch::nn::Linear state_mean_{nullptr}, state_std_{nullptr};
  torch::Tensor prior_state_mean_, prior_state_std_;
  torch::nn::Linear state_feat_{nullptr};
  torch::nn::Sequential action_decoder_{nullptr};
  torch::nn::Linear prior_boundary_{nullptr};
};
TORCH_MODULE(Love);

// Validates `config` and builds a freshly initialised extractor (seed torch
// first for a reproducible initialisation).
absl::StatusOr<Love> MakeLove(int64_t obs_dim, int64_t act_dim,
                              const vte::v1::LoveConfig& config);

// Weights and BatchNorm statistics; written atomically (temporary + rename).
absl::Status SaveLove(Love& love, const std::string& path);
// Builds an extractor for (obs_dim, act_dim, config) and loads `path` into
// it, in eval mode; InvalidArgument if the file does not fit.
absl::StatusOr<Love> LoadLove(const std::string& path, int64_t obs_dim,
                              int64_t act_dim,
                              const vte::v1::LoveConfig& config);

}  // namespace vte

#endif  // VTE_MODELS_LOVE_H_
