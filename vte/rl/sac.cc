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
  actor_dp_ = DataParallel::Local(*actor_);
  critic_dp_ = DataParallel::Local(*critic_);
}

double Sac::alpha() const { return log_alpha_.exp().item<double>(); }

absl::Status Sac::ShareAcross(ProcessGroup* group) {
  if (group == nullptr || group->world_size() == 1) return absl::OkStatus();
  VTE_ASSIGN_OR_RETURN(actor_dp_, DataParallel::Create(group, *actor_));
  VTE_ASSIGN_OR_RETURN(critic_dp_, DataParallel::Create(group, *critic_));
  torch::NoGradGuard no_grad;
  std::vector<at::Tensor> rest = critic_target_->parameters();
  rest.push_back(log_alpha_);
  return group->Broadcast(rest, 0);
}

absl::StatusOr<SacUpdateMetrics> Sac::Update(const ReplayBatch& b,
                                             at::Generator& gen) {
  SacUpdateMetrics m;
  const double alpha = std::exp(log_alpha_.item<double>());
  // a rank's rows of the global batch (all of them in one process); noise is
  // drawn for every row, alike on every rank
  const int world = world_size();
  const int64_t global = b.obs.size(0), act_dim = actor_->act_dim();
  const Shard mine = ShardOf(global, actor_dp_->rank(), world);
  auto rows = [&](const torch::Tensor& t) {
    return t.narrow(0, mine.begin, mine.size());
  };
  // a shard's mean loss x scale averages to the global batch's gradient
  const double scale = LossScale(mine.size(), global, world);
  const double share = scale / world;
  const torch::Tensor obs = rows(b.obs), next_obs = rows(b.next_obs);

  // ALGO: soft Bellman target, y = r + gamma (1 - d) (min Q'(x', a') - alpha
  // log pi(a'|x'))
  torch::Tensor target;
  {
    torch::NoGradGuard no_grad;
    auto next = actor_->ForwardWithNoise(
        next_obs, rows(torch::randn({global, act_dim}, gen)));
    auto next_q =
        critic_target_->MinQ(next_obs, next.action) - alpha * next.log_prob;
    target =
        rows(b.rewards) + hyper_.gamma * (1.0 - rows(b.terminated)) * next_q;
  }

  // ALGO: both critics regress on the target (one batched forward)
  auto q = critic_->forward(obs, rows(b.actions));  // [2, B, 1]
  auto critic_loss = (q - target.unsqueeze(0)).pow(2).mean({1, 2}).sum();
  critic_opt_->zero_grad();
  VTE_RETURN_IF_ERROR(critic_dp_->Backward(critic_loss * scale));
  critic_opt_->step();
  // the global batch's metrics: each rank's share, summed
  std::vector<double> metrics = {critic_loss.item<double>() * share,
                                 q.mean().item<double>() * share, 0.0, 0.0};

  // ALGO: delayed policy updates: minimise E[alpha log pi - min Q]
  const bool actor_runs = updates_ % hyper_.policy_frequency == 0;
  for (int k = 0; actor_runs && k < hyper_.policy_frequency; ++k) {
    const double a = std::exp(log_alpha_.item<double>());
    const ActorObjective step = SacActorObjective(
        actor_, critic_, obs, rows(torch::randn({global, act_dim}, gen)), a);
    // gradients for the actor only: with `inputs` the engine never forms
    // the critics' weight gradients, and accumulates into the actor's .grad
    // (a FlatAdam's flat buffer) in place
    actor_opt_->zero_grad();
    VTE_RETURN_IF_ERROR(actor_dp_->Backward(step.loss * scale, actor_params_));
    actor_opt_->step();
    // (the critic's shares ride along with the first step's)
    metrics[2] = step.loss.item<double>() * share;
    metrics[3] = -step.log_prob.mean().item<double>() * share;
    VTE_RETURN_IF_ERROR(actor_dp_->SumOverRanks(metrics));
    if (k == 0) m.critic_loss = metrics[0], m.q_mean = metrics[1];
    metrics[0] = metrics[1] = 0.0;
    m.actor_loss = metrics[2];
    m.entropy = metrics[3];

    // ALGO: temperature toward the target entropy
    // (the gradient of mean(-exp(log alpha) (log pi + target)) in closed
    // form: no graph for one scalar)
    if (hyper_.autotune_alpha) {
      log_alpha_.mutable_grad().fill_(-a * (-m.entropy + target_entropy_));
      alpha_opt_->step();
    }
  }
  if (!actor_runs) {
    VTE_RETURN_IF_ERROR(critic_dp_->SumOverRanks(metrics));
    m.critic_loss = metrics[0];
    m.q_mean = metrics[1];
  }

  PolyakUpdate(*critic_target_, *critic_, hyper_.tau);
  ++updates_;
  m.alpha = std::exp(log_alpha_.item<double>());
  return m;
}

ActorObjective SacActorObjective(SquashedGaussianActor& actor,
                                 TwinCritic& critic, const torch::Tensor& obs,
                                 const torch::Tensor& eps, double alpha) {
  auto pi = actor->ForwardWithNoise(obs, eps);
  auto q_pi = critic->MinQ(obs, pi.action);
  return {(alpha * pi.log_prob - q_pi).mean(), pi.log_prob};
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
