#include "vte/models/gcpc.h"

#include <algorithm>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "vte/nn/module_archive.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

using vte::v1::GcpcConfig;

// [1 + S + T]: goal and slots are always valid, then the steps' flags.
torch::Tensor TokenMask(const torch::Tensor& steps, int64_t num_slots) {
  auto head = torch::ones({steps.size(0), 1 + num_slots},
                          steps.options().dtype(torch::kBool));
  return torch::cat({head, steps.to(torch::kBool)}, 1);
}

torch::Tensor Positions(int64_t steps, int64_t width,
                        const torch::TensorOptions& options) {
  return SinusoidalPositionalEncoding(steps, width).to(options).unsqueeze(0);
}

}  // namespace

absl::Status ValidateGcpcConfig(const GcpcConfig& c) {
  auto bad = [](const char* field, const char* why) {
    return absl::InvalidArgumentError(
        absl::StrCat("GcpcConfig.", field, " ", why));
  };
  if (c.model_width() <= 0) return bad("model_width", "must be positive");
  if (c.layers() <= 0) return bad("layers", "must be positive");
  if (c.heads() <= 0 || c.model_width() % c.heads() != 0)
    return bad("heads", "must be positive and divide model_width");
  if (c.ffn_width() <= 0) return bad("ffn_width", "must be positive");
  if (!(c.dropout() >= 0 && c.dropout() < 1))
    return bad("dropout", "must be in [0, 1)");
  if (c.decoder_layers() <= 0) return bad("decoder_layers", "must be positive");
  if (c.num_slots() <= 0) return bad("num_slots", "must be positive");
  if (c.slot_dim() <= 0) return bad("slot_dim", "must be positive");
  if (!(c.mask_ratio() > 0 && c.mask_ratio() < 1))
    return bad("mask_ratio", "must be in (0, 1)");
  if (!(c.lr() > 0)) return bad("lr", "must be positive");
  if (!(c.grad_clip() >= 0)) return bad("grad_clip", "must be >= 0");
  if (c.batch_trajectories() <= 0)
    return bad("batch_trajectories", "must be positive");
  if (c.epochs() <= 0) return bad("epochs", "must be positive");
  if (!(c.min_improvement() >= 0))
    return bad("min_improvement", "must be >= 0");
  if (c.patience() <= 0) return bad("patience", "must be positive");
  if (c.keep_checkpoints() < 0) return bad("keep_checkpoints", "must be >= 0");
  if (c.policy_hidden() <= 0) return bad("policy_hidden", "must be positive");
  if (c.policy_layers() <= 0) return bad("policy_layers", "must be positive");
  if (!(c.policy_lr() > 0)) return bad("policy_lr", "must be positive");
  if (c.policy_steps() <= 0) return bad("policy_steps", "must be positive");
  if (c.policy_batch() <= 0) return bad("policy_batch", "must be positive");
  return absl::OkStatus();
}

int64_t GcpcEmbeddingDim(const GcpcConfig& c) {
  return static_cast<int64_t>(c.num_slots()) * c.slot_dim();
}

GcpcImpl::GcpcImpl(const GcpcConfig& config, const GcpcDims& dims)
    : config_(config), dims_(dims) {
  const absl::Status valid = ValidateGcpcConfig(config);
  TORCH_CHECK(valid.ok(), std::string(valid.message()));
  TORCH_CHECK(dims.obs_dim > 0, "GCPC needs obs_dim > 0");
  const int64_t d = config.model_width(), s = config.num_slots();
  obs_embed_ = register_module("obs_embed", torch::nn::Linear(dims.obs_dim, d));
  goal_embed_ = register_module("goal_embed", torch::nn::Linear(1, d));
  goal_type_ = register_parameter("goal_type", 0.02 * torch::randn({d}));
  slots_ = register_parameter("slots", 0.02 * torch::randn({s, d}));
  encoder_ = register_module(
      "encoder",
      TransformerEncoder(d, config.layers(), config.heads(), config.ffn_width(),
                         config.dropout(), Activation::kGELU));
  bottleneck_ =
      register_module("bottleneck", torch::nn::Linear(d, config.slot_dim()));
  slot_unproject_ = register_module("slot_unproject",
                                    torch::nn::Linear(config.slot_dim(), d));
  decoder_slot_pos_ =
      register_parameter("decoder_slot_pos", 0.02 * torch::randn({s, d}));
  mask_token_ = register_parameter("mask_token", 0.02 * torch::randn({d}));
  decoder_ = register_module(
      "decoder", TransformerEncoder(d, config.decoder_layers(), config.heads(),
                                    config.ffn_width(), config.dropout(),
                                    Activation::kGELU));
  reconstruct_ =
      register_module("reconstruct", torch::nn::Linear(d, dims.obs_dim));
  return_mean_ = register_buffer("return_mean", torch::zeros({1}));
  return_std_ = register_buffer("return_std", torch::ones({1}));
}

void GcpcImpl::SetReturnStats(double mean, double std) {
  TORCH_CHECK(std > 0, "return std must be positive");
  torch::NoGradGuard no_grad;
  return_mean_.fill_(mean);
  return_std_.fill_(std);
}

double GcpcImpl::return_mean() const { return return_mean_.item<double>(); }
double GcpcImpl::return_std() const { return return_std_.item<double>(); }

torch::Tensor GcpcImpl::GoalInput(const torch::Tensor& returns) const {
  const auto r = returns.to(torch::kFloat32).reshape({-1, 1});
  // ALGO: GCPC-NR removes the return: the goal token's input is zero
  if (!config_.use_return()) return torch::zeros_like(r);
  return (r - return_mean_) / return_std_;
}

torch::Tensor GcpcImpl::EncodeSlots(const torch::Tensor& obs,
                                    const torch::Tensor& visible,
                                    const torch::Tensor& returns) {
  TORCH_CHECK(obs.dim() == 3 && obs.size(2) == dims_.obs_dim,
              "expected obs [B, T, ", dims_.obs_dim, "], got ", obs.sizes());
  TORCH_CHECK(visible.dim() == 2 && visible.size(0) == obs.size(0) &&
                  visible.size(1) == obs.size(1),
              "visible must be [B, T], got ", visible.sizes());
  TORCH_CHECK(returns.numel() == obs.size(0), "one return per trajectory");
  const int64_t b = obs.size(0), t = obs.size(1), d = config_.model_width(),
                s = config_.num_slots();
  // padded or hidden observations are zeroed before the embedding as well,
  // so that non-finite junk cannot reach the sums the mask leaves
  const auto vis = visible.to(torch::kBool);
  const auto x = obs.masked_fill(vis.unsqueeze(-1).logical_not(), 0.0);
  auto obs_tokens = obs_embed_->forward(x) + Positions(t, d, x.options());
  auto goal = (goal_embed_->forward(GoalInput(returns)) + goal_type_)
                  .unsqueeze(1);                       // [B, 1, d]
  auto slots = slots_.unsqueeze(0).expand({b, s, d});  // [B, S, d]
  auto h = encoder_->forward(torch::cat({goal, slots, obs_tokens}, 1),
                             TokenMask(vis, s));
  using torch::indexing::Slice;
  return bottleneck_->forward(h.index({Slice(), Slice(1, 1 + s)}));
}

torch::Tensor GcpcImpl::Embed(const torch::Tensor& obs,
                              const torch::Tensor& mask,
                              const torch::Tensor& returns) {
  // ALGO: the embedding is the concatenation of the bottlenecked slots
  return EncodeSlots(obs, mask, returns).reshape({obs.size(0), -1});
}

torch::Tensor GcpcImpl::Decode(const torch::Tensor& slots,
                               const torch::Tensor& mask) {
  const int64_t b = slots.size(0), s = config_.num_slots(), t = mask.size(1),
                d = config_.model_width();
  TORCH_CHECK(slots.dim() == 3 && slots.size(1) == s &&
                  slots.size(2) == config_.slot_dim(),
              "expected slots [B, ", s, ", ", config_.slot_dim(), "], got ",
              slots.sizes());
  auto slot_tokens = slot_unproject_->forward(slots) + decoder_slot_pos_;
  auto queries = mask_token_.view({1, 1, d}).expand({b, t, d}) +
                 Positions(t, d, slots.options());
  // the decoder has no goal token: [S + T], slots always valid
  auto token_mask =
      torch::cat({torch::ones({b, s}, mask.options().dtype(torch::kBool)),
                  mask.to(torch::kBool)},
                 1);
  auto h = decoder_->forward(torch::cat({slot_tokens, queries}, 1), token_mask);
  using torch::indexing::Slice;
  return reconstruct_->forward(
      h.index({Slice(), Slice(s, torch::indexing::None)}));
}

GcpcLossTerms GcpcImpl::Loss(const torch::Tensor& obs,
                             const torch::Tensor& mask,
                             const torch::Tensor& visible,
                             const torch::Tensor& returns) {
  const auto valid = mask.to(torch::kBool);
  const auto target = valid.logical_and(visible.to(torch::kBool).logical_not());
  auto recon = Decode(EncodeSlots(obs, visible, returns), valid);
  // ALGO: MSE over the hidden steps only (masked autoencoding)
  const auto w = target.to(obs.scalar_type()).unsqueeze(-1);
  const auto x = obs.masked_fill(target.unsqueeze(-1).logical_not(), 0.0);
  GcpcLossTerms out;
  out.hidden = target.sum();
  const auto count = (out.hidden * dims_.obs_dim).clamp_min(1);
  out.loss = ((recon - x).pow(2) * w).sum() / count;
  return out;
}

torch::Tensor GcpcImpl::SampleVisible(const torch::Tensor& mask,
                                      double mask_ratio,
                                      c10::optional<at::Generator> gen) {
  const auto valid = mask.to(torch::kBool);
  // valid steps get uniform scores in [0, 1), padding 2: ranking the scores
  // ranks each row's valid steps first, in random order
  auto scores = torch::rand(valid.sizes(), gen, torch::kFloat32)
                    .masked_fill(valid.logical_not(), 2.0);
  auto rank = scores.argsort(int64_t{1}, false).argsort(int64_t{1}, false);
  auto len = valid.sum(1);
  auto hide =
      torch::floor(len.to(torch::kFloat64) * mask_ratio).to(torch::kInt64);
  hide = torch::minimum(hide, (len - 1).clamp_min(0));
  return valid.logical_and(rank >= hide.unsqueeze(1));
}

absl::Status SaveGcpc(Gcpc& model, const std::string& path) {
  return SaveModuleAtomically(*model, "GCPC", path);
}

absl::StatusOr<Gcpc> LoadGcpc(const std::string& path, const GcpcConfig& config,
                              const GcpcDims& dims) {
  if (auto s = ValidateGcpcConfig(config); !s.ok()) return s;
  Gcpc model(config, dims);
  VTE_RETURN_IF_ERROR(LoadModuleChecked(*model, "GCPC", path));
  return model;
}

}  // namespace vte
