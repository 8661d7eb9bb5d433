// GCPC, the slot-based masked autoencoder baseline (Zeng et al. 2024;
// docs/method.md section 6), and GCPC-NR, the same without the return input.
//
// Tokens, in this order (the transformer sees one sequence of 1 + S + T):
//   goal    Linear(1 -> d)(g) + a learned type vector, g = the trajectory's
//           return standardised with the training set's statistics (the
//           return-to-go at step 0); g = 0 for GCPC-NR
//   slots   S learnable tokens (S = num_slots, 4)
//   obs     Linear(obs_dim -> d)(x_t) + sinusoidal position t (t from 0)
// A pre-LN TransformerEncoder (vte/nn/transformer.h, shared with VTE)
// runs over them with a key-padding mask: padded steps and, in training, the
// hidden (masked-out) observation steps get no attention weight, so the
// encoder sees only the visible steps.
//
// The embedding: each slot's encoder output goes through one shared
// Linear(d -> slot_dim) bottleneck; the S bottlenecked slots, concatenated
// slot by slot, are the trajectory embedding (embedding_dim = S x slot_dim,
// a point embedding: its log-variance is reported as 0). Downstream the
// heads and the conditional policy consume it z-scored with the training
// set's per-dimension statistics (manifest.embedding_stats), as for VTE.
//
// The decoder reconstructs observations from the bottlenecked slots only:
// Linear(slot_dim -> d) per slot plus a learned slot position, followed by T
// query tokens (a learned mask token + sinusoidal position t), through a
// `decoder_layers`-deep TransformerEncoder, then Linear(d -> obs_dim) at the
// query positions. It never sees an observation, so everything it
// reconstructs has passed the bottleneck. The loss is the MSE over the hidden
// valid steps (masked autoencoding).
//
// Submodule names are checkpoint keys: "obs_embed", "goal_embed",
// "goal_type", "slots", "encoder", "bottleneck", "slot_unproject",
// "decoder_slot_pos", "mask_token", "decoder", "reconstruct"; buffers
// "return_mean", "return_std" (the goal standardisation, set by training).
//
// Not thread-safe in training mode; in eval mode under InferenceMode the
// const-like methods may run concurrently.
#ifndef VTE_MODELS_GCPC_H_
#define VTE_MODELS_GCPC_H_

#include <torch/torch.h>

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/nn/transformer.h"
#include "vte/v1/gcpc_config.pb.h"

namespace vte {

struct GcpcDims {
  int64_t obs_dim = 0;
  int64_t act_dim = 0;  // the conditional policy's action width
};

// Every model and training field, checked; the error names the field
// ("GcpcConfig.slot_dim must be positive").
absl::Status ValidateGcpcConfig(const vte::v1::GcpcConfig& config);

// num_slots x slot_dim.
int64_t GcpcEmbeddingDim(const vte::v1::GcpcConfig& config);

struct GcpcLossTerms {
  torch::Tensor loss;    // mean squared error over hidden valid steps
  torch::Tensor hidden;  // number of hidden valid steps (scalar)
};

class GcpcImpl : public torch::nn::Module {
 public:
  // `config` must pass ValidateGcpcConfig (checked with TORCH_CHECK).
  GcpcImpl(const vte::v1::GcpcConfig& config, const GcpcDims& dims);

  // The standardisation of the goal input (mean, std > 0 of the training
  // returns); stored as buffers, so it is saved with the weights.
  void SetReturnStats(double mean, double std);
  double return_mean() const;
  double return_std() const;

  // The goal input [B, 1] for raw returns [B]: standardised with use_return,
  // else zero.
  torch::Tensor GoalInput(const torch::Tensor& returns) const;

  // Bottlenecked slots [B, S, slot_dim]. obs [B, T, obs_dim]; visible
  // [B, T] bool, true where the encoder may look (valid and not hidden;
  // padding may hold anything finite); returns [B] raw (ignored for
  // GCPC-NR). Every row needs a visible step.
  torch::Tensor EncodeSlots(const torch::Tensor& obs,
                            const torch::Tensor& visible,
                            const torch::Tensor& returns);
  // The trajectory embedding [B, embedding_dim]: every valid step visible.
  torch::Tensor Embed(const torch::Tensor& obs, const torch::Tensor& mask,
                      const torch::Tensor& returns);
  // Reconstructed observations [B, T, obs_dim] from slots [B, S, slot_dim]
  // for the steps of mask [B, T] (outputs at padding are meaningless).
  torch::Tensor Decode(const torch::Tensor& slots, const torch::Tensor& mask);

  // The reconstruction objective: the encoder sees `visible`, the MSE is
  // over mask & !visible (0 with no hidden step).
  GcpcLossTerms Loss(const torch::Tensor& obs, const torch::Tensor& mask,
                     const torch::Tensor& visible,
                     const torch::Tensor& returns);

  // Hides floor(mask_ratio x length) of each row's valid steps, uniformly
  // at random from `gen` (nullopt = default generator), keeping at least one
  // visible: returns `visible` [B, T] bool.
  static torch::Tensor SampleVisible(
      const torch::Tensor& mask, double mask_ratio,
      c10::optional<at::Generator> gen = c10::nullopt);

  const vte::v1::GcpcConfig& config() const { return config_; }
  const GcpcDims& dims() const { return dims_; }
  int64_t embedding_dim() const { return GcpcEmbeddingDim(config_); }

 private:
  vte::v1::GcpcConfig config_;
  GcpcDims dims_;
  torch::nn::Linear obs_embed_{nullptr};
  torch::nn::Linear goal_embed_{nullptr};
  torch::Tensor goal_type_;
  torch::Tensor slots_;
  TransformerEncoder encoder_{nullptr};
  torch::nn::Linear bottleneck_{nullptr};
  torch::nn::Linear slot_unproject_{nullptr};
  torch::Tensor decoder_slot_pos_;
  torch::Tensor mask_token_;
  TransformerEncoder decoder_{nullptr};
  torch::nn::Linear reconstruct_{nullptr};
  torch::Tensor return_mean_;
  torch::Tensor return_std_;
};
TORCH_MODULE(Gcpc);

// Saves the parameters and buffers atomically.
absl::Status SaveGcpc(Gcpc& model, const std::string& path);
// Builds a model for `config`/`dims` and loads `path` into it (eval mode).
// Errors name the path; a file from a different architecture is refused.
absl::StatusOr<Gcpc> LoadGcpc(const std::string& path,
                              const vte::v1::GcpcConfig& config,
                              const GcpcDims& dims);

}  // namespace vte

#endif  // VTE_MODELS_GCPC_H_
