#include "vte/models/love_training.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "vte/env/tasks.h"
#include "vte/math/clustering.h"
#include "vte/models/trajectory_batch.h"
#include "vte/nn/compute_threads.h"
#include "vte/nn/module_archive.h"
#include "vte/plot/plot.h"
#include "vte/train/checkpoint_folder.h"
#include "vte/train/file_ref.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/progress.h"
#include "vte/util/proto_text.h"
#include "vte/util/random.h"
#include "vte/util/status_macros.h"
#include "vte/v1/checkpoint.pb.h"

namespace vte {
namespace {

using vte::v1::LoveConfig;
using vte::v1::LoveTrainingCheckpoint;
using vte::v1::PipelineConfig;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kExtractBatch = 64;
constexpr int kKeepCheckpoints = 2;
const std::vector<std::string> kTrainColumns = {
    "step",     "epoch", "wall_seconds", "temperature", "infocost_coef",
    "loss",     "recon", "kl_z",         "kl_s",        "kl_m",
    "infocost", "vq",    "neg_elbo",     "segments",    "steps_per_second"};
const std::vector<std::string> kEvalColumns = {
    "step",         "epoch",         "wall_seconds",     "clustering_error",
    "heldout_loss", "heldout_recon", "heldout_neg_elbo", "heldout_segments",
    "best_step"};

std::vector<TrajectoryView> Views(const TrajectoryDataset& data,
                                  const std::vector<int>& eps) {
  std::vector<TrajectoryView> v;
  v.reserve(eps.size());
  for (int e : eps) {
    v.push_back({data.EpisodeObservations(e), data.EpisodeActions(e),
                 data.episodes[e].length});
  }
  return v;
}

// The trajectory order of `epoch`: a permutation seeded by (seed, epoch), so
// a resumed run needs no generator state for it.
std::vector<int> EpochOrder(int n, uint64_t seed, int64_t epoch) {
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  Rng rng(seed ^ (0x10BE'0000'0000'0000ULL + static_cast<uint64_t>(epoch)));
  for (int i = n - 1; i > 0; --i)
    std::swap(order[i], order[rng.UniformInt(i + 1)]);
  return order;
}

// Gumbel temperature: geometric from start to end over anneal steps.
double Temperature(const LoveConfig& c, int64_t step) {
  if (c.temperature_anneal_steps() <= 0) return c.temperature_start();
  const double f =
      std::min(1.0, static_cast<double>(step) / c.temperature_anneal_steps());
  return c.temperature_start() *
         std::pow(c.temperature_end() / c.temperature_start(), f);
}

// Weights and optimiser moments in one archive.
absl::Status SaveTrainingState(Love& love, torch::optim::Adam& opt,
                               const std::string& path) {
  return SaveModuleAndOptimizer(*love, opt, "love", path);
}

absl::Status LoadTrainingState(Love& love, torch::optim::Adam& opt,
                               const std::string& path) {
  return LoadModuleAndOptimizer(*love, opt, "love", path);
}

// Held-out loss terms in eval mode (deterministic), averaged over batches
// weighted by their valid steps.
LoveLoss HeldoutLoss(Love& love, const std::vector<TrajectoryView>& views,
                     int obs_dim, int act_dim,
                     const vte::v1::SequencePreprocessing& pre,
                     const vte::v1::Standardization& stats, double temperature,
                     at::Generator& gen) {
  torch::NoGradGuard no_grad;
  const bool was_training = love->is_training();
  love->eval();
  LoveLoss sum;
  double weight = 0.0, rows = 0.0, total = 0.0;
  for (size_t i = 0; i < views.size(); i += kExtractBatch) {
    const size_t n = std::min<size_t>(kExtractBatch, views.size() - i);
    auto batch = PackTrajectories(absl::MakeConstSpan(views).subspan(i, n),
                                  obs_dim, act_dim, pre, &stats);
    const double w = batch.mask.sum().item<double>();
    LoveLoss l = love->Loss(batch, temperature, 0.0, gen);
    total += w * l.total.item<double>();
    sum.recon += w * l.recon;
    sum.kl_z += w * l.kl_z;
    sum.kl_s += w * l.kl_s;
    sum.kl_m += w * l.kl_m;
    sum.vq += w * l.vq;
    sum.neg_elbo += w * l.neg_elbo;
    sum.segments += n * l.segments;
    sum.infocost += n * l.infocost;
    weight += w;
    rows += n;
  }
  love->train(was_training);
  sum.total = torch::tensor(weight > 0 ? total / weight : 0.0, torch::kDouble);
  if (weight > 0) {
    for (double* v : {&sum.recon, &sum.kl_z, &sum.kl_s, &sum.kl_m, &sum.vq,
                      &sum.neg_elbo}) {
      *v /= weight;
    }
  }
  if (rows > 0) {
    sum.segments /= rows;
    sum.infocost /= rows;
  }
  return sum;
}

void WritePlots(const std::string& out, const std::string& env_id) {
  if (auto t = CsvWriter::Read(out + "/train.csv");
      t.ok() && !t->rows.empty()) {
    std::vector<Series> series;
    const int step = t->Column("step");
    for (const char* name :
         {"loss", "recon", "kl_s", "kl_m", "vq", "infocost"}) {
      const int c = t->Column(name);
      Series s{name, {}, {}, {}};
      for (const auto& row : t->rows) {
        s.x.push_back(row[step]);
        s.y.push_back(row[c]);
      }
      series.push_back(std::move(s));
    }
    ChartOptions opt;
    opt.title = absl::StrCat("LOVE skill extractor on ", env_id,
                             ": training loss terms");
    opt.x_label = "optimiser steps";
    opt.y_label = "loss term (batch mean)";
    WriteSvg(out + "/loss_curve.svg", LinePlotSvg(series, opt)).IgnoreError();
  }
  if (auto t = CsvWriter::Read(out + "/eval.csv"); t.ok() && !t->rows.empty()) {
    Series s{"held-out clustering error", {}, {}, {}};
    const int step = t->Column("step"), c = t->Column("clustering_error");
    for (const auto& row : t->rows) {
      s.x.push_back(row[step]);
      s.y.push_back(row[c]);
    }
    ChartOptions opt;
    opt.title =
        absl::StrCat("LOVE on ", env_id,
                     ": K-Means clustering error of pooled skill logits");
    opt.x_label = "optimiser steps";
    opt.y_label = "fraction misassigned";
    opt.y_min = 0.0;
    WriteSvg(out + "/clustering_error.svg", LinePlotSvg({s}, opt))
        .IgnoreError();
  }
}

}  // namespace

LoveSplit SplitEpisodes(const TrajectoryDataset& data,
                        const LoveConfig& config) {
  LoveSplit split;
  std::vector<int> train, demos;
  int labelled_demos = 0;
  for (int e = 0; e < data.num_episodes(); ++e) {
    if (data.episodes[e].split == 1) {
      demos.push_back(e);
      if (data.episodes[e].level >= 0) ++labelled_demos;
    } else {
      train.push_back(e);
    }
  }
  if (labelled_demos >= 2) {
    split.train = std::move(train);
    split.heldout = std::move(demos);
    return split;
  }
  // a seeded fraction of the training episodes (demos without labels train)
  train.insert(train.end(), demos.begin(), demos.end());
  std::sort(train.begin(), train.end());
  int held =
      static_cast<int>(std::round(config.heldout_fraction() * train.size()));
  if (train.size() >= 2)
    held = std::clamp(held, 1, static_cast<int>(train.size()) - 1);
  else
    held = 0;
  Rng rng(config.seed() ^ 0x5E1EC7ULL);
  for (int i = static_cast<int>(train.size()) - 1; i > 0; --i) {
    std::swap(train[i], train[rng.UniformInt(i + 1)]);
  }
  split.heldout.assign(train.begin(), train.begin() + held);
  split.train.assign(train.begin() + held, train.end());
  std::sort(split.heldout.begin(), split.heldout.end());
  std::sort(split.train.begin(), split.train.end());
  return split;
}

vte::v1::Standardization ComputeObservationStats(
    const TrajectoryDataset& data, const std::vector<int>& episodes) {
  const int dim = data.attrs.obs_dim;
  std::vector<double> sum(dim, 0.0), sq(dim, 0.0);
  double n = 0.0;
  for (int e : episodes) {
    auto obs = data.EpisodeObservations(e);
    for (size_t i = 0; i < obs.size(); ++i) sum[i % dim] += obs[i];
    n += static_cast<double>(obs.size() / dim);
  }
  vte::v1::Standardization s;
  for (int i = 0; i < dim; ++i)
    s.add_mean(n > 0 ? static_cast<float>(sum[i] / n) : 0.0f);
  for (int e : episodes) {
    auto obs = data.EpisodeObservations(e);
    for (size_t i = 0; i < obs.size(); ++i) {
      const double d = obs[i] - s.mean(i % dim);
      sq[i % dim] += d * d;
    }
  }
  for (int i = 0; i < dim; ++i) {
    const double sd = n > 0 ? std::sqrt(sq[i] / n) : 1.0;
    s.add_std(sd < 1e-6 ? 1.0f : static_cast<float>(sd));
  }
  return s;
}

double HeldoutClusteringError(Love& love, const TrajectoryDataset& data,
                              const std::vector<int>& episodes,
                              const vte::v1::SequencePreprocessing& pre,
                              const vte::v1::Standardization& obs_stats,
                              uint64_t seed) {
  // labels are read here only: model selection, never training
  std::vector<int> labelled, labels;
  for (int e : episodes) {
    if (data.episodes[e].level >= 0) {
      labelled.push_back(e);
      labels.push_back(data.episodes[e].level);
    }
  }
  if (labelled.size() < 2) return kNaN;
  int k = static_cast<int>(data.attrs.level_names.size());
  for (int l : labels) k = std::max(k, l + 1);

  const auto views = Views(data, labelled);
  std::vector<std::vector<double>> pooled;
  for (size_t i = 0; i < views.size(); i += kExtractBatch) {
    const size_t n = std::min<size_t>(kExtractBatch, views.size() - i);
    auto batch = PackTrajectories(absl::MakeConstSpan(views).subspan(i, n),
                                  data.attrs.obs_dim, data.attrs.act_dim, pre,
                                  &obs_stats);
    auto mean = MaskedMean(love->Extract(batch).skill_logits, batch.mask)
                    .to(torch::kDouble)
                    .contiguous();
    const int64_t width = mean.size(1);
    for (int64_t r = 0; r < mean.size(0); ++r) {
      const double* p = mean.data_ptr<double>() + r * width;
      pooled.emplace_back(p, p + width);
    }
  }
  Rng rng(seed);
  KMeansResult km = KMeans(pooled, k, rng);
  return ClusteringError(km.assignment, labels, k);
}

absl::Status ValidateLoveStage(const PipelineConfig& c) {
  if (auto id = CanonicalEnvId(c.env()); !id.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("PipelineConfig.env ", id.status().message()));
  }
  if (c.preprocessing().time_stride() <= 0) {
    return absl::InvalidArgumentError(
        "PipelineConfig.preprocessing.time_stride must be positive");
  }
  if (c.preprocessing().max_steps() < 0) {
    return absl::InvalidArgumentError(
        "PipelineConfig.preprocessing.max_steps must be >= 0 (0: no limit)");
  }
  if (c.torch_threads() < 0) {
    return absl::InvalidArgumentError(
        "PipelineConfig.torch_threads must be >= 0");
  }
  if (!c.has_love())
    return absl::InvalidArgumentError("PipelineConfig.love is missing");
  if (auto s = ValidateLoveConfig(c.love()); !s.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("PipelineConfig.", s.message()));
  }
  return absl::OkStatus();
}

absl::StatusOr<LoveTrainingResult> TrainLove(const TrajectoryDataset& data,
                                             const PipelineConfig& config,
                                             const LoveRunOptions& options) {
  VTE_RETURN_IF_ERROR(ValidateLoveStage(config));
  VTE_ASSIGN_OR_RETURN(const std::string env_id, CanonicalEnvId(config.env()));
  if (data.attrs.env_id != env_id) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the dataset is for ", data.attrs.env_id, ", the config for ", env_id));
  }
  SetComputeThreads(config.torch_threads() > 0 ? config.torch_threads() : 1);
  const LoveConfig& lc = config.love();
  const vte::v1::SequencePreprocessing& pre = config.preprocessing();
  const std::string& out = options.out_dir;
  VTE_RETURN_IF_ERROR(MakeDirectories(out + "/checkpoints"));
  const int obs_dim = data.attrs.obs_dim, act_dim = data.attrs.act_dim;

  // data: split, observation statistics of the training episodes, views
  const LoveSplit split = SplitEpisodes(data, lc);
  if (split.train.empty())
    return absl::InvalidArgumentError("no training episodes");
  const vte::v1::Standardization stats =
      ComputeObservationStats(data, split.train);
  const std::vector<TrajectoryView> train_views = Views(data, split.train);
  const std::vector<TrajectoryView> heldout_views = Views(data, split.heldout);
  const int n_train = static_cast<int>(train_views.size());
  const int64_t steps_per_epoch =
      (n_train + lc.batch_size() - 1) / lc.batch_size();
  const int64_t total_steps = steps_per_epoch * lc.epochs();
  auto every = [&](int v) {
    return v > 0 ? static_cast<int64_t>(v) : steps_per_epoch;
  };
  const int64_t log_every = every(lc.log_every()),
                eval_every = every(lc.eval_every());
  const int64_t checkpoint_every = every(lc.checkpoint_every());

  // model, optimiser, noise generator
  torch::manual_seed(lc.seed());
  Love love(obs_dim, act_dim, lc);
  torch::optim::Adam opt(love->parameters(),
                         torch::optim::AdamOptions(lc.lr()).amsgrad(true));
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(lc.seed() + 1);

  // the manifest that travels with love.pt
  vte::v1::ModelManifest manifest;
  manifest.set_name(absl::AsciiStrToLower(env_id.substr(0, env_id.find('-'))));
  manifest.set_env_id(env_id);
  manifest.set_obs_dim(obs_dim);
  manifest.set_act_dim(act_dim);
  for (const auto& n : data.attrs.level_names) manifest.add_level_names(n);
  *manifest.mutable_preprocessing() = pre;
  *manifest.mutable_observation_stats() = stats;
  *manifest.mutable_love() = lc;
  manifest.mutable_provenance()->set_dataset_path(options.dataset_path);
  if (!options.dataset_path.empty()) {
    if (auto digest = FileFnv1a64(options.dataset_path); digest.ok()) {
      manifest.mutable_provenance()->set_dataset_fnv1a64(*digest);
    }
  }
  (*manifest.mutable_provenance()->mutable_seeds())["love"] = lc.seed();
  auto export_best = [&](double selection, int64_t step) -> absl::Status {
    VTE_ASSIGN_OR_RETURN((*manifest.mutable_files())["love"],
                         ReadFileRef(out, "love.pt"));
    (*manifest.mutable_metrics())["love_selection"] = selection;
    (*manifest.mutable_metrics())["love_best_step"] = static_cast<double>(step);
    return WriteTextProto(out + "/love_manifest.pbtxt", manifest);
  };

  LoveTrainingResult result;
  result.total_steps = total_steps;
  result.steps_per_epoch = steps_per_epoch;
  result.train_trajectories = n_train;
  result.heldout_trajectories = static_cast<int>(heldout_views.size());
  int64_t step = 0, best_step = -1;
  double coef = lc.infocost_init(),
         best = std::numeric_limits<double>::infinity();
  double wall_before = 0.0, last_neg_elbo = kNaN;
  bool stopped = false;

  // bookkeeping: resume or start
  std::vector<double> restored_window;
  int64_t restored_window_steps = 0;
  LoveTrainingCheckpoint state;
  auto latest = NewestValidCheckpoint(out, &state);
  VTE_RETURN_IF_ERROR(RefuseToOverwrite(out, latest.ok(), options.resume));
  if (latest.ok()) {
    VTE_RETURN_IF_ERROR(LoadTrainingState(love, opt, *latest + "/model.pt"));
    SetGeneratorState(gen, state.torch_generator());
    step = state.step();
    coef = state.infocost_coef();
    best = state.best_step() >= 0 ? state.best_selection() : best;
    best_step = state.best_step();
    wall_before = state.wall_seconds();
    stopped = state.stopped();
    last_neg_elbo = state.last_neg_elbo();
    restored_window.assign(state.log_window_sums().begin(),
                           state.log_window_sums().end());
    restored_window_steps = state.log_window_steps();
    // love.pt and its manifest as of that checkpoint
    if (best_step >= 0) {
      VTE_ASSIGN_OR_RETURN(std::string bytes, ReadFile(*latest + "/best.pt"));
      VTE_RETURN_IF_ERROR(WriteFileAtomically(out + "/love.pt", bytes));
      VTE_RETURN_IF_ERROR(export_best(best, best_step));
    }
    VTE_RETURN_IF_ERROR(CsvWriter::TruncateAfter(out + "/train.csv",
                                                 static_cast<double>(step)));
    VTE_RETURN_IF_ERROR(
        CsvWriter::TruncateAfter(out + "/eval.csv", static_cast<double>(step)));
    std::fprintf(stderr, "resuming LOVE on %s from step %lld (%s)\n",
                 env_id.c_str(), static_cast<long long>(step), latest->c_str());
  } else {
    std::string text;
    google::protobuf::TextFormat::PrintToString(config, &text);
    VTE_RETURN_IF_ERROR(WriteFileAtomically(out + "/config.pbtxt", text));
  }
  VTE_ASSIGN_OR_RETURN(auto train_csv,
                       CsvWriter::Open(out + "/train.csv", kTrainColumns));
  VTE_ASSIGN_OR_RETURN(auto eval_csv,
                       CsvWriter::Open(out + "/eval.csv", kEvalColumns));

  const int64_t stop_at =
      options.stop_after_steps >= 0
          ? std::min(total_steps, step + options.stop_after_steps)
          : total_steps;
  ProgressLine progress(absl::StrCat("love ", env_id), total_steps, step);
  const absl::Time started = absl::Now();
  const int64_t first_step = step;
  std::vector<int> order;
  int64_t order_epoch = -1;
  // sums of the train.csv columns since the last row (kept in checkpoints)
  std::vector<double> acc(kTrainColumns.size(), 0.0);
  int64_t acc_steps = 0;
  if (restored_window.size() == acc.size()) {
    acc = restored_window;
    acc_steps = restored_window_steps;
  }
  double last_eval = kNaN;
  love->train();

  while (step < stop_at && !stopped) {
    // ALGO: a batch of whole trajectories in this epoch's seeded order
    const int64_t epoch = step / steps_per_epoch, pos = step % steps_per_epoch;
    if (epoch != order_epoch) {
      order = EpochOrder(n_train, lc.seed(), epoch);
      order_epoch = epoch;
    }
    std::vector<TrajectoryView> views;
    for (int64_t i = pos * lc.batch_size();
         i < std::min<int64_t>(n_train, (pos + 1) * lc.batch_size()); ++i) {
      views.push_back(train_views[order[i]]);
    }
    TrajectoryBatch batch =
        PackTrajectories(views, obs_dim, act_dim, pre, &stats);

    // ALGO: one Adam (amsgrad) step at the annealed temperature, clipped
    const double temperature = Temperature(lc, step);
    opt.zero_grad();
    LoveLoss loss = love->Loss(batch, temperature, coef, gen);
    if (!std::isfinite(loss.total.item<double>())) {
      return absl::InternalError(
          absl::StrCat("LOVE loss is not finite at step ", step));
    }
    loss.total.backward();
    if (lc.grad_clip() > 0)
      torch::nn::utils::clip_grad_norm_(love->parameters(), lc.grad_clip());
    opt.step();
    ++step;
    last_neg_elbo = loss.neg_elbo;

    // ALGO: the InfoCost coefficient rises while the negative ELBO is within
    // the budget C and falls otherwise (a Lagrange-style multiplier)
    coef =
        std::clamp(coef + lc.infocost_lr() * (lc.elbo_budget() - loss.neg_elbo),
                   0.0, lc.infocost_max());

    // bookkeeping: train.csv row every log_every steps (means since the last)
    const double wall =
        wall_before + absl::ToDoubleSeconds(absl::Now() - started);
    const std::vector<double> terms = {0,
                                       0,
                                       0,
                                       temperature,
                                       coef,
                                       loss.total.item<double>(),
                                       loss.recon,
                                       loss.kl_z,
                                       loss.kl_s,
                                       loss.kl_m,
                                       loss.infocost,
                                       loss.vq,
                                       loss.neg_elbo,
                                       loss.segments,
                                       0};
    for (size_t i = 3; i + 1 < terms.size(); ++i) acc[i] += terms[i];
    ++acc_steps;
    const double secs = absl::ToDoubleSeconds(absl::Now() - started);
    const double rate = secs > 0 ? (step - first_step) / secs : 0.0;
    if (step % log_every == 0 || step == total_steps) {
      std::vector<double> row(kTrainColumns.size());
      row[0] = static_cast<double>(step);
      row[1] = static_cast<double>(step) / steps_per_epoch;
      row[2] = wall;
      for (size_t i = 3; i + 1 < row.size(); ++i) row[i] = acc[i] / acc_steps;
      row.back() = rate;
      VTE_RETURN_IF_ERROR(train_csv->Append(row));
      std::fill(acc.begin(), acc.end(), 0.0);
      acc_steps = 0;
    }

    // bookkeeping: selection signal, love.pt, early stop
    if (step % eval_every == 0 || step == total_steps) {
      const double error = HeldoutClusteringError(love, data, split.heldout,
                                                  pre, stats, lc.seed() + 17);
      LoveLoss held = HeldoutLoss(love, heldout_views, obs_dim, act_dim, pre,
                                  stats, temperature, gen);
      const bool by_clustering = std::isfinite(error);
      const double selection = by_clustering ? error : held.neg_elbo;
      if (selection < best || best_step < 0) {
        best = selection;
        best_step = step;
        VTE_RETURN_IF_ERROR(SaveLove(love, out + "/love.pt"));
        VTE_RETURN_IF_ERROR(export_best(best, best_step));
      }
      if (by_clustering && error <= lc.stop_clustering_error()) stopped = true;
      last_eval = error;
      VTE_RETURN_IF_ERROR(eval_csv->Append(
          {static_cast<double>(step),
           static_cast<double>(step) / steps_per_epoch, wall, error,
           held.total.item<double>(), held.recon, held.neg_elbo, held.segments,
           static_cast<double>(best_step)}));
      WritePlots(out, env_id);
    }

    // bookkeeping: atomic checkpoint (a .tmp folder renamed when complete)
    if (step % checkpoint_every == 0 || step == total_steps || stopped) {
      VTE_ASSIGN_OR_RETURN(const std::string tmp_dir,
                           BeginCheckpoint(out, step));
      VTE_RETURN_IF_ERROR(SaveTrainingState(love, opt, tmp_dir + "/model.pt"));
      LoveTrainingCheckpoint ckpt;
      ckpt.set_step(step);
      ckpt.set_torch_generator(GeneratorState(gen));
      ckpt.set_infocost_coef(coef);
      ckpt.set_best_selection(best_step >= 0 ? best : 0.0);
      ckpt.set_best_step(best_step);
      ckpt.set_wall_seconds(wall);
      ckpt.set_stopped(stopped);
      ckpt.set_last_neg_elbo(last_neg_elbo);
      *ckpt.mutable_log_window_sums() = {acc.begin(), acc.end()};
      ckpt.set_log_window_steps(acc_steps);
      VTE_RETURN_IF_ERROR(
          AddFileDigest(tmp_dir, "model.pt", ckpt.mutable_files()));
      if (best_step >= 0) {
        VTE_ASSIGN_OR_RETURN(std::string bytes, ReadFile(out + "/love.pt"));
        VTE_RETURN_IF_ERROR(WriteFileAtomically(tmp_dir + "/best.pt", bytes));
        VTE_RETURN_IF_ERROR(
            AddFileDigest(tmp_dir, "best.pt", ckpt.mutable_files()));
      }
      google::protobuf::TextFormat::PrintToString(config,
                                                  ckpt.mutable_config_text());
      VTE_RETURN_IF_ERROR(
          CommitCheckpoint(out, step, ckpt, kKeepCheckpoints).status());
    }

    if (options.progress) {
      progress.Update(step,
                      absl::StrFormat("loss %.4g | recon %.4g | kl_m %.3g | vq "
                                      "%.3g | info %.3g x %.2g | "
                                      "seg %.1f | tau %.2f | held-out err %.3f",
                                      loss.total.item<double>(), loss.recon,
                                      loss.kl_m, loss.vq, loss.infocost, coef,
                                      loss.segments, temperature, last_eval));
    }
  }
  // bookkeeping: the partial log window of an early stop
  if (stopped && acc_steps > 0) {
    std::vector<double> row(kTrainColumns.size());
    row[0] = static_cast<double>(step);
    row[1] = static_cast<double>(step) / steps_per_epoch;
    row[2] = wall_before + absl::ToDoubleSeconds(absl::Now() - started);
    for (size_t i = 3; i + 1 < row.size(); ++i) row[i] = acc[i] / acc_steps;
    row.back() = 0.0;
    VTE_RETURN_IF_ERROR(train_csv->Append(row));
  }
  if (options.progress) {
    progress.Finish(absl::StrFormat("best %.4f at step %lld%s", best,
                                    static_cast<long long>(best_step),
                                    stopped ? " (early stop)" : ""));
  }
  WritePlots(out, env_id);

  const double secs = absl::ToDoubleSeconds(absl::Now() - started);
  result.steps = step;
  result.best_step = best_step;
  result.best_selection = best_step >= 0 ? best : kNaN;
  result.selection_is_clustering = false;
  if (auto t = CsvWriter::Read(out + "/eval.csv"); t.ok() && !t->rows.empty()) {
    result.selection_is_clustering =
        std::isfinite(t->rows.back()[t->Column("clustering_error")]);
  }
  result.stopped_early = stopped;
  result.model_path = best_step >= 0 ? out + "/love.pt" : "";
  if (step > first_step)
    result.seconds_per_epoch = secs / (step - first_step) * steps_per_epoch;
  return result;
}

absl::StatusOr<TrainedLove> LoadTrainedLove(const std::string& out_dir) {
  TrainedLove t;
  VTE_ASSIGN_OR_RETURN(t.manifest, ReadTextProto<vte::v1::ModelManifest>(
                                       out_dir + "/love_manifest.pbtxt"));
  auto it = t.manifest.files().find("love");
  if (it == t.manifest.files().end()) {
    return absl::InvalidArgumentError(absl::StrCat(
        out_dir, "/love_manifest.pbtxt: files has no \"love\" entry"));
  }
  const std::string path = out_dir + "/" + it->second.path();
  VTE_RETURN_IF_ERROR(
      VerifyFileDigest(path, it->second.size(), it->second.fnv1a64()));
  VTE_ASSIGN_OR_RETURN(
      t.love, LoadLove(path, t.manifest.obs_dim(), t.manifest.act_dim(),
                       t.manifest.love()));
  return t;
}

}  // namespace vte
