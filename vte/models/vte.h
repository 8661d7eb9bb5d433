// VTE, the variational trajectory encoder (docs/method.md section 4): per-step
// features -> input adapter -> positional encoding -> pre-norm transformer ->
// mean over valid steps -> Gaussian posterior q(e | tau) over an
// embedding_dim embedding; the decoder is a Gaussian conditional policy
// p(a | x, e), so maximising the reconstruction term is behaviour cloning.
//
// Per-step features, by VteConfig.input:
//   SKILL_LOGITS    concat(skill logits z_t [num_skills], boundary logits
//                   m_t [2]) from the frozen LOVE extractor
//                   (SkillLogitFeatures); e^z = MLP(z_t) and e^m = MLP(m_t),
//                   feature_width each.
//   OBS_ACTION_MLP  concat(x_t, a_t) (ObsActionFeatures), the VTE-MLP
//                   baseline: Linear(obs + act -> feature_width) ELU
//                   Linear(-> 2 feature_width) ELU Linear(-> 2 feature_width)
//                   (128 -> 256 -> 256 at the reference feature_width 128).
// Either adapter yields 2 feature_width per step, projected linearly to
// model_width when the two differ.
//
// The decoder sees the same observations as the caller gives it (the
// training pipeline standardises them with the dataset statistics) and the
// raw (not z-scored) embedding; it is a tanh-squashed Gaussian
// (vte::SquashedGaussianActor) whose log-likelihood clamps actions to
// (-1 + 1e-6, 1 - 1e-6).
//
// Submodule names are checkpoint keys: "skill_mlp", "boundary_mlp" or
// "obs_action_mlp", optional "input_proj", "encoder", "mu_head",
// "logvar_head", "decoder".
//
// Not thread-safe in training mode; in eval mode under InferenceMode the
// const-like methods may run concurrently.
#ifndef VTE_MODELS_VTE_H_
#define VTE_MODELS_VTE_H_

#include <torch/torch.h>

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/models/trajectory_batch.h"
#include "vte/nn/squashed_gaussian_actor.h"
#include "vte/nn/transformer.h"
#include "vte/v1/pipeline_config.pb.h"

namespace vte {

// The data dimensions a model is built for (num_skills is only read with
// SKILL_LOGITS input).
struct VteDims {
  int64_t obs_dim = 0;
  int64_t act_dim = 0;
  int64_t num_skills = 0;
};

// q(e | tau) for a batch of trajectories, each [B, embedding_dim]: the mean,
// the log-variance and one reparameterised sample z = mu + exp(logvar / 2) eps.
struct VtePosterior {
  torch::Tensor mu;
  torch::Tensor logvar;
  torch::Tensor z;
};

// The loss and its terms, scalars:
//   loss = bc_alpha * bc + kld_alpha * kl / max(1, kl_shared_steps).
struct VteLossTerms {
  torch::Tensor loss;
  torch::Tensor bc;  // mean over sampled transitions of -log p(a | x, e)
  torch::Tensor kl;  // mean over trajectories of KL(q(e | tau) || N(0, I))
};

// Every field the model and its training loop read, checked; the error
// names the field ("VteConfig.model_width must be positive").
absl::Status ValidateVteConfig(const vte::v1::VteConfig& config);

// Per-step feature width the encoder consumes for `config.input()`.
int64_t VteFeatureDim(const vte::v1::VteConfig& config, const VteDims& dims);

// SKILL_LOGITS features: concat(skill_logits [B, T, l], boundary_logits
// [B, T, 2]) -> [B, T, l + 2].
torch::Tensor SkillLogitFeatures(const torch::Tensor& skill_logits,
                                 const torch::Tensor& boundary_logits);
// OBS_ACTION_MLP features: concat(obs, act) -> [B, T, obs + act], zero on
// padding.
torch::Tensor ObsActionFeatures(const TrajectoryBatch& batch);

// The skill-pooling baseline's embedding (docs/method.md section 6): the mean
// of the skill logits over valid steps, [B, T, l] x mask [B, T] -> [B, l].
torch::Tensor SkillPoolingEmbedding(const torch::Tensor& skill_logits,
                                    const torch::Tensor& mask);

class VteImpl : public torch::nn::Module {
 public:
  // `config` must pass ValidateVteConfig (checked with TORCH_CHECK).
  VteImpl(const vte::v1::VteConfig& config, const VteDims& dims);

  // features [B, T, feature_dim()], mask [B, T] bool (true = valid, at least
  // one per row; padding may hold anything finite). The sample z draws its
  // noise from the default torch generator. Padding does not change mu or
  // logvar.
  VtePosterior forward(const torch::Tensor& features,
                       const torch::Tensor& mask);
  // The same without the sample (z = mu): draws no random numbers, so it is
  // what inference uses (Embed, the embedding tables).
  VtePosterior Encode(const torch::Tensor& features, const torch::Tensor& mask);

  // log p(a | x, e) of the decoder: obs [..., obs_dim], e [..., embedding_dim],
  // act [..., act_dim] -> [...].
  torch::Tensor DecoderLogProb(const torch::Tensor& obs, const torch::Tensor& e,
                               const torch::Tensor& act);

  // Actions of the decoder policy for obs [N, obs_dim] and e [N,
  // embedding_dim]: tanh(mean) if `deterministic`, else a sample drawing from
  // `gen`.
  torch::Tensor Act(const torch::Tensor& obs, const torch::Tensor& e,
                    bool deterministic,
                    c10::optional<at::Generator> gen = c10::nullopt);

  // The training objective for trajectories `features`/`mask` and K decoder
  // transitions per trajectory, obs_samples [B, K, obs_dim] and act_samples
  // [B, K, act_dim] (transition k of row b comes from trajectory b). With
  // `sample`, every transition draws its own e from its trajectory's
  // posterior (default generator); otherwise e = mu (deterministic, used by
  // validation and tests).
  //
  // A data-parallel rank holds rows [noise_begin, noise_begin + B) of a
  // global batch of `noise_rows` (0: the call's own B): the noise is drawn
  // for the whole batch, as one process would, and its rows are used, so
  // the ranks together train exactly what one process does.
  VteLossTerms Loss(const torch::Tensor& features, const torch::Tensor& mask,
                    const torch::Tensor& obs_samples,
                    const torch::Tensor& act_samples, bool sample = true,
                    int64_t noise_begin = 0, int64_t noise_rows = 0);

  // KL(N(mu, diag exp(logvar)) || N(0, I)) per row: [B, E] -> [B].
  static torch::Tensor KlToStandardNormal(const torch::Tensor& mu,
                                          const torch::Tensor& logvar);

  const vte::v1::VteConfig& config() const { return config_; }
  const VteDims& dims() const { return dims_; }
  int64_t feature_dim() const { return feature_dim_; }
  int64_t embedding_dim() const { return config_.embedding_dim(); }
  SquashedGaussianActor& decoder() { return decoder_; }

 private:
  vte::v1::VteConfig config_;
  VteDims dims_;
  int64_t feature_dim_ = 0;
  torch::nn::Sequential skill_mlp_{nullptr};
  torch::nn::Sequential boundary_mlp_{nullptr};
  torch::nn::Sequential obs_action_mlp_{nullptr};
  torch::nn::Linear input_proj_{nullptr};
  TransformerEncoder encoder_{nullptr};
  torch::nn::Linear mu_head_{nullptr};
  torch::nn::Linear logvar_head_{nullptr};
  SquashedGaussianActor decoder_{nullptr};
};
TORCH_MODULE(Vte);

// Saves the module's parameters atomically (a temporary file renamed over
// `path`).
absl::Status SaveVte(Vte& model, const std::string& path);
// Builds a model for `config`/`dims` and loads `path` into it (eval mode).
// Errors name the path; a file from a different architecture is refused.
absl::StatusOr<Vte> LoadVte(const std::string& path,
                            const vte::v1::VteConfig& config,
                            const VteDims& dims);

}  // namespace vte

#endif  // VTE_MODELS_VTE_H_
