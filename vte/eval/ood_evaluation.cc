#include "vte/eval/ood_evaluation.h"

#include <torch/torch.h>

#include <algorithm>
#include <memory>

#include "absl/strings/str_cat.h"
#include "vte/eval/heads_rows.h"
#include "vte/rl/sac.h"
#include "vte/util/random.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

using vte::v1::OodCalibration;

// The rows of `emb` listed in `rows`, as bundle inputs and posteriors.
struct RowSet {
  std::vector<TrajectoryInput> trajs;
  std::vector<float> mu, logvar;
};
RowSet Gather(const TrajectoryDataset& ds, const DatasetEmbeddings& emb,
              const std::vector<int>& rows) {
  RowSet s;
  const int dim = emb.dim;
  for (int r : rows) {
    const int e = emb.episodes[r];
    s.trajs.push_back({ds.EpisodeObservations(e), ds.EpisodeActions(e),
                       ds.episodes[e].length, ds.EpisodeRewards(e)});
    s.mu.insert(s.mu.end(), emb.mu.begin() + int64_t{r} * dim,
                emb.mu.begin() + int64_t{r + 1} * dim);
    s.logvar.insert(s.logvar.end(), emb.logvar.begin() + int64_t{r} * dim,
                    emb.logvar.begin() + int64_t{r + 1} * dim);
  }
  return s;
}

std::vector<int> AllRows(const DatasetEmbeddings& emb) {
  std::vector<int> rows(emb.episodes.size());
  for (size_t i = 0; i < rows.size(); ++i) rows[i] = static_cast<int>(i);
  return rows;
}

// Scores of `s` under `kind`, in calls of `batch` trajectories.
absl::StatusOr<std::vector<float>> ScoreRows(const Bundle& bundle,
                                             const RowSet& s,
                                             OodCalibration::Score kind,
                                             const OodCalibration& fit,
                                             int batch) {
  const int dim = bundle.manifest().embedding_dim();
  std::vector<float> out;
  for (size_t i = 0; i < s.trajs.size(); i += batch) {
    const size_t n = std::min<size_t>(batch, s.trajs.size() - i);
    std::vector<float> part;
    VTE_RETURN_IF_ERROR(ComputeOodScores(
        bundle, absl::MakeConstSpan(s.trajs).subspan(i, n),
        absl::MakeConstSpan(s.mu).subspan(i * dim, n * dim),
        absl::MakeConstSpan(s.logvar).subspan(i * dim, n * dim), kind, fit,
        &part));
    out.insert(out.end(), part.begin(), part.end());
  }
  return out;
}

}  // namespace

StepPolicy UniformRandomPolicy(const ActionBox& box, int act_dim,
                               uint64_t seed) {
  auto rng = std::make_shared<Rng>(seed);
  return [rng, box, act_dim](absl::Span<const double>, std::vector<double>* a) {
    a->resize(act_dim);
    for (int i = 0; i < act_dim; ++i) {
      (*a)[i] = box.low.empty() ? rng->Uniform(-1.0, 1.0)
                                : rng->Uniform(box.low[i], box.high[i]);
    }
  };
}

absl::StatusOr<StepPolicy> SacActorPolicy(const std::string& actor_path,
                                          int obs_dim, int act_dim,
                                          int hidden_layers, int hidden_width,
                                          const ActionBox& box, uint64_t seed) {
  VTE_ASSIGN_OR_RETURN(
      SquashedGaussianActor actor,
      LoadActor(actor_path, obs_dim, act_dim, hidden_layers, hidden_width));
  actor->SetActionBox(box.low, box.high);
  actor->eval();
  auto gen =
      std::make_shared<at::Generator>(at::detail::createCPUGenerator(seed));
  return [actor, gen, obs_dim](absl::Span<const double> obs,
                               std::vector<double>* a) mutable {
    torch::NoGradGuard no_grad;
    torch::Tensor x = torch::empty({1, obs_dim});
    for (int i = 0; i < obs_dim; ++i) x[0][i] = static_cast<float>(obs[i]);
    torch::Tensor act = actor->forward(x, *gen).action.reshape({-1});
    a->assign(act.data_ptr<float>(), act.data_ptr<float>() + act.numel());
  };
}

absl::Status AppendRollouts(Env& env, int episodes, uint64_t seed,
                            const StepPolicy& policy, const std::string& name,
                            TrajectoryDataset* ds) {
  const int act_dim = env.spec().act_dim;
  std::vector<double> action;
  for (int e = 0; e < episodes; ++e) {
    env.Reset(seed + e);
    std::vector<float> obs, next, act, rew;
    std::vector<uint8_t> term, timeout;
    double ret = 0;
    while (true) {
      auto o = env.observation();
      obs.insert(obs.end(), o.begin(), o.end());
      policy(o, &action);
      if (static_cast<int>(action.size()) != act_dim) {
        return absl::InvalidArgumentError(absl::StrCat(
            name, ": the policy answered ", action.size(), " actions"));
      }
      act.insert(act.end(), action.begin(), action.end());
      VTE_ASSIGN_OR_RETURN(StepResult r, env.Step(action));
      auto n = env.observation();
      next.insert(next.end(), n.begin(), n.end());
      rew.push_back(static_cast<float>(r.reward));
      ret += r.reward;
      term.push_back(r.terminated);
      timeout.push_back(r.truncated && !r.terminated);
      if (r.terminated || r.truncated) break;
    }
    EpisodeInfo meta;
    meta.length = static_cast<int64_t>(rew.size());
    meta.ret = ret;
    meta.level = -1;
    meta.split = 0;
    meta.seed = static_cast<int64_t>(seed + e);
    meta.policy = name;
    VTE_RETURN_IF_ERROR(
        ds->AppendEpisode(obs, next, act, rew, term, timeout, meta));
  }
  return absl::OkStatus();
}

absl::StatusOr<OodEvaluation> EvaluateOod(const Bundle& bundle,
                                          const TrajectoryDataset& ds,
                                          const DatasetEmbeddings& emb,
                                          const std::vector<OodSet>& sets,
                                          int batch_size) {
  const auto& m = bundle.manifest();
  const int dim = emb.dim;
  // the heads' training rows fit, their validation rows calibrate; their
  // test rows and the demonstrations are the in-distribution set
  VTE_ASSIGN_OR_RETURN(HeadsRows split, SplitEmbeddingRowsForHeads(ds, emb, m));
  const std::vector<int>& train = split.train;
  const std::vector<int>& calibration = split.validation;
  std::vector<int> in_dist = split.demos;
  in_dist.insert(in_dist.end(), split.test.begin(), split.test.end());
  if (train.size() < 2 || calibration.empty() || in_dist.empty()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "ood: too few episodes (", train.size(), " train, ", calibration.size(),
        " validation, ", in_dist.size(), " test + demos)"));
  }

  OodEvaluation ev;
  ev.train = static_cast<int>(train.size());
  ev.calibration = static_cast<int>(calibration.size());
  ev.in_distribution = static_cast<int>(in_dist.size());
  const RowSet train_rows = Gather(ds, emb, train);
  VTE_ASSIGN_OR_RETURN(ev.fit, FitGaussian(train_rows.mu, dim));
  OodCalibration fit;
  fit.mutable_mean()->Assign(ev.fit.mean.begin(), ev.fit.mean.end());
  fit.mutable_precision()->Assign(ev.fit.precision.begin(),
                                  ev.fit.precision.end());

  const RowSet cal_rows = Gather(ds, emb, calibration);
  const RowSet in_rows = Gather(ds, emb, in_dist);
  std::map<std::string, RowSet> out_rows;
  std::vector<DatasetEmbeddings> out_emb(sets.size());
  for (size_t i = 0; i < sets.size(); ++i) {
    VTE_ASSIGN_OR_RETURN(out_emb[i],
                         EmbedDataset(bundle, sets[i].episodes, batch_size));
    out_rows[sets[i].name] =
        Gather(sets[i].episodes, out_emb[i], AllRows(out_emb[i]));
  }
  std::vector<OodCalibration::Score> kinds = {OodCalibration::MAHALANOBIS,
                                              OodCalibration::PRIOR_KL};
  if (m.encoder() != v1::ModelManifest::SKILL_POOLING)
    kinds.push_back(OodCalibration::ACTION_NLL);
  double best = -1;
  for (OodCalibration::Score kind : kinds) {
    OodCandidate c;
    c.score = kind;
    VTE_ASSIGN_OR_RETURN(c.calibration,
                         ScoreRows(bundle, cal_rows, kind, fit, batch_size));
    VTE_ASSIGN_OR_RETURN(c.in_distribution,
                         ScoreRows(bundle, in_rows, kind, fit, batch_size));
    double sum = 0;
    for (const auto& [name, set_rows] : out_rows) {
      VTE_ASSIGN_OR_RETURN(std::vector<float> out,
                           ScoreRows(bundle, set_rows, kind, fit, batch_size));
      c.auroc[name] = Auroc(c.in_distribution, out);
      sum += c.auroc[name];
      c.out_of_distribution[name] = std::move(out);
    }
    c.mean_auroc = out_rows.empty() ? 0.0 : sum / out_rows.size();
    if (c.mean_auroc > best) {
      best = c.mean_auroc;
      ev.best = static_cast<int>(ev.candidates.size());
    }
    ev.candidates.push_back(std::move(c));
  }
  return ev;
}

absl::StatusOr<vte::v1::OodCalibration> CalibrationFor(const OodEvaluation& ev,
                                                       int index) {
  if (index < 0 || index >= static_cast<int>(ev.candidates.size())) {
    return absl::InvalidArgumentError("ood: no such candidate");
  }
  const OodCandidate& c = ev.candidates[index];
  OodCalibration out;
  out.set_score(c.score);
  if (c.score == OodCalibration::MAHALANOBIS) {
    out.mutable_mean()->Assign(ev.fit.mean.begin(), ev.fit.mean.end());
    out.mutable_precision()->Assign(ev.fit.precision.begin(),
                                    ev.fit.precision.end());
  }
  VTE_RETURN_IF_ERROR(
      SetCalibration(c.calibration, "heads validation split", &out));
  for (const auto& [name, auroc] : c.auroc)
    (*out.mutable_auroc())[name] = auroc;
  return out;
}

}  // namespace vte
