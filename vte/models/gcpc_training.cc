#include "vte/models/gcpc_training.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "vte/dist/data_parallel.h"
#include "vte/models/love_training.h"
#include "vte/models/task_action_box.h"
#include "vte/models/training_provenance.h"
#include "vte/models/training_statistics.h"
#include "vte/models/vte_training.h"
#include "vte/nn/compute_threads.h"
#include "vte/nn/module_archive.h"
#include "vte/nn/squashed_gaussian_actor.h"
#include "vte/rl/bc_policy.h"
#include "vte/train/checkpoint_folder.h"
#include "vte/train/epoch_loop.h"
#include "vte/train/file_ref.h"
#include "vte/train/monitor_set.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/random.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

using vte::v1::GcpcConfig;
using vte::v1::GcpcRunConfig;
using vte::v1::GcpcTrainingCheckpoint;
using vte::v1::ModelManifest;
using vte::v1::SequencePreprocessing;
using vte::v1::Standardization;

const std::vector<std::string> kColumns = {
    "epoch",           "step",
    "wall_seconds",    "loss",
    "monitor_mse",     "best_monitor_mse",
    "steps_per_second"};

// ---------------------------------------------------------------------------
// bookkeeping: the loop, the outputs of a finished run

EpochLoopOptions GcpcLoopOptions(const GcpcRunConfig& rc,
                                 const std::string& label,
                                 const GcpcRunOptions& options,
                                 int64_t steps_per_epoch, absl::Time started) {
  const GcpcConfig& config = rc.gcpc();
  EpochLoopOptions o;
  o.out_dir = options.out_dir;
  o.label = label;
  o.steps_per_epoch = steps_per_epoch;
  o.epochs = config.epochs();
  o.stop_after = options.stop_after_epochs;
  o.keep_checkpoints =
      config.keep_checkpoints() > 0 ? config.keep_checkpoints() : 2;
  o.resume = options.resume;
  o.progress = options.progress;
  o.writer = options.group == nullptr || options.group->is_root();
  o.config = &rc;
  o.logs = {{"train.csv", kColumns}};
  LossCurve curve{"train.csv",
                  "loss_curve.svg",
                  "epoch",
                  {{"train MSE (hidden steps)", "loss"},
                   {"monitor MSE (fixed mask)", "monitor_mse"}},
                  {}};
  curve.chart.title = label + ": reconstruction per epoch";
  curve.chart.x_label = "epoch";
  curve.chart.y_label = "MSE";
  o.curves = {curve};
  o.started = started;
  return o;
}

// Mean and standard deviation of the training episodes' returns (std 1 when
// they are all alike: the goal is then only centred).
std::pair<double, double> ReturnStats(const TrajectoryDataset& ds,
                                      const std::vector<int>& train_eps) {
  double mean = 0, sq = 0;
  for (int ep : train_eps) mean += ds.episodes[ep].ret;
  mean /= static_cast<double>(train_eps.size());
  for (int ep : train_eps) sq += std::pow(ds.episodes[ep].ret - mean, 2);
  double sd = std::sqrt(sq / static_cast<double>(train_eps.size()));
  if (!(sd > 1e-6)) sd = 1.0;
  return {mean, sd};
}

// With the encoder frozen: the embeddings of every episode, the conditional
// policy on their z-scores, the weights, embeddings.csv and model.pbtxt.
absl::Status FinishGcpcRun(const GcpcTrainingInputs& in,
                           const GcpcRunOptions& options,
                           const std::string& label, Gcpc& model,
                           const std::vector<int>& train_eps,
                           const Standardization* stats,
                           const EpochLoopBase& loop) {
  const TrajectoryDataset& ds = *in.dataset;
  const GcpcRunConfig& rc = in.config;
  const GcpcConfig& config = rc.gcpc();
  const SequencePreprocessing& pre = rc.preprocessing();
  const std::string& out = options.out_dir;
  // embeddings of every episode, their statistics over training
  const std::vector<int> all_eps = Rows(ds.num_episodes());
  const torch::Tensor e_all = EmbedEpisodes(model, ds, all_eps, pre, stats);
  const ColumnStatistics e_stats = TrainingColumnStatistics(e_all, train_eps);
  const torch::Tensor z = ((e_all - e_stats.mean) / e_stats.std).contiguous();

  // the conditional policy on the frozen, z-scored embeddings
  const double gcpc_seconds = loop.wall_seconds();
  const absl::Time policy_start = absl::Now();
  BcPolicyOptions bc;
  const ActionBox box = TaskActionBox(ds.attrs.env_id, ds.attrs.act_dim);
  bc.action_low = box.low;
  bc.action_high = box.high;
  bc.layers = config.policy_layers();
  bc.hidden = config.policy_hidden();
  bc.lr = config.policy_lr();
  bc.steps = config.policy_steps();
  bc.batch = config.policy_batch();
  bc.seed = config.seed();
  bc.out_dir = out;
  bc.label = label;
  bc.progress = options.progress;
  VTE_ASSIGN_OR_RETURN(SquashedGaussianActor policy,
                       TrainBcPolicy(ds, train_eps, z, stats, bc));
  const double policy_seconds =
      absl::ToDoubleSeconds(absl::Now() - policy_start);

  // weights, embedding table, manifest
  VTE_RETURN_IF_ERROR(SaveGcpc(model, out + "/gcpc.pt"));
  VTE_RETURN_IF_ERROR(
      SaveModuleAtomically(*policy, "GCPC policy", out + "/policy.pt"));
  VTE_RETURN_IF_ERROR(WriteEmbeddingCsv(out + "/embeddings.csv", ds, all_eps,
                                        {{"mu_", e_all}}));
  ModelManifest m;
  m.set_name(rc.env());
  m.set_env_id(ds.attrs.env_id);
  m.set_obs_dim(ds.attrs.obs_dim);
  m.set_act_dim(ds.attrs.act_dim);
  SetManifestActionBox(box, &m);
  for (const auto& n : ds.attrs.level_names) m.add_level_names(n);
  m.set_encoder(config.use_return() ? ModelManifest::GCPC
                                    : ModelManifest::GCPC_NR);
  m.set_embedding_dim(static_cast<int32_t>(model->embedding_dim()));
  *m.mutable_preprocessing() = pre;
  if (stats != nullptr) *m.mutable_observation_stats() = *stats;
  *m.mutable_embedding_stats() = ToStandardization(e_stats);
  *m.mutable_gcpc() = config;
  m.set_act_policy(ModelManifest::BEHAVIOUR_CLONING);
  m.set_act_conditioned_on(v1::ModelManifest::EMBEDDING);
  m.set_act_hidden(config.policy_hidden());
  m.set_act_layers(config.policy_layers());
  VTE_ASSIGN_OR_RETURN((*m.mutable_files())["gcpc"],
                       ReadFileRef(out, "gcpc.pt"));
  VTE_ASSIGN_OR_RETURN((*m.mutable_files())["policy"],
                       ReadFileRef(out, "policy.pt"));
  auto* prov = m.mutable_provenance();
  StampTrainingProvenance(in.dataset_path, options.command_line, prov);
  (*prov->mutable_seeds())["gcpc"] = config.seed();
  (*prov->mutable_stage_seconds())["gcpc"] = gcpc_seconds;
  (*prov->mutable_stage_seconds())["policy"] = policy_seconds;
  VTE_RETURN_IF_ERROR(WriteTextProto(out + "/model.pbtxt", m));
  if (options.progress) {
    std::fprintf(stderr,
                 "wrote %s/gcpc.pt, policy.pt, model.pbtxt, embeddings.csv (%d "
                 "episodes, %lld dims)\n",
                 out.c_str(), ds.num_episodes(),
                 static_cast<long long>(model->embedding_dim()));
  }
  return absl::OkStatus();
}

}  // namespace

GcpcBatch PackEpisodes(const TrajectoryDataset& ds,
                       const std::vector<int>& episodes,
                       const SequencePreprocessing& pre,
                       const Standardization* obs_stats) {
  std::vector<TrajectoryView> views;
  std::vector<float> returns;
  views.reserve(episodes.size());
  for (int ep : episodes) {
    views.push_back({ds.EpisodeObservations(ep), ds.EpisodeActions(ep),
                     ds.episodes[ep].length});
    returns.push_back(static_cast<float>(ds.episodes[ep].ret));
  }
  GcpcBatch out;
  out.batch = PackTrajectories(views, ds.attrs.obs_dim, ds.attrs.act_dim, pre,
                               obs_stats);
  out.returns = torch::tensor(returns);
  return out;
}

torch::Tensor EmbedEpisodes(Gcpc& model, const TrajectoryDataset& ds,
                            const std::vector<int>& episodes,
                            const SequencePreprocessing& pre,
                            const Standardization* obs_stats, int batch_size) {
  const bool was_training = model->is_training();
  model->eval();
  std::vector<torch::Tensor> parts;
  {
    torch::NoGradGuard no_grad;
    for (size_t start = 0; start < episodes.size(); start += batch_size) {
      const std::vector<int> rows(
          episodes.begin() + start,
          episodes.begin() + std::min(episodes.size(), start + batch_size));
      const GcpcBatch b = PackEpisodes(ds, rows, pre, obs_stats);
      parts.push_back(model->Embed(b.batch.obs, b.batch.mask, b.returns));
    }
  }
  model->train(was_training);
  if (parts.empty()) return torch::zeros({0, model->embedding_dim()});
  return torch::cat(parts);
}

absl::Status TrainGcpc(const GcpcTrainingInputs& in,
                       const GcpcRunOptions& options) {
  if (in.dataset == nullptr)
    return absl::InvalidArgumentError("TrainGcpc: no dataset");
  const TrajectoryDataset& ds = *in.dataset;
  const GcpcRunConfig& rc = in.config;
  const GcpcConfig& config = rc.gcpc();
  VTE_RETURN_IF_ERROR(ValidateGcpcConfig(config));
  const SequencePreprocessing& pre = rc.preprocessing();
  if (pre.time_stride() <= 0 || pre.max_steps() <= 0) {
    return absl::InvalidArgumentError(
        "GcpcRunConfig.preprocessing: time_stride and max_steps must be "
        "positive");
  }
  SetComputeThreads(rc.torch_threads() > 0 ? rc.torch_threads() : 1);
  const absl::Time started = absl::Now();
  const std::string label =
      absl::StrCat(config.use_return() ? "gcpc " : "gcpc-nr ", ds.attrs.env_id);

  // data: training episodes (split 0) and the early-stopping monitor set
  std::vector<int> train_eps, held_out_eps;
  for (int i = 0; i < ds.num_episodes(); ++i)
    (ds.episodes[i].split == 0 ? train_eps : held_out_eps).push_back(i);
  if (train_eps.empty())
    return absl::InvalidArgumentError("TrainGcpc: no training episodes");
  const std::vector<int> monitor_eps =
      MonitorEpisodes(train_eps, held_out_eps, config.seed());

  // data: observation and return statistics of the training episodes
  const bool standardize = pre.standardize_observations();
  Standardization obs_stats;
  if (standardize) obs_stats = ComputeObservationStats(ds, train_eps);
  const Standardization* stats = standardize ? &obs_stats : nullptr;
  const auto [ret_mean, ret_std] = ReturnStats(ds, train_eps);
  const GcpcBatch monitor = PackEpisodes(ds, monitor_eps, pre, stats);
  // a fixed mask, so that the monitor MSE is comparable across epochs
  at::Generator monitor_gen =
      at::detail::createCPUGenerator(MonitorDrawSeed(config.seed()));
  const torch::Tensor monitor_visible = GcpcImpl::SampleVisible(
      monitor.batch.mask, config.mask_ratio(), monitor_gen);

  // model and optimiser
  torch::manual_seed(config.seed());
  Gcpc model(config, GcpcDims{ds.attrs.obs_dim, ds.attrs.act_dim});
  model->SetReturnStats(ret_mean, ret_std);
  torch::optim::Adam opt(model->parameters(),
                         torch::optim::AdamOptions(config.lr()));
  Rng rng(config.seed() ^ 0x6C6C'6C6C'6C6C'6C6CULL);
  const int64_t n_train = static_cast<int64_t>(train_eps.size());
  const int64_t batch = config.batch_trajectories();
  const int64_t steps_per_epoch = BatchesPerEpoch(n_train, batch);

  // bookkeeping: resume or start
  EpochLoop<GcpcTrainingCheckpoint> loop(
      GcpcLoopOptions(rc, label, options, steps_per_epoch, started), *model,
      opt);
  VTE_RETURN_IF_ERROR(loop.Start());
  VTE_ASSIGN_OR_RETURN(std::unique_ptr<DataParallel> dp,
                       DataParallel::Create(options.group, *model));
  int calm_epochs = 0;
  double best = std::numeric_limits<double>::infinity();
  if (loop.resumed()) {
    rng.set_state(FromProto(loop.state().rng()));
    best = loop.state().best_monitor_mse();
    calm_epochs = loop.state().calm_epochs();
  }
  if (options.progress) {
    std::fprintf(stderr, "%s: %lld training / %zu monitor episodes; %s\n",
                 label.c_str(), static_cast<long long>(n_train),
                 monitor_eps.size(), DescribeComputeThreads().c_str());
  }
  double last_monitor = std::nan("");

  while (loop.Running()) {
    // ALGO: one epoch over the training trajectories in a fresh random order,
    // each batch with a fresh random mask
    const int64_t epoch = loop.epoch();
    model->train();
    std::vector<int> order = train_eps;
    Shuffle(order, rng);
    double sum_loss = 0;
    for (int64_t s = 0; s < steps_per_epoch; ++s) {
      // ALGO: every rank packs and masks the global batch, trains on its
      // shard; the MSE is a mean over hidden steps, so a shard's weight is
      // its share of them
      const GcpcBatch b =
          PackEpisodes(ds, BatchRows(order, batch, s), pre, stats);
      const auto visible =
          GcpcImpl::SampleVisible(b.batch.mask, config.mask_ratio());
      const Shard mine = ShardOf(b.batch.batch(), dp->rank(), dp->world_size());
      const auto rows = [&](const torch::Tensor& x) {
        return x.narrow(0, mine.begin, mine.size());
      };
      const GcpcLossTerms t = model->Loss(rows(b.batch.obs), rows(b.batch.mask),
                                          rows(visible), rows(b.returns));
      const torch::Tensor hidden = b.batch.mask & visible.logical_not();
      opt.zero_grad();
      const double scale =
          LossScale(rows(hidden).sum().item<int64_t>(),
                    hidden.sum().item<int64_t>(), dp->world_size());
      VTE_RETURN_IF_ERROR(dp->Backward(t.loss * scale));
      if (config.grad_clip() > 0)
        torch::nn::utils::clip_grad_norm_(model->parameters(),
                                          config.grad_clip());
      opt.step();
      loop.StepDone();
      sum_loss += t.loss.item<double>() * scale / dp->world_size();
      loop.Progress(absl::StrFormat("epoch %d | mse %.4g | monitor %.4g",
                                    epoch + 1, t.loss.item<double>(),
                                    last_monitor));
    }
    std::vector<double> sums = {sum_loss};
    VTE_RETURN_IF_ERROR(dp->SumOverRanks(sums));
    sum_loss = sums[0];

    // ALGO: early stopping on the monitor set's reconstruction MSE
    double monitor_mse;
    {
      model->eval();
      torch::NoGradGuard no_grad;
      monitor_mse = model
                        ->Loss(monitor.batch.obs, monitor.batch.mask,
                               monitor_visible, monitor.returns)
                        .loss.item<double>();
    }
    last_monitor = monitor_mse;
    if (monitor_mse < best * (1.0 - config.min_improvement())) {
      calm_epochs = 0;
    } else {
      ++calm_epochs;
    }
    best = std::min(best, monitor_mse);
    if (calm_epochs >= config.patience()) loop.Stop();
    VTE_RETURN_IF_ERROR(AgreeOnStop(dp->group(), loop));

    // bookkeeping: log, plot, checkpoint
    VTE_RETURN_IF_ERROR(loop.Log(
        "train.csv",
        {static_cast<double>(loop.epoch()), static_cast<double>(loop.step()),
         loop.wall_seconds(), sum_loss / steps_per_epoch, monitor_mse, best,
         loop.steps_per_second()}));
    loop.DrawCurves();
    VTE_RETURN_IF_ERROR(
        loop.Checkpoint([&](const std::string&, GcpcTrainingCheckpoint* state) {
          state->set_epoch(static_cast<int32_t>(loop.epoch()));
          ToProto(rng.state(), state->mutable_rng());
          state->set_best_monitor_mse(best);
          state->set_calm_epochs(calm_epochs);
          return absl::OkStatus();
        }));
  }
  loop.Finish(loop.Summary());
  if (!loop.finished()) return absl::OkStatus();  // paused: resumable
  if (!dp->is_root()) return absl::OkStatus();    // rank 0 finishes the run

  // final: the conditional policy, weights, embeddings, manifest
  return FinishGcpcRun(in, options, label, model, train_eps, stats, loop);
}

}  // namespace vte
