#include "vte/models/gcpc_training.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "vte/models/love_training.h"
#include "vte/models/training_statistics.h"
#include "vte/models/vte_training.h"
#include "vte/nn/compute_threads.h"
#include "vte/nn/module_archive.h"
#include "vte/nn/squashed_gaussian_actor.h"
#include "vte/plot/plot.h"
#include "vte/rl/bc_policy.h"
#include "vte/train/checkpoint_folder.h"
#include "vte/train/file_ref.h"
#include "vte/util/build_info.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/progress.h"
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
constexpr uint64_t kMonitorSeedSalt = 0x4D4F'4E49'544F'52ULL;  // "MONITOR"

// ---------------------------------------------------------------------------
// bookkeeping: model + optimiser state, loss curves

absl::Status SaveState(Gcpc& model, torch::optim::Adam& opt,
                       const std::string& path) {
  return SaveModuleAndOptimizer(*model, opt, "model", path);
}

absl::Status LoadState(Gcpc& model, torch::optim::Adam& opt,
                       const std::string& path) {
  return LoadModuleAndOptimizer(*model, opt, "model", path);
}

void WriteCurve(const std::string& csv, const std::string& svg,
                const std::string& x_col,
                const std::vector<std::pair<std::string, std::string>>& cols,
                const std::string& title, const std::string& y_label) {
  auto table = CsvWriter::Read(csv);
  if (!table.ok() || table->rows.empty()) return;
  const int x = table->Column(x_col);
  std::vector<Series> series;
  for (const auto& [name, col] : cols) {
    Series s{name, {}, {}, {}};
    const int c = table->Column(col);
    for (const auto& row : table->rows) {
      s.x.push_back(row[x]);
      s.y.push_back(row[c]);
    }
    series.push_back(std::move(s));
  }
  ChartOptions opt;
  opt.title = title;
  opt.x_label = x_col;
  opt.y_label = y_label;
  WriteSvg(svg, LinePlotSvg(series, opt)).IgnoreError();
}

std::vector<int> Rows(int64_t n) {
  std::vector<int> r(n);
  std::iota(r.begin(), r.end(), 0);
  return r;
}

// Fisher-Yates with the portable generator.
void Shuffle(std::vector<int>& v, Rng& rng) {
  for (size_t i = v.size(); i > 1; --i)
    std::swap(v[i - 1], v[rng.UniformInt(i)]);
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
  const std::string& out = options.out_dir;
  VTE_RETURN_IF_ERROR(MakeDirectories(out + "/checkpoints"));
  const absl::Time started = absl::Now();
  const std::string label =
      absl::StrCat(config.use_return() ? "gcpc " : "gcpc-nr ", ds.attrs.env_id);

  // data: training episodes (split 0) and the early-stopping monitor set
  std::vector<int> train_eps, held_out_eps;
  for (int i = 0; i < ds.num_episodes(); ++i)
    (ds.episodes[i].split == 0 ? train_eps : held_out_eps).push_back(i);
  if (train_eps.empty())
    return absl::InvalidArgumentError("TrainGcpc: no training episodes");
  std::vector<int> monitor_eps = held_out_eps;
  if (monitor_eps.empty()) {
    std::vector<int> pool = train_eps;
    Rng pick(config.seed() ^ kMonitorSeedSalt);
    Shuffle(pool, pick);
    pool.resize(std::max<size_t>(1, pool.size() / 10));
    std::sort(pool.begin(), pool.end());
    monitor_eps = pool;
  }

  // data: observation and return statistics of the training episodes
  const bool standardize = pre.standardize_observations();
  Standardization obs_stats;
  if (standardize) obs_stats = ComputeObservationStats(ds, train_eps);
  const Standardization* stats = standardize ? &obs_stats : nullptr;
  double ret_mean = 0, ret_sq = 0;
  for (int ep : train_eps) ret_mean += ds.episodes[ep].ret;
  ret_mean /= static_cast<double>(train_eps.size());
  for (int ep : train_eps)
    ret_sq += std::pow(ds.episodes[ep].ret - ret_mean, 2);
  double ret_std = std::sqrt(ret_sq / static_cast<double>(train_eps.size()));
  if (!(ret_std > 1e-6)) ret_std = 1.0;  // one return: centre only
  const GcpcBatch monitor = PackEpisodes(ds, monitor_eps, pre, stats);
  // a fixed mask, so that the monitor MSE is comparable across epochs
  at::Generator monitor_gen =
      at::detail::createCPUGenerator(config.seed() ^ (kMonitorSeedSalt + 1));
  const torch::Tensor monitor_visible = GcpcImpl::SampleVisible(
      monitor.batch.mask, config.mask_ratio(), monitor_gen);

  // model and optimiser
  torch::manual_seed(config.seed());
  Gcpc model(config, GcpcDims{ds.attrs.obs_dim, ds.attrs.act_dim});
  model->SetReturnStats(ret_mean, ret_std);
  torch::optim::Adam opt(model->parameters(),
                         torch::optim::AdamOptions(config.lr()));
  Rng rng(config.seed() ^ 0x6C6C'6C6C'6C6C'6C6CULL);
  at::Generator torch_gen = at::detail::getDefaultCPUGenerator();

  const int64_t n_train = static_cast<int64_t>(train_eps.size());
  const int64_t batch = config.batch_trajectories();
  const int64_t steps_per_epoch = (n_train + batch - 1) / batch;
  int epoch = 0, calm_epochs = 0;
  int64_t step = 0;
  bool stopped = false;
  double wall_before = 0, best = std::numeric_limits<double>::infinity();

  // bookkeeping: resume or start
  GcpcTrainingCheckpoint ckpt;
  auto latest = NewestValidCheckpoint(out, &ckpt);
  VTE_RETURN_IF_ERROR(RefuseToOverwrite(out, latest.ok(), options.resume));
  if (latest.ok()) {
    VTE_RETURN_IF_ERROR(LoadState(model, opt, *latest + "/state.pt"));
    rng.set_state(FromProto(ckpt.rng()));
    SetGeneratorState(torch_gen, ckpt.torch_generator());
    epoch = ckpt.epoch();
    step = ckpt.step();
    wall_before = ckpt.wall_seconds();
    best = ckpt.best_monitor_mse();
    calm_epochs = ckpt.calm_epochs();
    stopped = ckpt.stopped();
    VTE_RETURN_IF_ERROR(CsvWriter::TruncateAfter(out + "/train.csv", epoch));
    if (options.progress) {
      std::fprintf(stderr, "resuming %s from epoch %d (%s)\n", label.c_str(),
                   epoch, latest->c_str());
    }
  } else {
    VTE_RETURN_IF_ERROR(WriteTextProto(out + "/config.pbtxt", rc));
  }
  VTE_ASSIGN_OR_RETURN(auto csv, CsvWriter::Open(out + "/train.csv", kColumns));
  if (options.progress) {
    std::fprintf(stderr, "%s: %lld training / %zu monitor episodes; %s\n",
                 label.c_str(), static_cast<long long>(n_train),
                 monitor_eps.size(), DescribeComputeThreads().c_str());
  }

  const int stop_epoch =
      options.stop_after_epochs >= 0
          ? std::min(config.epochs(), epoch + options.stop_after_epochs)
          : config.epochs();
  ProgressLine progress(
      label, static_cast<int64_t>(config.epochs()) * steps_per_epoch, step);
  const absl::Time loop_start = absl::Now();
  const int64_t step_at_start = step;
  double last_monitor = std::nan("");

  while (!stopped && epoch < stop_epoch) {
    // ALGO: one epoch over the training trajectories in a fresh random order,
    // each batch with a fresh random mask
    model->train();
    std::vector<int> order = train_eps;
    Shuffle(order, rng);
    double sum_loss = 0;
    for (int64_t s = 0; s < steps_per_epoch; ++s) {
      const std::vector<int> rows(
          order.begin() + s * batch,
          order.begin() + std::min(n_train, (s + 1) * batch));
      const GcpcBatch b = PackEpisodes(ds, rows, pre, stats);
      const auto visible =
          GcpcImpl::SampleVisible(b.batch.mask, config.mask_ratio());
      const GcpcLossTerms t =
          model->Loss(b.batch.obs, b.batch.mask, visible, b.returns);
      opt.zero_grad();
      t.loss.backward();
      if (config.grad_clip() > 0)
        torch::nn::utils::clip_grad_norm_(model->parameters(),
                                          config.grad_clip());
      opt.step();
      ++step;
      sum_loss += t.loss.item<double>();
      if (options.progress) {
        progress.Update(
            step,
            absl::StrFormat("epoch %d | mse %.4g | monitor %.4g", epoch + 1,
                            t.loss.item<double>(), last_monitor));
      }
    }
    ++epoch;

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
    stopped = calm_epochs >= config.patience();

    // bookkeeping: log, plot
    const double secs = absl::ToDoubleSeconds(absl::Now() - loop_start);
    const double wall =
        wall_before + absl::ToDoubleSeconds(absl::Now() - started);
    VTE_RETURN_IF_ERROR(
        csv->Append({static_cast<double>(epoch), static_cast<double>(step),
                     wall, sum_loss / steps_per_epoch, monitor_mse, best,
                     secs > 0 ? (step - step_at_start) / secs : 0.0}));
    WriteCurve(out + "/train.csv", out + "/loss_curve.svg", "epoch",
               {{"train MSE (hidden steps)", "loss"},
                {"monitor MSE (fixed mask)", "monitor_mse"}},
               label + ": reconstruction per epoch", "MSE");

    // bookkeeping: atomic checkpoint
    VTE_ASSIGN_OR_RETURN(const std::string tmp, BeginCheckpoint(out, epoch));
    VTE_RETURN_IF_ERROR(SaveState(model, opt, tmp + "/state.pt"));
    GcpcTrainingCheckpoint next;
    next.set_epoch(epoch);
    next.set_step(step);
    ToProto(rng.state(), next.mutable_rng());
    next.set_torch_generator(GeneratorState(torch_gen));
    next.set_wall_seconds(wall);
    next.set_best_monitor_mse(best);
    next.set_calm_epochs(calm_epochs);
    next.set_stopped(stopped);
    VTE_RETURN_IF_ERROR(AddFileDigest(tmp, "state.pt", next.mutable_files()));
    google::protobuf::TextFormat::PrintToString(rc, next.mutable_config_text());
    VTE_RETURN_IF_ERROR(CommitCheckpoint(out, epoch, next,
                                         config.keep_checkpoints() > 0
                                             ? config.keep_checkpoints()
                                             : 2)
                            .status());
  }
  if (!stopped && epoch < config.epochs()) {
    if (options.progress)
      progress.Finish(absl::StrFormat("paused after epoch %d", epoch));
    return absl::OkStatus();  // stop_after_epochs: resumable, not finished
  }
  if (options.progress) {
    progress.Finish(absl::StrFormat("%s after epoch %d",
                                    stopped ? "early stop" : "done", epoch));
  }

  // final: embeddings of every episode, their statistics over training
  const std::vector<int> all_eps = Rows(ds.num_episodes());
  const torch::Tensor e_all = EmbedEpisodes(model, ds, all_eps, pre, stats);
  const ColumnStatistics e_stats = TrainingColumnStatistics(e_all, train_eps);
  const torch::Tensor z = ((e_all - e_stats.mean) / e_stats.std).contiguous();

  // final: the conditional policy on the frozen, z-scored embeddings
  const absl::Time policy_start = absl::Now();
  BcPolicyOptions bc;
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

  // final: weights, embedding table, manifest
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
  for (const auto& n : ds.attrs.level_names) m.add_level_names(n);
  m.set_encoder(config.use_return() ? ModelManifest::GCPC
                                    : ModelManifest::GCPC_NR);
  m.set_embedding_dim(static_cast<int32_t>(model->embedding_dim()));
  *m.mutable_preprocessing() = pre;
  if (standardize) *m.mutable_observation_stats() = obs_stats;
  *m.mutable_embedding_stats() = ToStandardization(e_stats);
  *m.mutable_gcpc() = config;
  m.set_act_policy(ModelManifest::BEHAVIOUR_CLONING);
  m.set_act_conditioning("embedding");
  m.set_act_hidden(config.policy_hidden());
  m.set_act_layers(config.policy_layers());
  VTE_ASSIGN_OR_RETURN((*m.mutable_files())["gcpc"],
                       ReadFileRef(out, "gcpc.pt"));
  VTE_ASSIGN_OR_RETURN((*m.mutable_files())["policy"],
                       ReadFileRef(out, "policy.pt"));
  auto* prov = m.mutable_provenance();
  prov->set_dataset_path(in.dataset_path);
  if (!in.dataset_path.empty()) {
    if (auto digest = FileFnv1a64(in.dataset_path); digest.ok())
      prov->set_dataset_fnv1a64(*digest);
  }
  prov->set_git_commit(GitCommit());
  prov->set_created(UtcNowIso8601());
  prov->set_command_line(options.command_line);
  (*prov->mutable_seeds())["gcpc"] = config.seed();
  (*prov->mutable_stage_seconds())["gcpc"] =
      wall_before + absl::ToDoubleSeconds(policy_start - started);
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

}  // namespace vte
