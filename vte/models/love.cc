#include "vte/models/love.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "vte/nn/fused_gru.h"
#include "vte/nn/linear_recurrence.h"
#include "vte/nn/module_archive.h"
#include "vte/util/spare_cores.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

namespace F = torch::nn::functional;
using torch::indexing::Slice;

// logit of probability 0.999: a "near certain" read or copy
const double kNearCertain = std::log(0.999 / 0.001);
constexpr double kBatchNormMomentum = 0.1;
constexpr double kBatchNormEps = 1e-5;
constexpr double kCommitmentCost = 1.0;  // reference value
constexpr double kStdFloor = 1e-4;
constexpr double kGumbelMargin = 1e-4;

// x shifted one step later along dim 1 with zeros first: out[:, t] = x[:, t-1].
torch::Tensor ShiftRight(const torch::Tensor& x) {
  const int64_t steps = x.size(1);
  return F::pad(x, F::PadFuncOptions({0, 0, 1, 0})).narrow(1, 0, steps);
}

// log density of a relaxed two-way (concrete) sample `log_sample` (normalised
// log probabilities) under logits `log_alpha` at `temp`, up to a constant
// that cancels in a prior/posterior difference.
torch::Tensor ConcreteLogDensity(const torch::Tensor& log_alpha,
                                 const torch::Tensor& log_sample, double temp) {
  auto e = log_alpha - temp * log_sample;
  return e.sum(-1) - 2.0 * torch::logsumexp(e, -1);
}

// The rows noise is drawn for: every row of the global batch (lengths),
// of which the batch holds `count` from `begin`.
struct NoiseRows {
  const std::vector<int64_t>& lengths;
  int64_t begin;
  int64_t count;
};

// Noise of shape [count, T, inner...] drawn row by row over each row's valid
// steps only (padding gets `fill`), so its values do not depend on padding;
// the rows outside the batch are drawn too (and dropped), so a shard sees
// the global batch's noise.
torch::Tensor RowNoise(const NoiseRows& rows, int64_t steps,
                       std::vector<int64_t> inner, bool normal, double fill,
                       at::Generator& gen) {
  std::vector<int64_t> shape = {rows.count, steps};
  shape.insert(shape.end(), inner.begin(), inner.end());
  auto out = torch::full(shape, fill);
  for (size_t b = 0; b < rows.lengths.size(); ++b) {
    const int64_t len = rows.lengths[b];
    if (len <= 0) continue;
    std::vector<int64_t> row = {len};
    row.insert(row.end(), inner.begin(), inner.end());
    auto draw = torch::empty(row);
    if (normal) {
      draw.normal_(0.0, 1.0, gen);
    } else {
      draw.uniform_(kGumbelMargin, 1.0 - kGumbelMargin, gen);
    }
    const int64_t mine = static_cast<int64_t>(b) - rows.begin;
    if (mine >= 0 && mine < rows.count) out[mine].narrow(0, 0, len).copy_(draw);
  }
  return out;
}

std::vector<int64_t> Lengths(const TrajectoryBatch& b) {
  auto l = b.lengths.to(torch::kInt64).contiguous();
  return std::vector<int64_t>(l.data_ptr<int64_t>(),
                              l.data_ptr<int64_t>() + l.numel());
}

// The valid steps the batch statistics and means divide by: the batch's
// (`maskf` [B, T]), or for a shard its global batch's.
double CountedSteps(const torch::Tensor& maskf, const LoveShard* shard) {
  if (shard == nullptr) return maskf.sum().item<double>();
  double n = 0;
  for (int64_t len : shard->global_lengths) n += static_cast<double>(len);
  return n;
}

// [B, T] int64 time indices that reverse each row within its length
// (t -> len - 1 - t on valid steps) and leave padding in place.
torch::Tensor ReverseWithinLength(const std::vector<int64_t>& lengths,
                                  int64_t steps) {
  auto index = torch::arange(steps, torch::kInt64)
                   .repeat({static_cast<int64_t>(lengths.size()), 1});
  auto acc = index.accessor<int64_t, 2>();
  for (size_t b = 0; b < lengths.size(); ++b) {
    for (int64_t t = 0; t < std::min(lengths[b], steps); ++t) {
      acc[b][t] = lengths[b] - 1 - t;
    }
  }
  return index;
}

// [B, T, 1] bool: the first and the last valid step of each row.
torch::Tensor ForcedReadSteps(const std::vector<int64_t>& lengths,
                              int64_t steps) {
  auto forced =
      torch::zeros({static_cast<int64_t>(lengths.size()), steps}, torch::kBool);
  auto acc = forced.accessor<bool, 2>();
  for (size_t b = 0; b < lengths.size(); ++b) {
    if (lengths[b] <= 0) continue;
    acc[b][0] = true;
    acc[b][lengths[b] - 1] = true;
  }
  return forced.unsqueeze(-1);
}

}  // namespace

// Everything Run computes; the loss terms only when asked.
struct LoveImpl::Pass {
  LoveForward out;
  torch::Tensor total;
  LoveLoss terms;
};

absl::Status ValidateLoveConfig(const vte::v1::LoveConfig& c) {
  auto bad = [](const char* field, const char* why) {
    return absl::InvalidArgumentError(
        absl::StrCat("LoveConfig.", field, " ", why));
  };
  auto finite_nonneg = [](double v) { return std::isfinite(v) && v >= 0; };
  if (c.hidden() <= 0) return bad("hidden", "must be positive");
  if (c.num_skills() < 2) return bad("num_skills", "must be at least 2");
  if (c.state_size() <= 0) return bad("state_size", "must be positive");
  if (c.boundary_conv_layers() < 0)
    return bad("boundary_conv_layers", "must be >= 0");
  if (c.boundary_kernel() <= 0)
    return bad("boundary_kernel", "must be positive");
  if (c.max_segments() < 0)
    return bad("max_segments", "must be >= 0 (0: no limit)");
  if (c.max_segment_length() < 0)
    return bad("max_segment_length", "must be >= 0 (0: no limit)");
  if (c.min_segment_length() < 0)
    return bad("min_segment_length", "must be >= 0");
  if (!finite_nonneg(c.kl_z_weight()))
    return bad("kl_z_weight", "must be finite and >= 0");
  if (!finite_nonneg(c.kl_s_weight()))
    return bad("kl_s_weight", "must be finite and >= 0");
  if (!finite_nonneg(c.kl_m_weight()))
    return bad("kl_m_weight", "must be finite and >= 0");
  if (!finite_nonneg(c.vq_weight()))
    return bad("vq_weight", "must be finite and >= 0");
  if (!finite_nonneg(c.infocost_init()))
    return bad("infocost_init", "must be finite and >= 0");
  if (!finite_nonneg(c.infocost_lr()))
    return bad("infocost_lr", "must be finite and >= 0");
  if (!finite_nonneg(c.infocost_max()))
    return bad("infocost_max", "must be finite and >= 0");
  if (c.infocost_init() > c.infocost_max())
    return bad("infocost_init", "must be <= infocost_max");
  if (!finite_nonneg(c.elbo_budget()))
    return bad("elbo_budget", "must be finite and >= 0");
  if (!(c.temperature_start() > 0) || !std::isfinite(c.temperature_start())) {
    return bad("temperature_start", "must be positive");
  }
  if (!(c.temperature_end() > 0) || !std::isfinite(c.temperature_end())) {
    return bad("temperature_end", "must be positive");
  }
  if (c.temperature_anneal_steps() < 0)
    return bad("temperature_anneal_steps", "must be >= 0");
  if (!(c.skill_temperature() > 0) || !std::isfinite(c.skill_temperature())) {
    return bad("skill_temperature", "must be positive");
  }
  if (!(c.lr() > 0) || !std::isfinite(c.lr()))
    return bad("lr", "must be positive");
  if (!finite_nonneg(c.grad_clip()))
    return bad("grad_clip", "must be finite and >= 0 (0: off)");
  if (c.batch_size() <= 0) return bad("batch_size", "must be positive");
  if (c.epochs() <= 0) return bad("epochs", "must be positive");
  if (c.eval_every() < 0)
    return bad("eval_every", "must be >= 0 (0: once per epoch)");
  if (!finite_nonneg(c.stop_clustering_error())) {
    return bad("stop_clustering_error", "must be finite and >= 0");
  }
  if (c.log_every() < 0)
    return bad("log_every", "must be >= 0 (0: once per epoch)");
  if (c.checkpoint_every() < 0)
    return bad("checkpoint_every", "must be >= 0 (0: once per epoch)");
  if (!(c.heldout_fraction() >= 0 && c.heldout_fraction() < 1)) {
    return bad("heldout_fraction", "must be in [0, 1)");
  }
  return absl::OkStatus();
}

LoveImpl::LoveImpl(int64_t obs_dim, int64_t act_dim,
                   const vte::v1::LoveConfig& config)
    : obs_dim_(obs_dim), act_dim_(act_dim), config_(config) {
  const int64_t h = config.hidden(), skills = config.num_skills(),
                s = config.state_size();
  const int64_t k = config.boundary_kernel();

  // encoders and the (a, x) combination
  obs_encoder_ = register_module("obs_encoder", torch::nn::Linear(obs_dim, h));
  action_encoder_ =
      register_module("action_encoder", torch::nn::Linear(act_dim, h));
  combine_ = register_module("combine", torch::nn::Linear(2 * h, h));

  // boundary posterior: causal convs (bias-free, BatchNorm, ELU), then logits
  for (int i = 0; i < config.boundary_conv_layers(); ++i) {
    const std::string name = absl::StrCat("boundary_conv", i);
    boundary_convs_.push_back(register_module(
        name,
        torch::nn::Conv1d(torch::nn::Conv1dOptions(h, h, k).bias(false))));
    bn_weight_.push_back(register_parameter(
        absl::StrCat("boundary_norm", i, "_weight"), torch::ones({h})));
    bn_bias_.push_back(register_parameter(
        absl::StrCat("boundary_norm", i, "_bias"), torch::zeros({h})));
    bn_mean_.push_back(register_buffer(
        absl::StrCat("boundary_norm", i, "_running_mean"), torch::zeros({h})));
    bn_var_.push_back(register_buffer(
        absl::StrCat("boundary_norm", i, "_running_var"), torch::ones({h})));
  }
  boundary_out_ = register_module(
      "boundary_out", torch::nn::Conv1d(torch::nn::Conv1dOptions(h, 2, 3)));

  // skill posterior: fused bidirectional GRU, MLP, codebook
  skill_gru_ = register_module(
      "skill_gru",
      torch::nn::GRU(
          torch::nn::GRUOptions(h, h).batch_first(true).bidirectional(true)));
  skill_feat_ = register_module(
      "skill_feat",
      torch::nn::Sequential(torch::nn::Linear(2 * h, 128), torch::nn::ReLU(),
                            torch::nn::Linear(128, h)));
  codebook_ = register_parameter(
      "codebook",
      torch::empty({skills, h}).uniform_(-1.0 / skills, 1.0 / skills));
  skill_prior_ = register_module("skill_prior", torch::nn::Linear(h, skills));

  // abstract state projection, state abstraction, decoder, boundary prior
  abstract_feat_ = register_module("abstract_feat", torch::nn::Linear(h, h));
  state_mean_ = register_module("state_mean", torch::nn::Linear(2 * h, s));
  state_std_ = register_module("state_std", torch::nn::Linear(2 * h, s));
  prior_state_mean_ = register_parameter("prior_state_mean", torch::zeros({s}));
  prior_state_std_ = register_parameter("prior_state_std", torch::zeros({s}));
  state_feat_ = register_module("state_feat", torch::nn::Linear(s, h));
  action_decoder_ = register_module(
      "action_decoder",
      torch::nn::Sequential(torch::nn::Linear(h, h), torch::nn::ReLU(),
                            torch::nn::Linear(h, h), torch::nn::ReLU(),
                            torch::nn::Linear(h, h), torch::nn::ReLU(),
                            torch::nn::Linear(h, act_dim)));
  prior_boundary_ = register_module("prior_boundary", torch::nn::Linear(h, 2));
}

LoveImpl::Encoded LoveImpl::Encode(const TrajectoryBatch& b, bool batch_stats,
                                   const LoveShard* shard) {
  const int64_t steps = b.steps();
  const int64_t k = config_.boundary_kernel();
  auto maskf = b.mask.to(torch::kFloat);  // [B, T]
  Encoded e;

  // x_t, a_t and a_{t-1} (a zero encoding before the first step)
  e.enc_obs = F::elu(obs_encoder_(b.obs));
  auto enc_act = F::elu(action_encoder_(b.act));
  auto combined = combine_(torch::cat({enc_act, e.enc_obs}, -1));
  auto combined_prev =
      combine_(torch::cat({ShiftRight(enc_act), e.enc_obs}, -1));

  // boundary posterior over combine(a_{t-1}, x_t): causal, BatchNorm over valid
  // steps (a shard's statistics are the global batch's)
  auto boundary_branch = [&] {
    auto x = combined_prev.transpose(1, 2);  // [B, H, T]
    auto m = maskf.unsqueeze(1);             // [B, 1, T]
    const double valid = CountedSteps(maskf, shard);
    auto batch_sum = [&](const torch::Tensor& t) {
      auto local = t.sum(torch::IntArrayRef{0, 2});
      return shard != nullptr ? shard->sum(local) : local;
    };
    for (size_t i = 0; i < boundary_convs_.size(); ++i) {
      x = boundary_convs_[i](F::pad(x, F::PadFuncOptions({k - 1, 0})));
      torch::Tensor mean, var;
      if (batch_stats && valid > 0) {
        mean = batch_sum(x * m) / valid;
        var = batch_sum((x - mean.view({1, -1, 1})).pow(2) * m) / valid;
        torch::NoGradGuard no_grad;
        bn_mean_[i]
            .mul_(1 - kBatchNormMomentum)
            .add_(mean.detach() * kBatchNormMomentum);
        const double unbias = valid > 1 ? valid / (valid - 1) : 1.0;
        bn_var_[i]
            .mul_(1 - kBatchNormMomentum)
            .add_(var.detach() * (unbias * kBatchNormMomentum));
      } else {
        mean = bn_mean_[i];
        var = bn_var_[i];
      }
      x = (x - mean.view({1, -1, 1})) *
          torch::rsqrt(var.view({1, -1, 1}) + kBatchNormEps);
      x = F::elu(x * bn_weight_[i].view({1, -1, 1}) +
                 bn_bias_[i].view({1, -1, 1}));
    }
    x = boundary_out_(F::pad(x, F::PadFuncOptions({2, 0})));
    e.boundary_logits = x.transpose(1, 2);  // [B, T, 2]
  };

  auto skill_branch = [&] {
    // skill posterior: the bidirectional GRU over combine(a_t, x_t), each
    // direction one padded call; the backward one runs on every row reversed
    // within its length, so it starts at the row's own last valid step (the
    // result of a packed sequence, whose CPU backward in libtorch 1.13 is ~30x
    // slower).
    const torch::Tensor reverse = ReverseWithinLength(Lengths(b), steps);
    auto flip = [&](const torch::Tensor& x) {
      return x.gather(1, reverse.unsqueeze(-1).expand_as(x));
    };
    // without gradients (Extract, evaluation) the fused inference forward,
    // with them the fused autograd function (vte/nn/fused_gru.h)
    const std::vector<torch::Tensor> w = skill_gru_->all_weights();
    auto direction = [&](const torch::Tensor& x, size_t first) {
      const auto run = torch::GradMode::is_enabled() ? &GruForwardTraining
                                                     : &GruForwardInference;
      return run(x, w[first], w[first + 1], w[first + 2], w[first + 3]);
    };
    auto fwd = direction(combined, 0);
    auto bwd = flip(direction(flip(combined), 4));
    e.skill_embedding = skill_feat_->forward(
        torch::cat({ShiftRight(fwd), bwd}, -1));  // [B, T, H]
  };
  // without gradients or statistics to update (Extract, evaluation) the two
  // run side by side when the process has a core to spare
  // (vte/util/spare_cores.h)
  if (torch::GradMode::is_enabled() || batch_stats) {
    boundary_branch();
    skill_branch();
  } else {
    // (OpenMP's thread count is per thread: the helper takes the caller's)
    const int threads = at::get_num_threads();
    SpareCores::RunConcurrently(
        [&] {
          at::set_num_threads(threads);
          torch::NoGradGuard no_grad;
          boundary_branch();
        },
        skill_branch);
  }

  // skill logit = -squared distance to each code
  auto d = e.skill_embedding.pow(2).sum(-1, true) + codebook_.pow(2).sum(-1) -
           2.0 * torch::matmul(e.skill_embedding, codebook_.t());
  e.skill_logits = -d.clamp_min(0.0);
  return e;
}

LoveImpl::Pass LoveImpl::Run(const TrajectoryBatch& b,
                             double gumbel_temperature, double infocost_coef,
                             at::Generator& gen, bool with_loss_terms,
                             const LoveShard* shard) {
  const bool sample = is_training();
  const int64_t batch = b.batch(), steps = b.steps(), h = config_.hidden();
  const int64_t skills = config_.num_skills(), s = config_.state_size();
  const std::vector<int64_t> lengths = Lengths(b);
  if (shard != nullptr) {
    TORCH_CHECK(shard->begin >= 0 &&
                    shard->begin + batch <=
                        static_cast<int64_t>(shard->global_lengths.size()) &&
                    std::equal(lengths.begin(), lengths.end(),
                               shard->global_lengths.begin() + shard->begin),
                "LoveShard does not describe the batch's rows");
  }
  // the counts the terms are divided by: the global batch's for a shard
  auto maskf = b.mask.to(torch::kFloat);
  const double valid = std::max(1.0, CountedSteps(maskf, shard));
  const double rows = static_cast<double>(std::max<int64_t>(
      1, shard != nullptr ? static_cast<int64_t>(shard->global_lengths.size())
                          : batch));
  const NoiseRows noise_rows =
      shard != nullptr ? NoiseRows{shard->global_lengths, shard->begin, batch}
                       : NoiseRows{lengths, 0, batch};
  Encoded e = Encode(b, /*batch_stats=*/sample, shard);

  // ALGO: boundary sample, hard one-hot with straight-through gradients
  auto log_sample = e.boundary_logits;
  if (sample) {
    auto u = RowNoise(noise_rows, steps, {2}, /*normal=*/false, 0.5, gen);
    log_sample = log_sample - torch::log(-torch::log(u));
  }
  log_sample = log_sample / gumbel_temperature;
  log_sample = log_sample - torch::logsumexp(log_sample, -1, true);
  auto prob = log_sample.exp();
  auto hard = F::one_hot(prob.argmax(-1), 2).to(torch::kFloat);
  auto read_st = (hard + prob - prob.detach()).select(-1, 0);  // [B, T]

  // ALGO: minimum segment length, forced reads at the first and last valid
  // step, and the segment statistics the boundary prior is forced by
  auto keep = torch::ones({batch, steps});
  auto forced = torch::zeros({batch, steps});
  auto read_hard = torch::zeros({batch, steps});
  auto over_len =
      torch::zeros({batch, steps}, torch::kBool);  // for the prior of step t
  auto over_num = torch::zeros({batch, steps}, torch::kBool);
  {
    auto hard_read = hard.select(-1, 0).contiguous();
    auto hr = hard_read.accessor<float, 2>();
    auto kp = keep.accessor<float, 2>();
    auto fo = forced.accessor<float, 2>();
    auto rh = read_hard.accessor<float, 2>();
    auto ol = over_len.accessor<bool, 2>();
    auto on = over_num.accessor<bool, 2>();
    const int min_len = config_.min_segment_length();
    for (int64_t r = 0; r < batch; ++r) {
      const int64_t len = lengths[r];
      if (len <= 0) continue;
      int64_t prev_read = 0, seg_len = 0, seg_num = 0;
      for (int64_t t = 0; t < len; ++t) {
        bool read = hr[r][t] > 0.5f;
        if (t > 0 && read) {
          if (t - prev_read < min_len) {
            kp[r][t] = 0.0f;
            read = false;
          } else {
            prev_read = t;
          }
        }
        if (t == 0 || t == len - 1) {
          fo[r][t] = 1.0f;
          read = true;
        }
        rh[r][t] = read ? 1.0f : 0.0f;
        seg_len = read ? 1 : seg_len + 1;
        seg_num += read ? 1 : 0;
        if (t + 1 < steps) {
          ol[r][t + 1] = config_.max_segment_length() > 0 &&
                         seg_len >= config_.max_segment_length();
          on[r][t + 1] =
              config_.max_segments() > 0 && seg_num >= config_.max_segments();
        }
      }
    }
  }
  auto read = (forced + (1.0 - forced) * read_st * keep) * maskf;
  auto copy = (1.0 - read) * maskf;

  // ALGO: skill choice from softmax(-d / skill_temperature), quantised
  // straight-through
  auto q_logits = e.skill_logits / config_.skill_temperature();
  auto log_q = torch::log_softmax(q_logits, -1);
  auto q = log_q.exp();
  torch::Tensor index;
  if (sample) {
    auto u = RowNoise(noise_rows, steps, {}, /*normal=*/false, 0.5, gen);
    index =
        (q.detach().cumsum(-1) < u.unsqueeze(-1)).sum(-1).clamp_max(skills - 1);
  } else {
    index = q_logits.argmax(-1);
  }
  auto quantized =
      codebook_.index_select(0, index.reshape({-1})).view({batch, steps, h});
  auto z = e.skill_embedding + (quantized - e.skill_embedding).detach();

  // ALGO: abstract state = z at reads, the previous abstract state at copies
  // (one fused recurrence forward and backward, vte/nn/linear_recurrence.h)
  auto abstract_feat =
      abstract_feat_(LinearRecurrence(read.unsqueeze(-1) * z, copy));

  // ALGO: state abstraction q(s | z, x), then the action decoder
  auto state_in = torch::cat({e.enc_obs, abstract_feat}, -1);
  auto state_mean = state_mean_(state_in);
  auto state_std = torch::sigmoid(state_std_(state_in)) + kStdFloor;
  auto state = state_mean;
  if (sample)
    state = state + state_std * RowNoise(noise_rows, steps, {s},
                                         /*normal=*/true, 0.0, gen);
  auto state_feat = state_feat_(state);
  auto action_recon = action_decoder_->forward(state_feat);

  Pass pass;
  auto mask3 = maskf.unsqueeze(-1);
  pass.out.boundary_logits = e.boundary_logits * mask3;
  pass.out.boundaries =
      torch::stack({read_hard, (1.0 - read_hard)}, -1) * mask3;
  pass.out.skill_logits = e.skill_logits * mask3;
  pass.out.skills = index * b.mask.to(torch::kInt64);
  pass.out.action_recon = action_recon * mask3;
  if (!with_loss_terms) return pass;

  // the skill mass of the reads and the counts InfoCost and KL(m) divide
  // by, summed over a shard's global batch (gradients flow to every rank)
  auto free_steps = maskf * (1.0 - forced);
  auto read_q = read.unsqueeze(-1) * q;  // [B, T, L]
  auto skill_mass = read_q.sum(torch::IntArrayRef{0, 1});
  double read_count = 0, free_count = 0;
  if (shard != nullptr) {
    auto counts = torch::stack({read.detach().sum(), free_steps.sum()});
    auto global = shard->sum(torch::cat({skill_mass, counts}));
    skill_mass = global.narrow(0, 0, skills);
    read_count = global[skills].item<double>();
    free_count = global[skills + 1].item<double>();
  } else {
    read_count = read.sum().item<double>();
    free_count = free_steps.sum().item<double>();
  }

  // ALGO: reconstruction (MSE over action dimensions)
  auto recon = ((action_recon - b.act).pow(2).mean(-1) * maskf).sum() / valid;

  // ALGO: KL(m): the prior at t comes from s_{t-1}, forced to copy after too
  // many segments and to read once a segment is too long
  auto prior_logits = ShiftRight(prior_boundary_(state_feat));
  auto near_read = torch::tensor({kNearCertain, -kNearCertain}, torch::kFloat);
  auto near_copy = torch::tensor({-kNearCertain, kNearCertain}, torch::kFloat);
  prior_logits = torch::where(over_num.unsqueeze(-1), near_copy, prior_logits);
  prior_logits = torch::where(over_len.unsqueeze(-1), near_read, prior_logits);
  auto kl_m_step =
      ConcreteLogDensity(e.boundary_logits, log_sample, gumbel_temperature) -
      ConcreteLogDensity(prior_logits, log_sample, gumbel_temperature);
  auto kl_m = (kl_m_step * free_steps).sum() / std::max(1.0, free_count);

  // ALGO: KL(s) against the learned Normal prior, summed over dimensions
  auto prior_std = torch::sigmoid(prior_state_std_) + kStdFloor;
  auto kl_s_step =
      (torch::log(prior_std) - torch::log(state_std) +
       (state_std.pow(2) + (state_mean - prior_state_mean_).pow(2)) /
           (2.0 * prior_std.pow(2)) -
       0.5)
          .sum(-1);
  auto kl_s = (kl_s_step * maskf).sum() / valid;

  // ALGO: KL(z) at read steps against p(z | x_t)
  auto log_p = torch::log_softmax(skill_prior_(e.enc_obs), -1);
  auto kl_z_step = (q * (log_q - log_p)).sum(-1);
  auto kl_z = (kl_z_step * read.detach()).sum() / valid;

  // ALGO: InfoCost = -E[sum_t m_t log p_z(z_t)], p_z the marginal over reads
  // (a shard's marginal is the global batch's, and so is its InfoCost: its
  // share is 1 / world_size of it)
  auto marginal = skill_mass / std::max(1.0, read_count);
  auto log_marginal = torch::log(marginal.clamp_min(1e-12));
  auto infocost = shard != nullptr ? -(skill_mass * log_marginal).sum() /
                                         (rows * shard->world_size)
                                   : -(read_q * log_marginal).sum() / rows;

  // ALGO: VQ loss: codebook towards the embedding plus commitment
  auto vq_step = (quantized - e.skill_embedding.detach()).pow(2).mean(-1) +
                 kCommitmentCost *
                     (quantized.detach() - e.skill_embedding).pow(2).mean(-1);
  auto vq = (vq_step * maskf).sum() / valid;

  pass.total = recon + config_.kl_z_weight() * kl_z +
               config_.kl_s_weight() * kl_s + config_.kl_m_weight() * kl_m +
               infocost_coef * infocost + config_.vq_weight() * vq;
  LoveLoss& t = pass.terms;
  t.recon = recon.item<double>();
  t.kl_z = kl_z.item<double>();
  t.kl_s = kl_s.item<double>();
  t.kl_m = kl_m.item<double>();
  t.infocost = infocost.item<double>();
  t.vq = vq.item<double>();
  t.neg_elbo = t.recon + t.kl_z + t.kl_s + t.kl_m;
  t.segments = read_hard.sum().item<double>() / rows;
  return pass;
}

LoveLoss LoveImpl::Loss(const TrajectoryBatch& b, double gumbel_temperature,
                        double infocost_coef, at::Generator& gen,
                        const LoveShard* shard) {
  if (b.batch() == 0 || b.steps() == 0) {
    LoveLoss empty;
    empty.total = torch::zeros({}, torch::requires_grad());
    return empty;
  }
  Pass pass = Run(b, gumbel_temperature, infocost_coef, gen,
                  /*with_loss_terms=*/true, shard);
  LoveLoss loss = pass.terms;
  loss.total = pass.total;
  return loss;
}

LoveForward LoveImpl::Forward(const TrajectoryBatch& b,
                              double gumbel_temperature, at::Generator& gen) {
  if (b.batch() == 0 || b.steps() == 0) return {};
  return Run(b, gumbel_temperature, 0.0, gen, /*with_loss_terms=*/false,
             nullptr)
      .out;
}

SkillLogits LoveImpl::Extract(const TrajectoryBatch& b) {
  torch::NoGradGuard no_grad;
  SkillLogits out;
  if (b.batch() == 0 || b.steps() == 0) {
    out.skill_logits =
        torch::zeros({b.batch(), b.steps(), config_.num_skills()});
    out.boundary_logits = torch::zeros({b.batch(), b.steps(), 2});
    return out;
  }
  Encoded e = Encode(b, /*batch_stats=*/false, nullptr);
  auto mask3 = b.mask.to(torch::kFloat).unsqueeze(-1);
  auto near_read = torch::tensor({kNearCertain, -kNearCertain}, torch::kFloat);
  auto forced = ForcedReadSteps(Lengths(b), b.steps());
  out.boundary_logits =
      torch::where(forced, near_read, e.boundary_logits) * mask3;
  out.skill_logits = e.skill_logits * mask3;
  return out;
}

absl::StatusOr<Love> MakeLove(int64_t obs_dim, int64_t act_dim,
                              const vte::v1::LoveConfig& config) {
  if (obs_dim <= 0 || act_dim <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("LOVE needs positive dimensions, got obs ", obs_dim,
                     ", act ", act_dim));
  }
  if (auto s = ValidateLoveConfig(config); !s.ok()) return s;
  return Love(obs_dim, act_dim, config);
}

absl::Status SaveLove(Love& love, const std::string& path) {
  return SaveModuleAtomically(*love, "LOVE", path);
}

absl::StatusOr<Love> LoadLove(const std::string& path, int64_t obs_dim,
                              int64_t act_dim,
                              const vte::v1::LoveConfig& config) {
  auto love = MakeLove(obs_dim, act_dim, config);
  if (!love.ok()) return love.status();
  const std::string expected =
      absl::StrCat(" (expected obs ", obs_dim, ", act ", act_dim, ", hidden ",
                   config.hidden(), ", ", config.num_skills(), " skills)");
  VTE_RETURN_IF_ERROR(LoadModuleChecked(**love, "LOVE", path, expected));
  return love;
}

}  // namespace vte
