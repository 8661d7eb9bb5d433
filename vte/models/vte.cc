#include "vte/models/vte.h"

#include <algorithm>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "vte/nn/mlp.h"
#include "vte/nn/module_archive.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

using vte::v1::VteConfig;

Activation BlockActivation(const VteConfig& c) {
  return c.activation() == VteConfig::RELU ? Activation::kReLU
                                           : Activation::kGELU;
}

}  // namespace

absl::Status ValidateVteConfig(const VteConfig& c) {
  auto bad = [](const char* field, const char* why) {
    return absl::InvalidArgumentError(
        absl::StrCat("VteConfig.", field, " ", why));
  };
  if (c.input() != VteConfig::SKILL_LOGITS &&
      c.input() != VteConfig::OBS_ACTION_MLP) {
    return bad("input", "must be SKILL_LOGITS or OBS_ACTION_MLP");
  }
  if (c.feature_width() <= 0) return bad("feature_width", "must be positive");
  if (c.model_width() <= 0) return bad("model_width", "must be positive");
  if (c.layers() <= 0) return bad("layers", "must be positive");
  if (c.heads() <= 0 || c.model_width() % c.heads() != 0) {
    return bad("heads", "must be positive and divide model_width");
  }
  if (c.ffn_width() <= 0) return bad("ffn_width", "must be positive");
  if (!(c.dropout() >= 0 && c.dropout() < 1))
    return bad("dropout", "must be in [0, 1)");
  if (c.embedding_dim() <= 0) return bad("embedding_dim", "must be positive");
  if (c.decoder_hidden() <= 0) return bad("decoder_hidden", "must be positive");
  if (c.decoder_layers() <= 0) return bad("decoder_layers", "must be positive");
  if (!(c.bc_alpha() > 0)) return bad("bc_alpha", "must be positive");
  if (!(c.kld_alpha() >= 0)) return bad("kld_alpha", "must be >= 0");
  if (!(c.kl_shared_steps() >= 0))
    return bad("kl_shared_steps", "must be >= 0");
  if (!(c.lr() > 0)) return bad("lr", "must be positive");
  if (c.batch_trajectories() <= 0)
    return bad("batch_trajectories", "must be positive");
  if (c.transitions_per_trajectory() <= 0) {
    return bad("transitions_per_trajectory", "must be positive");
  }
  if (c.epochs() <= 0) return bad("epochs", "must be positive");
  if (!(c.stop_mu_change() >= 0)) return bad("stop_mu_change", "must be >= 0");
  if (c.patience() <= 0) return bad("patience", "must be positive");
  if (c.keep_checkpoints() < 0) return bad("keep_checkpoints", "must be >= 0");
  return absl::OkStatus();
}

int64_t VteFeatureDim(const VteConfig& config, const VteDims& dims) {
  return config.input() == VteConfig::SKILL_LOGITS
             ? dims.num_skills + 2
             : dims.obs_dim + dims.act_dim;
}

torch::Tensor SkillLogitFeatures(const torch::Tensor& skill_logits,
                                 const torch::Tensor& boundary_logits) {
  return torch::cat({skill_logits, boundary_logits}, -1);
}

torch::Tensor ObsActionFeatures(const TrajectoryBatch& batch) {
  auto f = torch::cat({batch.obs, batch.act}, -1);
  return f * batch.mask.unsqueeze(-1).to(f.scalar_type());
}

torch::Tensor SkillPoolingEmbedding(const torch::Tensor& skill_logits,
                                    const torch::Tensor& mask) {
  return MaskedMean(skill_logits, mask);
}

VteImpl::VteImpl(const VteConfig& config, const VteDims& dims)
    : config_(config), dims_(dims), feature_dim_(VteFeatureDim(config, dims)) {
  const absl::Status valid = ValidateVteConfig(config);
  TORCH_CHECK(valid.ok(), std::string(valid.message()));
  const int64_t fw = config.feature_width(), width = config.model_width();
  // input adapter: 2 fw per step
  if (config.input() == VteConfig::SKILL_LOGITS) {
    TORCH_CHECK(dims.num_skills > 0, "SKILL_LOGITS input needs num_skills > 0");
    skill_mlp_ = register_module(
        "skill_mlp", MakeMlp(dims.num_skills, {fw}, fw, Activation::kELU));
    boundary_mlp_ =
        register_module("boundary_mlp", MakeMlp(2, {fw}, fw, Activation::kELU));
  } else {
    TORCH_CHECK(dims.obs_dim > 0 && dims.act_dim > 0,
                "OBS_ACTION_MLP input needs obs/act dims");
    obs_action_mlp_ = register_module(
        "obs_action_mlp", MakeMlp(dims.obs_dim + dims.act_dim, {fw, 2 * fw},
                                  2 * fw, Activation::kELU));
  }
  if (2 * fw != width)
    input_proj_ =
        register_module("input_proj", torch::nn::Linear(2 * fw, width));
  encoder_ = register_module(
      "encoder", TransformerEncoder(width, config.layers(), config.heads(),
                                    config.ffn_width(), config.dropout(),
                                    BlockActivation(config)));
  // Gaussian posterior heads (no activation: the reference's ELU would bound
  // mu and logvar from below)
  mu_head_ = register_module("mu_head",
                             torch::nn::Linear(width, config.embedding_dim()));
  logvar_head_ = register_module(
      "logvar_head", torch::nn::Linear(width, config.embedding_dim()));
  decoder_ = register_module(
      "decoder", SquashedGaussianActor(
                     dims.obs_dim + config.embedding_dim(), dims.act_dim,
                     Hidden(config.decoder_layers(), config.decoder_hidden())));
}

VtePosterior VteImpl::forward(const torch::Tensor& features,
                              const torch::Tensor& mask) {
  VtePosterior q = Encode(features, mask);
  q.z = q.mu + torch::exp(0.5 * q.logvar) * torch::randn_like(q.mu);
  return q;
}

VtePosterior VteImpl::Encode(const torch::Tensor& features,
                             const torch::Tensor& mask) {
  TORCH_CHECK(features.dim() == 3 && features.size(2) == feature_dim_,
              "expected features [B, T, ", feature_dim_, "], got ",
              features.sizes());
  const auto valid = mask.to(torch::kBool);
  // e^{z,m}_t (or the VTE-MLP features), projected to the model width
  torch::Tensor h;
  if (config_.input() == VteConfig::SKILL_LOGITS) {
    auto parts = features.split_with_sizes({dims_.num_skills, 2}, -1);
    h = torch::cat(
        {skill_mlp_->forward(parts[0]), boundary_mlp_->forward(parts[1])}, -1);
  } else {
    h = obs_action_mlp_->forward(features);
  }
  if (!input_proj_.is_empty()) h = input_proj_->forward(h);
  h = h + SinusoidalPositionalEncoding(h.size(1), h.size(2))
              .to(h.options())
              .unsqueeze(0);
  // transformer over the sequence, then the mean over valid steps only
  auto pooled = MaskedMean(encoder_->forward(h, valid), valid);
  VtePosterior q;
  q.mu = mu_head_->forward(pooled);
  q.logvar = logvar_head_->forward(pooled);
  q.z = q.mu;
  return q;
}

torch::Tensor VteImpl::DecoderLogProb(const torch::Tensor& obs,
                                      const torch::Tensor& e,
                                      const torch::Tensor& act) {
  return decoder_->LogProb(torch::cat({obs, e}, -1), act).squeeze(-1);
}

torch::Tensor VteImpl::Act(const torch::Tensor& obs, const torch::Tensor& e,
                           bool deterministic,
                           c10::optional<at::Generator> gen) {
  auto x = torch::cat({obs, e}, -1);
  return deterministic ? decoder_->DeterministicInference(x)
                       : decoder_->forward(x, gen).action;
}

torch::Tensor VteImpl::KlToStandardNormal(const torch::Tensor& mu,
                                          const torch::Tensor& logvar) {
  return 0.5 * (mu.pow(2) + logvar.exp() - 1.0 - logvar).sum(-1);
}

VteLossTerms VteImpl::Loss(const torch::Tensor& features,
                           const torch::Tensor& mask,
                           const torch::Tensor& obs_samples,
                           const torch::Tensor& act_samples, bool sample,
                           int64_t noise_begin, int64_t noise_rows) {
  const int64_t b = obs_samples.size(0), k = obs_samples.size(1);
  const VtePosterior q = Encode(features, mask);
  // ALGO: each transition draws e from its own trajectory's posterior
  auto mu = q.mu.unsqueeze(1).expand({b, k, embedding_dim()});
  torch::Tensor e = mu;
  if (sample) {
    const int64_t rows = noise_rows > 0 ? noise_rows : b;
    const torch::Tensor noise =
        torch::randn({rows, k, embedding_dim()}, mu.options())
            .narrow(0, noise_begin, b);
    e = mu + torch::exp(0.5 * q.logvar).unsqueeze(1) * noise;
  }
  // ALGO: reconstruction of log p(tau | e) is behaviour cloning
  VteLossTerms t;
  t.bc = -DecoderLogProb(obs_samples, e, act_samples).mean();
  t.kl = KlToStandardNormal(q.mu, q.logvar).mean();
  const double kl_weight =
      config_.kld_alpha() / std::max(1.0, config_.kl_shared_steps());
  t.loss = config_.bc_alpha() * t.bc + kl_weight * t.kl;
  return t;
}

absl::Status SaveVte(Vte& model, const std::string& path) {
  return SaveModuleAtomically(*model, "VTE", path);
}

absl::StatusOr<Vte> LoadVte(const std::string& path, const VteConfig& config,
                            const VteDims& dims) {
  if (auto s = ValidateVteConfig(config); !s.ok()) return s;
  Vte model(config, dims);
  VTE_RETURN_IF_ERROR(LoadModuleChecked(*model, "VTE", path));
  return model;
}

}  // namespace vte
