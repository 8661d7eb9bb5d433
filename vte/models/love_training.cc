#include "vte/models/love_training.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "vte/dist/all_reduce_with_grad.h"
#include "vte/dist/data_parallel.h"
#include "vte/dist/exception_message.h"
#include "vte/env/tasks.h"
#include "vte/math/clustering.h"
#include "vte/models/trajectory_batch.h"
#include "vte/nn/compute_threads.h"
#include "vte/plot/plot.h"
#include "vte/train/checkpoint_folder.h"
#include "vte/train/epoch_loop.h"
#include "vte/train/file_ref.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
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
  std::vector<int> order = Rows(n);
  Rng rng(seed ^ (0x10BE'0000'0000'0000ULL + static_cast<uint64_t>(epoch)));
  Shuffle(order, rng);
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

// The curves of a run folder: training loss terms and the selection signal.
std::vector<LossCurve> LoveCurves(const std::string& env_id) {
  LossCurve loss{"train.csv", "loss_curve.svg", "step", {}, {}};
  for (const char* name : {"loss", "recon", "kl_s", "kl_m", "vq", "infocost"})
    loss.series.push_back({name, name});
  loss.chart.title =
      absl::StrCat("LOVE skill extractor on ", env_id, ": training loss terms");
  loss.chart.x_label = "optimiser steps";
  loss.chart.y_label = "loss term (batch mean)";
  LossCurve error{"eval.csv",
                  "clustering_error.svg",
                  "step",
                  {{"held-out clustering error", "clustering_error"}},
                  {}};
  error.chart.title = absl::StrCat(
      "LOVE on ", env_id, ": K-Means clustering error of pooled skill logits");
  error.chart.x_label = "optimiser steps";
  error.chart.y_label = "fraction misassigned";
  error.chart.y_min = 0.0;
  return {loss, error};
}

// The loop of a run: counted in steps, the extractor and its optimiser in
// model.pt.
EpochLoopOptions LoveLoopOptions(const PipelineConfig& config,
                                 const std::string& env_id,
                                 const LoveRunOptions& options,
                                 int64_t steps_per_epoch) {
  const LoveConfig& lc = config.love();
  EpochLoopOptions o;
  o.out_dir = options.out_dir;
  o.label = absl::StrCat("love ", env_id);
  o.steps_per_epoch = steps_per_epoch;
  o.epochs = lc.epochs();
  o.count = EpochLoopOptions::Count::kSteps;
  o.stop_after = options.stop_after_steps;
  o.checkpoint_every = lc.checkpoint_every() > 0
                           ? static_cast<int64_t>(lc.checkpoint_every())
                           : steps_per_epoch;
  o.keep_checkpoints = kKeepCheckpoints;
  o.resume = options.resume;
  o.progress = options.progress;
  o.writer = options.group == nullptr || options.group->is_root();
  o.model_file = "model.pt";
  o.model_key = "love";
  o.config = &config;
  o.logs = {{"train.csv", kTrainColumns}, {"eval.csv", kEvalColumns}};
  o.curves = LoveCurves(env_id);
  return o;
}

// The manifest that travels with love.pt (its file and metrics are added
// when a model is selected).
vte::v1::ModelManifest LoveManifest(const TrajectoryDataset& data,
                                    const PipelineConfig& config,
                                    const std::string& env_id,
                                    const vte::v1::Standardization& stats,
                                    const std::string& dataset_path) {
  vte::v1::ModelManifest manifest;
  manifest.set_name(absl::AsciiStrToLower(env_id.substr(0, env_id.find('-'))));
  manifest.set_env_id(env_id);
  manifest.set_obs_dim(data.attrs.obs_dim);
  manifest.set_act_dim(data.attrs.act_dim);
  for (const auto& n : data.attrs.level_names) manifest.add_level_names(n);
  *manifest.mutable_preprocessing() = config.preprocessing();
  *manifest.mutable_observation_stats() = stats;
  *manifest.mutable_love() = config.love();
  manifest.mutable_provenance()->set_dataset_path(dataset_path);
  if (!dataset_path.empty()) {
    if (auto digest = FileFnv1a64(dataset_path); digest.ok()) {
      manifest.mutable_provenance()->set_dataset_fnv1a64(*digest);
    }
  }
  (*manifest.mutable_provenance()->mutable_seeds())["love"] =
      config.love().seed();
  return manifest;
}

// love.pt, the selected extractor, and its manifest in the run folder.
class SelectedLove {
 public:
  SelectedLove(std::string out_dir, vte::v1::ModelManifest manifest)
      : out_(std::move(out_dir)), manifest_(std::move(manifest)) {}

  // `love` is the selected model, with its selection signal at `step`.
  absl::Status Select(Love& love, double selection, int64_t step) {
    VTE_RETURN_IF_ERROR(SaveLove(love, out_ + "/love.pt"));
    return WriteManifest(selection, step);
  }
  // love.pt as of the checkpoint `dir` (its best.pt).
  absl::Status Restore(const std::string& dir, double selection, int64_t step) {
    VTE_ASSIGN_OR_RETURN(std::string bytes, ReadFile(dir + "/best.pt"));
    VTE_RETURN_IF_ERROR(WriteFileAtomically(out_ + "/love.pt", bytes));
    return WriteManifest(selection, step);
  }
  // love.pt into the checkpoint folder `dir` as best.pt, listed in `state`.
  absl::Status CopyInto(const std::string& dir,
                        LoveTrainingCheckpoint* state) const {
    VTE_ASSIGN_OR_RETURN(std::string bytes, ReadFile(out_ + "/love.pt"));
    VTE_RETURN_IF_ERROR(WriteFileAtomically(dir + "/best.pt", bytes));
    return AddFileDigest(dir, "best.pt", state->mutable_files());
  }

 private:
  absl::Status WriteManifest(double selection, int64_t step) {
    VTE_ASSIGN_OR_RETURN((*manifest_.mutable_files())["love"],
                         ReadFileRef(out_, "love.pt"));
    (*manifest_.mutable_metrics())["love_selection"] = selection;
    (*manifest_.mutable_metrics())["love_best_step"] =
        static_cast<double>(step);
    return WriteTextProto(out_ + "/love_manifest.pbtxt", manifest_);
  }

  const std::string out_;
  vte::v1::ModelManifest manifest_;
};

// What a run carries across checkpoints besides the loop's counters: the
// InfoCost coefficient, the selected model's step and signal, and the
// unfinished train.csv window (sums of its columns and its step count).
struct LoveRunState {
  explicit LoveRunState(const LoveConfig& c) : coef(c.infocost_init()) {}

  void Restore(const LoveTrainingCheckpoint& s) {
    coef = s.infocost_coef();
    if (s.best_step() >= 0) best = s.best_selection();
    best_step = s.best_step();
    last_neg_elbo = s.last_neg_elbo();
    if (s.log_window_sums_size() == static_cast<int>(window.size())) {
      window.assign(s.log_window_sums().begin(), s.log_window_sums().end());
      window_steps = s.log_window_steps();
    }
  }
  void Capture(LoveTrainingCheckpoint* s) const {
    s->set_infocost_coef(coef);
    s->set_best_selection(best_step >= 0 ? best : 0.0);
    s->set_best_step(best_step);
    s->set_last_neg_elbo(last_neg_elbo);
    *s->mutable_log_window_sums() = {window.begin(), window.end()};
    s->set_log_window_steps(window_steps);
  }
  // Adds the train.csv terms of a step (columns 3 .. n-2).
  void Accumulate(const std::vector<double>& terms) {
    for (size_t i = 0; i < terms.size(); ++i) window[3 + i] += terms[i];
    ++window_steps;
  }
  // The train.csv row of the window (its means), which then restarts.
  std::vector<double> TakeRow(const EpochLoopBase& loop, double rate) {
    std::vector<double> row(kTrainColumns.size());
    row[0] = static_cast<double>(loop.step());
    row[1] = static_cast<double>(loop.step()) / loop.steps_per_epoch();
    row[2] = loop.wall_seconds();
    for (size_t i = 3; i + 1 < row.size(); ++i)
      row[i] = window[i] / window_steps;
    row.back() = rate;
    std::fill(window.begin(), window.end(), 0.0);
    window_steps = 0;
    return row;
  }

  double coef;
  double best = std::numeric_limits<double>::infinity();
  int64_t best_step = -1;
  double last_neg_elbo = kNaN;
  std::vector<double> window = std::vector<double>(kTrainColumns.size(), 0.0);
  int64_t window_steps = 0;
};

// The result of a run as the loop and the selection left it.
LoveTrainingResult Summarize(const EpochLoopBase& loop, const LoveRunState& run,
                             const std::string& out, int train, int heldout) {
  LoveTrainingResult result;
  result.model_path = run.best_step >= 0 ? out + "/love.pt" : "";
  result.steps = loop.step();
  result.total_steps = loop.total_steps();
  result.steps_per_epoch = loop.steps_per_epoch();
  result.best_step = run.best_step;
  result.best_selection = run.best_step >= 0 ? run.best : kNaN;
  if (auto t = CsvWriter::Read(out + "/eval.csv"); t.ok() && !t->rows.empty()) {
    result.selection_is_clustering =
        std::isfinite(t->rows.back()[t->Column("clustering_error")]);
  }
  result.stopped_early = loop.stopped();
  result.seconds_per_epoch = loop.seconds_per_epoch();
  result.train_trajectories = train;
  result.heldout_trajectories = heldout;
  return result;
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
  Shuffle(train, rng);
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
  if (auto id = DatasetTaskId(c.env()); !id.ok()) {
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

// Every batch of an epoch must give each rank a trajectory (a rank without
// rows would skip the collectives of the others).
absl::Status CheckShardsHoldRows(int n_train, int batch_size, int world) {
  // the last batch of an epoch holds the remainder (all of them when fewer
  // than a batch)
  const int last = n_train % batch_size;
  const int smallest = last > 0 ? last : batch_size;
  if (smallest >= world) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat("LOVE on ", world, " ranks needs at least ", world,
                   " trajectories in every batch: love.batch_size ", batch_size,
                   " and ", n_train, " training trajectories leave ", smallest,
                   " in the smallest batch of an epoch"));
}

// One batch's loss on this rank's shard of the global batch `views`: the
// terms summed over the ranks (the global batch's on every rank), the total
// to backpropagate in `total`.
absl::StatusOr<LoveLoss> ShardLoss(Love& love, DataParallel& dp,
                                   const std::vector<TrajectoryView>& views,
                                   int obs_dim, int act_dim,
                                   const vte::v1::SequencePreprocessing& pre,
                                   const vte::v1::Standardization& stats,
                                   double temperature, double coef,
                                   at::Generator& gen) {
  if (dp.world_size() == 1) {
    return love->Loss(PackTrajectories(views, obs_dim, act_dim, pre, &stats),
                      temperature, coef, gen);
  }
  const Shard mine =
      ShardOf(static_cast<int64_t>(views.size()), dp.rank(), dp.world_size());
  LoveShard shard;
  for (const TrajectoryView& v : views)
    shard.global_lengths.push_back(PreprocessedLength(v.steps, pre));
  shard.begin = mine.begin;
  shard.world_size = dp.world_size();
  shard.sum = SumOverRanksWithGrad(dp.group());
  const std::vector<TrajectoryView> rows(views.begin() + mine.begin,
                                         views.begin() + mine.end);
  LoveLoss loss;
  try {
    loss = love->Loss(PackTrajectories(rows, obs_dim, act_dim, pre, &stats),
                      temperature, coef, gen, &shard);
  } catch (...) {
    return dp.group()->CollectiveError(
        "LOVE's batch statistics", dist_internal::CurrentExceptionMessage());
  }
  std::vector<double> terms = {
      loss.recon,    loss.kl_z,     loss.kl_s,
      loss.kl_m,     loss.infocost, loss.vq,
      loss.neg_elbo, loss.segments, loss.total.item<double>()};
  VTE_RETURN_IF_ERROR(dp.SumOverRanks(terms));
  LoveLoss global = loss;
  global.recon = terms[0], global.kl_z = terms[1], global.kl_s = terms[2];
  global.kl_m = terms[3], global.infocost = terms[4], global.vq = terms[5];
  global.neg_elbo = terms[6], global.segments = terms[7];
  // the global total's value, the share's gradient x world (DataParallel
  // averages the ranks' gradients)
  global.total = loss.total * static_cast<double>(dp.world_size()) +
                 (terms[8] - dp.world_size() * loss.total.item<double>());
  return global;
}

absl::StatusOr<LoveTrainingResult> TrainLove(const TrajectoryDataset& data,
                                             const PipelineConfig& config,
                                             const LoveRunOptions& options) {
  VTE_RETURN_IF_ERROR(ValidateLoveStage(config));
  VTE_ASSIGN_OR_RETURN(const std::string env_id, DatasetTaskId(config.env()));
  if (data.attrs.env_id != env_id) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the dataset is for ", data.attrs.env_id, ", the config for ", env_id));
  }
  SetComputeThreads(config.torch_threads() > 0 ? config.torch_threads() : 1);
  const LoveConfig& lc = config.love();
  const vte::v1::SequencePreprocessing& pre = config.preprocessing();
  const std::string& out = options.out_dir;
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
  const int64_t steps_per_epoch = BatchesPerEpoch(n_train, lc.batch_size());
  auto every = [&](int v) {
    return v > 0 ? static_cast<int64_t>(v) : steps_per_epoch;
  };
  const int64_t log_every = every(lc.log_every()),
                eval_every = every(lc.eval_every());

  // model, optimiser, noise generator
  torch::manual_seed(lc.seed());
  Love love(obs_dim, act_dim, lc);
  torch::optim::Adam opt(love->parameters(),
                         torch::optim::AdamOptions(lc.lr()).amsgrad(true));
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(lc.seed() + 1);

  // bookkeeping: resume (love.pt and its manifest as of the checkpoint) or
  // start
  SelectedLove selected(
      out, LoveManifest(data, config, env_id, stats, options.dataset_path));
  EpochLoop<LoveTrainingCheckpoint> loop(
      LoveLoopOptions(config, env_id, options, steps_per_epoch), *love, opt,
      gen);
  VTE_RETURN_IF_ERROR(loop.Start());
  VTE_ASSIGN_OR_RETURN(std::unique_ptr<DataParallel> dp,
                       DataParallel::Create(options.group, *love));
  VTE_RETURN_IF_ERROR(
      CheckShardsHoldRows(n_train, lc.batch_size(), dp->world_size()));
  LoveRunState run(lc);
  if (loop.resumed()) {
    run.Restore(loop.state());
    if (run.best_step >= 0 && dp->is_root()) {
      VTE_RETURN_IF_ERROR(
          selected.Restore(loop.resumed_from(), run.best, run.best_step));
    }
  }
  std::vector<int> order;
  int64_t order_epoch = -1;
  double last_eval = kNaN;
  love->train();

  while (loop.Running()) {
    // ALGO: a batch of whole trajectories in this epoch's seeded order
    if (loop.epoch() != order_epoch) {
      order_epoch = loop.epoch();
      order = EpochOrder(n_train, lc.seed(), order_epoch);
    }
    std::vector<TrajectoryView> views;
    for (int i : BatchRows(order, lc.batch_size(), loop.step_in_epoch()))
      views.push_back(train_views[i]);

    // ALGO: one Adam (amsgrad) step at the annealed temperature, clipped
    // (each rank on its shard, the gradient the global batch's)
    const double temperature = Temperature(lc, loop.step());
    opt.zero_grad();
    VTE_ASSIGN_OR_RETURN(
        LoveLoss loss, ShardLoss(love, *dp, views, obs_dim, act_dim, pre, stats,
                                 temperature, run.coef, gen));
    if (!std::isfinite(loss.total.item<double>())) {
      return absl::InternalError(
          absl::StrCat("LOVE loss is not finite at step ", loop.step()));
    }
    VTE_RETURN_IF_ERROR(dp->Backward(loss.total));
    if (lc.grad_clip() > 0)
      torch::nn::utils::clip_grad_norm_(love->parameters(), lc.grad_clip());
    opt.step();
    loop.StepDone();
    run.last_neg_elbo = loss.neg_elbo;

    // ALGO: the InfoCost coefficient rises while the negative ELBO is within
    // the budget C and falls otherwise (a Lagrange-style multiplier)
    run.coef = std::clamp(
        run.coef + lc.infocost_lr() * (lc.elbo_budget() - loss.neg_elbo), 0.0,
        lc.infocost_max());

    // bookkeeping: train.csv row every log_every steps (means since the last)
    run.Accumulate({temperature, run.coef, loss.total.item<double>(),
                    loss.recon, loss.kl_z, loss.kl_s, loss.kl_m, loss.infocost,
                    loss.vq, loss.neg_elbo, loss.segments});
    if (loop.EveryStep(log_every)) {
      VTE_RETURN_IF_ERROR(
          loop.Log("train.csv", run.TakeRow(loop, loop.steps_per_second())));
    }

    // bookkeeping: selection signal, love.pt, early stop
    if (loop.EveryStep(eval_every)) {
      const double error = HeldoutClusteringError(love, data, split.heldout,
                                                  pre, stats, lc.seed() + 17);
      LoveLoss held = HeldoutLoss(love, heldout_views, obs_dim, act_dim, pre,
                                  stats, temperature, gen);
      const bool by_clustering = std::isfinite(error);
      const double selection = by_clustering ? error : held.neg_elbo;
      if (selection < run.best || run.best_step < 0) {
        run.best = selection;
        run.best_step = loop.step();
        if (dp->is_root()) {
          VTE_RETURN_IF_ERROR(selected.Select(love, run.best, run.best_step));
        }
      }
      if (by_clustering && error <= lc.stop_clustering_error()) loop.Stop();
      VTE_RETURN_IF_ERROR(AgreeOnStop(dp->group(), loop));
      last_eval = error;
      const double step = static_cast<double>(loop.step());
      VTE_RETURN_IF_ERROR(loop.Log(
          "eval.csv", {step, step / steps_per_epoch, loop.wall_seconds(), error,
                       held.total.item<double>(), held.recon, held.neg_elbo,
                       held.segments, static_cast<double>(run.best_step)}));
      loop.DrawCurves();
    }

    // bookkeeping: atomic checkpoint, the selected model beside the state
    if (loop.CheckpointDue()) {
      VTE_RETURN_IF_ERROR(loop.Checkpoint(
          [&](const std::string& dir, LoveTrainingCheckpoint* state) {
            run.Capture(state);
            return run.best_step >= 0 ? selected.CopyInto(dir, state)
                                      : absl::OkStatus();
          }));
    }
    loop.Progress(absl::StrFormat(
        "loss %.4g | recon %.4g | kl_m %.3g | vq %.3g | info %.3g x %.2g | "
        "seg %.1f | tau %.2f | held-out err %.3f",
        loss.total.item<double>(), loss.recon, loss.kl_m, loss.vq,
        loss.infocost, run.coef, loss.segments, temperature, last_eval));
  }
  // bookkeeping: the partial log window of an early stop
  if (loop.stopped() && run.window_steps > 0)
    VTE_RETURN_IF_ERROR(loop.Log("train.csv", run.TakeRow(loop, 0.0)));
  loop.Finish(absl::StrFormat("best %.4f at step %lld%s", run.best,
                              static_cast<long long>(run.best_step),
                              loop.stopped() ? " (early stop)" : ""));
  loop.DrawCurves();
  return Summarize(loop, run, out, n_train,
                   static_cast<int>(heldout_views.size()));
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
