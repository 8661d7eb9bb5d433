#include "vte/rl/iq_learn.h"

#include "absl/strings/str_cat.h"
#include "vte/nn/mlp.h"
#include "vte/rl/sac.h"
#include "vte/util/status_macros.h"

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
                         double gamma, double regularizer_alpha,
                         const IqBatchCounts* global) {
  IqLossTerms t;
  // means over the batch given, or a shard's shares of the global means
  auto expert_mean = [&](const torch::Tensor& x, const torch::Tensor& mask) {
    if (global == nullptr) return MaskedMean(x, mask);
    const double heads = static_cast<double>(x.numel() / mask.numel());
    return (x * mask).sum() / (std::max(1.0, global->expert_rows) * heads);
  };
  auto mean = [&](const torch::Tensor& x) {
    if (global == nullptr) return x.mean();
    const double heads = static_cast<double>(x.numel() / is_expert.numel());
    return x.sum() / (std::max(1.0, global->rows) * heads);
  };
  // ALGO: y = gamma (1 - d) V'(s'); the implicit reward is Q(s, a) - y
  const torch::Tensor y = gamma * (1.0 - terminated) * next_v;
  const torch::Tensor reward = q - y;
  // ALGO: -E_expert[Q(s, a) - gamma (1 - d) V'(s')]
  t.expert = -expert_mean(reward, is_expert);
  if (value_term == IqValueTerm::kV0) {
    // ALGO: (1 - gamma) E[V(s0)], expert states standing in for s0
    t.value = (1.0 - gamma) * expert_mean(v, is_expert);
  } else {
    // ALGO: E_{policy + expert}[V(s) - gamma (1 - d) V'(s')]
    t.value = mean(v - y);
  }
  // ALGO: chi^2 regulariser 1/(4 alpha) E_{policy + expert}[(Q - y)^2]
  t.chi2 = mean(reward.pow(2)) / (4.0 * regularizer_alpha);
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
  actor_dp_ = DataParallel::Local(*actor_);
  critic_dp_ = DataParallel::Local(*critic_);
}

absl::Status IqLearn::ShareAcross(ProcessGroup* group) {
  if (group == nullptr || group->world_size() == 1) return absl::OkStatus();
  VTE_ASSIGN_OR_RETURN(actor_dp_, DataParallel::Create(group, *actor_));
  VTE_ASSIGN_OR_RETURN(critic_dp_, DataParallel::Create(group, *critic_));
  torch::NoGradGuard no_grad;
  std::vector<at::Tensor> target = critic_target_->parameters();
  return group->Broadcast(target, 0);
}

absl::StatusOr<IqUpdateMetrics> IqLearn::Update(const ReplayBatch& p,
                                                const ReplayBatch& e,
                                                at::Generator& gen) {
  IqUpdateMetrics m;
  // a rank's rows of each global batch (all of them in one process); noise
  // is drawn for every row, alike on every rank
  const int world = world_size();
  const int rank = actor_dp_->rank();
  const int64_t gp = p.obs.size(0), ge = e.obs.size(0), gn = gp + ge;
  const Shard sp = ShardOf(gp, rank, world), se = ShardOf(ge, rank, world);
  auto mine = [&](const torch::Tensor& policy, const torch::Tensor& expert) {
    return torch::cat({policy.narrow(0, sp.begin, sp.size()),
                       expert.narrow(0, se.begin, se.size())});
  };
  // rows [offset, offset + gn) of a global draw laid out [policy, expert]
  auto noise_rows = [&](const torch::Tensor& g, int64_t offset) {
    return mine(g.narrow(0, offset, gp), g.narrow(0, offset + gp, ge));
  };
  const int64_t np = sp.size(), n = np + se.size();
  if (!is_expert_.defined() || is_expert_.size(0) != n) {
    is_expert_ = torch::cat({torch::zeros({np, 1}), torch::ones({n - np, 1})});
  }
  const IqBatchCounts counts{static_cast<double>(gn), static_cast<double>(ge)};
  // (one process keeps the plain means)
  const IqBatchCounts* global = world == 1 ? nullptr : &counts;
  // the critic's and the actor's inputs: observation and conditioning
  const torch::Tensor cond = mine(p.cond, e.cond);
  const torch::Tensor x = torch::cat({mine(p.obs, e.obs), cond}, /*dim=*/-1);
  const torch::Tensor next_x =
      torch::cat({mine(p.next_obs, e.next_obs), cond}, -1);
  const torch::Tensor actions = mine(p.actions, e.actions);
  const torch::Tensor terminated = mine(p.terminated, e.terminated);
  const double temp = hyper_.temperature;
  const int64_t act_dim = actor_->act_dim();

  // ALGO: a ~ pi(.|s) and a' ~ pi(.|s') (one forward), V'(s') = min Q'(s',
  // a') - T log pi(a'|s') from the target critic
  torch::Tensor a_now, logp_now, next_v;
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor g = torch::randn({2 * gn, act_dim}, gen);
    const torch::Tensor eps = torch::cat({noise_rows(g, 0), noise_rows(g, gn)});
    const ActorOutput pi =
        actor_->ForwardWithNoise(torch::cat({x, next_x}), eps);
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
                   hyper_.gamma, hyper_.regularizer_alpha, global);
  critic_opt_->zero_grad();
  VTE_RETURN_IF_ERROR(
      critic_dp_->Backward(loss.total * static_cast<double>(world)));
  critic_opt_->step();
  // the metrics: a shard's shares of the global batch's, summed below
  std::vector<double> metrics = {loss.total.item<double>(),
                                 loss.expert.item<double>(),
                                 loss.value.item<double>(),
                                 loss.chi2.item<double>(),
                                 0.0,
                                 0.0,
                                 0.0,
                                 0.0,
                                 0.0,
                                 0.0};
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor q_mean = q.detach().mean(0);  // [n, 1]
    const torch::Tensor r = q_mean - hyper_.gamma * (1.0 - terminated) * next_v;
    const double policy_rows = std::max<int64_t>(1, gp),
                 expert_rows = std::max<int64_t>(1, ge);
    metrics[4] = q_mean.narrow(0, 0, np).sum().item<double>() / policy_rows;
    metrics[5] =
        q_mean.narrow(0, np, n - np).sum().item<double>() / expert_rows;
    metrics[6] = r.narrow(0, 0, np).sum().item<double>() / policy_rows;
    metrics[7] = r.narrow(0, np, n - np).sum().item<double>() / expert_rows;
  }

  // ALGO: SAC actor step at the fixed temperature on policy and expert states
  if (updates_ % hyper_.actor_update_frequency == 0) {
    const ActorObjective step = SacActorObjective(
        actor_, critic_, x, noise_rows(torch::randn({gn, act_dim}, gen), 0),
        temp);
    const double scale = LossScale(n, gn, world);
    actor_opt_->zero_grad();
    VTE_RETURN_IF_ERROR(actor_dp_->Backward(step.loss * scale, actor_params_));
    actor_opt_->step();
    const double share = scale / world;
    metrics[8] = step.loss.item<double>() * share;
    metrics[9] = -step.log_prob.mean().item<double>() * share;
  }
  VTE_RETURN_IF_ERROR(critic_dp_->SumOverRanks(metrics));
  m.critic_loss = metrics[0];
  m.expert_term = metrics[1];
  m.value_term = metrics[2];
  m.chi2_term = metrics[3];
  m.q_policy = metrics[4];
  m.q_expert = metrics[5];
  m.reward_policy = metrics[6];
  m.reward_expert = metrics[7];
  m.actor_loss = metrics[8];
  m.entropy = metrics[9];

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
