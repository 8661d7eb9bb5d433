#include "vte/rl/iq_learn.h"

#include "absl/strings/str_cat.h"
#include "vte/nn/mlp.h"
#include "vte/rl/sac.h"

namespace vte {
namespace {

// Mean of x ([N, 1] or [K, N, 1]) over the rows where mask [N, 1] is 1 (and
// over the K heads).
torch::Tensor MaskedMean(const torch::Tensor& x, const torch::Tensor& mask) {
  const double heads = static_cast<double>(x.numel() / mask.numel());
  return (x * mask).sum() / (mask.sum().clamp_min(1.0) * heads);
}

}  // namespace

IqLossTerms IqCriticLoss(const torch::Tensor& q, const torch::Tensor& v,
                         const torch::Tensor& next_v,
                         const torch::Tensor& terminated,
                         const torch::Tensor& is_expert, IqValueTerm value_term,
                         double gamma, double regularizer_alpha) {
  IqLossTerms t;
  // ALGO: y = gamma (1 - d) V'(s'); the implicit reward is Q(s, a) - y
  const torch::Tensor y = gamma * (1.0 - terminated) * next_v;
  const torch::Tensor reward = q - y;
  // ALGO: -E_expert[Q(s, a) - gamma (1 - d) V'(s')]
  t.expert = -MaskedMean(reward, is_expert);
  if (value_term == IqValueTerm::kV0) {
    // ALGO: (1 - gamma) E[V(s0)], expert states standing in for s0
    t.value = (1.0 - gamma) * MaskedMean(v, is_expert);
  } else {
    // ALGO: E_{policy + expert}[V(s) - gamma (1 - d) V'(s')]
    t.value = (v - y).mean();
  }
  // ALGO: chi^2 regulariser 1/(4 alpha) E_{policy + expert}[(Q - y)^2]
  t.chi2 = reward.pow(2).mean() / (4.0 * regularizer_alpha);
  t.total = t.expert + t.value + t.chi2;
  return t;
}

IqLearnHyper IqLearnHyper::FromConfig(const vte::v1::IqLearnConfig& c) {
  IqLearnHyper h;
  h.SetFrom(c.off_policy());
  h.temperature = c.temperature();
  h.value_term = c.critic_loss() == vte::v1::IqLearnConfig::VALUE
                     ? IqValueTerm::kValue
                     : IqValueTerm::kV0;
  h.regularizer_alpha = c.regularizer_alpha();
  h.actor_update_frequency = std::max(1, c.actor_update_frequency());
  return h;
}

IqLearn::IqLearn(int obs_dim, int cond_dim, int act_dim,
                 const IqLearnHyper& hyper)
    : hyper_(hyper),
      obs_dim_(obs_dim),
      cond_dim_(cond_dim),
      actor_(obs_dim + cond_dim, act_dim,
             Hidden(hyper.hidden_layers, hyper.hidden_width)),
      critic_(obs_dim + cond_dim, act_dim,
              Hidden(hyper.hidden_layers, hyper.hidden_width)),
      critic_target_(obs_dim + cond_dim, act_dim,
                     Hidden(hyper.hidden_layers, hyper.hidden_width)) {
  HardUpdate(*critic_target_, *critic_);
  for (auto& p : critic_target_->parameters()) p.set_requires_grad(false);
  actor_params_ = actor_->parameters();
  actor_opt_ = std::make_unique<FlatAdam>(
      actor_params_, torch::optim::AdamOptions(hyper.actor_lr));
  critic_opt_ = std::make_unique<FlatAdam>(
      critic_->parameters(), torch::optim::AdamOptions(hyper.critic_lr));
}

IqUpdateMetrics IqLearn::Update(const ReplayBatch& p, const ReplayBatch& e,
                                at::Generator& gen) {
  IqUpdateMetrics m;
  const int64_t np = p.obs.size(0), n = np + e.obs.size(0);
  if (!is_expert_.defined() || is_expert_.size(0) != n) {
    is_expert_ = torch::cat({torch::zeros({np, 1}), torch::ones({n - np, 1})});
  }
  // the critic's and the actor's inputs: observation and conditioning
  const torch::Tensor cond = torch::cat({p.cond, e.cond});
  const torch::Tensor x =
      torch::cat({torch::cat({p.obs, e.obs}), cond}, /*dim=*/-1);
  const torch::Tensor next_x =
      torch::cat({torch::cat({p.next_obs, e.next_obs}), cond}, -1);
  const torch::Tensor actions = torch::cat({p.actions, e.actions});
  const torch::Tensor terminated = torch::cat({p.terminated, e.terminated});
  const double temp = hyper_.temperature;

  // ALGO: a ~ pi(.|s) and a' ~ pi(.|s') (one forward), V'(s') = min Q'(s',
  // a') - T log pi(a'|s') from the target critic
  torch::Tensor a_now, logp_now, next_v;
  {
    torch::NoGradGuard no_grad;
    const ActorOutput pi = actor_->forward(torch::cat({x, next_x}), gen);
    a_now = pi.action.narrow(0, 0, n);
    logp_now = pi.log_prob.narrow(0, 0, n);
    next_v = critic_target_->MinQ(next_x, pi.action.narrow(0, n, n)) -
             temp * pi.log_prob.narrow(0, n, n);
  }
  // ALGO: Q(s, a) of the batch and V(s) = min Q(s, a~pi) - T log pi, both
  // critics in one batched forward; gradients reach the critic only
  const torch::Tensor q_all =
      critic_->forward(torch::cat({x, x}), torch::cat({actions, a_now}));
  const torch::Tensor q = q_all.narrow(1, 0, n);  // [2, n, 1]
  const torch::Tensor q_pi = q_all.narrow(1, n, n);
  const torch::Tensor v = torch::min(q_pi[0], q_pi[1]) - temp * logp_now;
  const IqLossTerms loss =
      IqCriticLoss(q, v, next_v, terminated, is_expert_, hyper_.value_term,
                   hyper_.gamma, hyper_.regularizer_alpha);
  critic_opt_->zero_grad();
  loss.total.backward();
  critic_opt_->step();

  m.critic_loss = loss.total.item<double>();
  m.expert_term = loss.expert.item<double>();
  m.value_term = loss.value.item<double>();
  m.chi2_term = loss.chi2.item<double>();
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor q_mean = q.detach().mean(0);  // [n, 1]
    const torch::Tensor r = q_mean - hyper_.gamma * (1.0 - terminated) * next_v;
    m.q_policy = q_mean.narrow(0, 0, np).mean().item<double>();
    m.q_expert = q_mean.narrow(0, np, n - np).mean().item<double>();
    m.reward_policy = r.narrow(0, 0, np).mean().item<double>();
    m.reward_expert = r.narrow(0, np, n - np).mean().item<double>();
  }

  // ALGO: SAC actor step at the fixed temperature on policy and expert states
  if (updates_ % hyper_.actor_update_frequency == 0) {
    const ActorStep step =
        SacActorStep(actor_, critic_, *actor_opt_, actor_params_, x, temp, gen);
    m.actor_loss = step.loss;
    m.entropy = -step.log_prob.mean().item<double>();
  }

  PolyakUpdate(*critic_target_, *critic_, hyper_.tau);
  ++updates_;
  return m;
}

torch::Tensor IqLearn::Act(const torch::Tensor& obs, const torch::Tensor& cond,
                           bool deterministic, at::Generator& gen) {
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::cat({obs, cond}, -1);
  if (deterministic) return actor_->Deterministic(x);
  return actor_->forward(x, gen).action;
}

absl::Status IqLearn::Save(const std::string& path) const {
  try {
    torch::serialize::OutputArchive archive;
    torch::serialize::OutputArchive a, c, ct, ao, co;
    actor_->save(a);
    critic_->save(c);
    critic_target_->save(ct);
    actor_opt_->save(ao);
    critic_opt_->save(co);
    archive.write("actor", a);
    archive.write("critic", c);
    archive.write("critic_target", ct);
    archive.write("actor_opt", ao);
    archive.write("critic_opt", co);
    archive.write("updates", torch::tensor({updates_}, torch::kInt64));
    archive.save_to(path);
  } catch (const c10::Error& e) {
    return absl::UnavailableError(absl::StrCat("cannot save IQ-Learn state to ",
                                               path, ": ",
                                               e.what_without_backtrace()));
  }
  return absl::OkStatus();
}

absl::Status IqLearn::Load(const std::string& path) {
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path);
    torch::serialize::InputArchive a, c, ct, ao, co;
    archive.read("actor", a);
    archive.read("critic", c);
    archive.read("critic_target", ct);
    archive.read("actor_opt", ao);
    archive.read("critic_opt", co);
    actor_->load(a);
    critic_->load(c);
    critic_target_->load(ct);
    actor_opt_->load(ao);
    critic_opt_->load(co);
    torch::Tensor up;
    archive.read("updates", up);
    updates_ = up.item<int64_t>();
  } catch (const c10::Error& e) {
    return absl::DataLossError(absl::StrCat("cannot load IQ-Learn state from ",
                                            path, ": ",
                                            e.what_without_backtrace()));
  }
  return absl::OkStatus();
}

}  // namespace vte
