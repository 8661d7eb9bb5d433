#include "vte/rl/sac.h"

#include "absl/strings/str_cat.h"
#include "vte/nn/mlp.h"
#include "vte/nn/module_archive.h"
#include "vte/util/status_macros.h"

namespace vte {

SacHyper SacHyper::FromConfig(const vte::v1::SacConfig& c) {
  SacHyper h;
  h.SetFrom(c.off_policy());
  h.alpha_lr = c.alpha_lr();
  h.policy_frequency = std::max(1, c.policy_frequency());
  h.autotune_alpha = c.autotune_alpha();
  h.init_alpha = c.init_alpha();
  h.target_entropy_scale = c.target_entropy_scale();
  return h;
}

Sac::Sac(int obs_dim, int act_dim, const SacHyper& hyper)
    : hyper_(hyper),
      target_entropy_(-hyper.target_entropy_scale * act_dim),
      actor_(obs_dim, act_dim, Hidden(hyper.hidden_layers, hyper.hidden_width)),
      critic_(obs_dim, act_dim,
              Hidden(hyper.hidden_layers, hyper.hidden_width)),
      critic_target_(obs_dim, act_dim,
                     Hidden(hyper.hidden_layers, hyper.hidden_width)) {
  HardUpdate(*critic_target_, *critic_);
  for (auto& p : critic_target_->parameters()) p.set_requires_grad(false);
  log_alpha_ =
      torch::full({1}, std::log(hyper.init_alpha)).set_requires_grad(true);
  actor_params_ = actor_->parameters();
  critic_params_ = critic_->parameters();
  actor_opt_ = std::make_unique<FlatAdam>(
      actor_params_, torch::optim::AdamOptions(hyper.actor_lr));
  critic_opt_ = std::make_unique<FlatAdam>(
      critic_params_, torch::optim::AdamOptions(hyper.critic_lr));
  alpha_opt_ =
      std::make_unique<FlatAdam>(std::vector<torch::Tensor>{log_alpha_},
                                 torch::optim::AdamOptions(hyper.alpha_lr));
}

double Sac::alpha() const { return log_alpha_.exp().item<double>(); }

SacUpdateMetrics Sac::Update(const ReplayBatch& b, at::Generator& gen) {
  SacUpdateMetrics m;
  const double alpha = std::exp(log_alpha_.item<double>());

  // ALGO: soft Bellman target, y = r + gamma (1 - d) (min Q'(x', a') - alpha
  // log pi(a'|x'))
  torch::Tensor target;
  {
    torch::NoGradGuard no_grad;
    auto next = actor_->forward(b.next_obs, gen);
    auto next_q =
        critic_target_->MinQ(b.next_obs, next.action) - alpha * next.log_prob;
    target = b.rewards + hyper_.gamma * (1.0 - b.terminated) * next_q;
  }

  // ALGO: both critics regress on the target (one batched forward)
  auto q = critic_->forward(b.obs, b.actions);  // [2, B, 1]
  auto critic_loss = (q - target.unsqueeze(0)).pow(2).mean({1, 2}).sum();
  critic_opt_->zero_grad();
  critic_loss.backward();
  critic_opt_->step();
  m.critic_loss = critic_loss.item<double>();
  m.q_mean = q.mean().item<double>();

  // ALGO: delayed policy updates: minimise E[alpha log pi - min Q]
  if (updates_ % hyper_.policy_frequency == 0) {
    for (int k = 0; k < hyper_.policy_frequency; ++k) {
      const double a = std::exp(log_alpha_.item<double>());
      const ActorStep step = SacActorStep(actor_, critic_, *actor_opt_,
                                          actor_params_, b.obs, a, gen);
      m.actor_loss = step.loss;
      const torch::Tensor& log_pi = step.log_prob;
      m.entropy = -log_pi.mean().item<double>();

      // ALGO: temperature toward the target entropy
      // (the gradient of mean(-exp(log alpha) (log pi + target)) in closed
      // form: no graph for one scalar)
      if (hyper_.autotune_alpha) {
        log_alpha_.mutable_grad().fill_(-a * (-m.entropy + target_entropy_));
        alpha_opt_->step();
      }
    }
  }

  PolyakUpdate(*critic_target_, *critic_, hyper_.tau);
  ++updates_;
  m.alpha = std::exp(log_alpha_.item<double>());
  return m;
}

ActorStep SacActorStep(SquashedGaussianActor& actor, TwinCritic& critic,
                       torch::optim::Optimizer& optimizer,
                       const std::vector<torch::Tensor>& actor_params,
                       const torch::Tensor& obs, double alpha,
                       at::Generator& gen) {
  auto pi = actor->forward(obs, gen);
  auto q_pi = critic->MinQ(obs, pi.action);
  auto actor_loss = (alpha * pi.log_prob - q_pi).mean();
  // gradients for the actor only: with `inputs` the engine never forms the
  // critic's weight gradients, and accumulates into the actor's .grad (a
  // FlatAdam's flat buffer) in place
  optimizer.zero_grad();
  actor_loss.backward({}, /*retain_graph=*/false, /*create_graph=*/false,
                      actor_params);
  optimizer.step();
  return {actor_loss.item<double>(), pi.log_prob.detach()};
}

torch::Tensor Sac::Act(const torch::Tensor& obs, bool deterministic,
                       at::Generator& gen) {
  torch::NoGradGuard no_grad;
  if (deterministic) return actor_->Deterministic(obs);
  return actor_->forward(obs, gen).action;
}

absl::Status Sac::Save(const std::string& path) const {
  try {
    torch::serialize::OutputArchive archive;
    torch::serialize::OutputArchive a, c, ct, ao, co, alo;
    actor_->save(a);
    critic_->save(c);
    critic_target_->save(ct);
    actor_opt_->save(ao);
    critic_opt_->save(co);
    alpha_opt_->save(alo);
    archive.write("actor", a);
    archive.write("critic", c);
    archive.write("critic_target", ct);
    archive.write("actor_opt", ao);
    archive.write("critic_opt", co);
    archive.write("alpha_opt", alo);
    archive.write("log_alpha", log_alpha_.detach());
    archive.write("updates", torch::tensor({updates_}, torch::kInt64));
    archive.save_to(path);
  } catch (const c10::Error& e) {
    return absl::UnavailableError(absl::StrCat(
        "cannot save SAC state to ", path, ": ", e.what_without_backtrace()));
  }
  return absl::OkStatus();
}

absl::Status Sac::Load(const std::string& path) {
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path);
    torch::serialize::InputArchive a, c, ct, ao, co, alo;
    archive.read("actor", a);
    archive.read("critic", c);
    archive.read("critic_target", ct);
    archive.read("actor_opt", ao);
    archive.read("critic_opt", co);
    archive.read("alpha_opt", alo);
    actor_->load(a);
    critic_->load(c);
    critic_target_->load(ct);
    actor_opt_->load(ao);
    critic_opt_->load(co);
    alpha_opt_->load(alo);
    torch::Tensor la, up;
    archive.read("log_alpha", la);
    archive.read("updates", up);
    {
      torch::NoGradGuard no_grad;
      log_alpha_.copy_(la);
    }
    updates_ = up.item<int64_t>();
  } catch (const c10::Error& e) {
    return absl::DataLossError(absl::StrCat("cannot load SAC state from ", path,
                                            ": ", e.what_without_backtrace()));
  }
  return absl::OkStatus();
}

absl::Status SaveActor(SquashedGaussianActor& actor, const std::string& path) {
  return SaveModuleAtomically(*actor, "actor", path);
}

absl::StatusOr<SquashedGaussianActor> LoadActor(const std::string& path,
                                                int64_t in_dim, int64_t act_dim,
                                                int hidden_layers,
                                                int64_t hidden_width) {
  SquashedGaussianActor actor(in_dim, act_dim,
                              Hidden(hidden_layers, hidden_width));
  VTE_RETURN_IF_ERROR(LoadModuleChecked(
      *actor, "actor", path,
      absl::StrCat(" (expected in ", in_dim, ", act ", act_dim, ", ",
                   hidden_layers, " x ", hidden_width, ")")));
  return actor;
}

}  // namespace vte
