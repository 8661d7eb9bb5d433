#include "vte/models/vte_training.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "vte/dist/data_parallel.h"
#include "vte/models/love_training.h"
#include "vte/models/task_action_box.h"
#include "vte/models/training_provenance.h"
#include "vte/models/training_statistics.h"
#include "vte/nn/compute_threads.h"
#include "vte/train/checkpoint_folder.h"
#include "vte/train/epoch_loop.h"
#include "vte/train/file_ref.h"
#include "vte/train/monitor_set.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/random.h"
#include "vte/util/status_macros.h"
#include "vte/v1/checkpoint.pb.h"

namespace vte {
namespace {

using vte::v1::ModelManifest;
using vte::v1::PipelineConfig;
using vte::v1::SequencePreprocessing;
using vte::v1::Standardization;
using vte::v1::VteConfig;
using vte::v1::VteTrainingCheckpoint;

const std::vector<std::string> kColumns = {
    "epoch",  "step",      "wall_seconds",  "loss",
    "bc",     "kl",        "val_loss",      "val_bc",
    "val_kl", "mu_change", "posterior_std", "steps_per_second"};

// ---------------------------------------------------------------------------
// data: decoder transitions

// Standardises observations like the encoder input (identity without stats).
struct ObsTransform {
  std::vector<float> shift, scale;
  ObsTransform(int obs_dim, const Standardization* stats)
      : shift(obs_dim, 0.0f), scale(obs_dim, 1.0f) {
    if (stats == nullptr) return;
    for (int i = 0; i < obs_dim; ++i) {
      if (i < stats->mean_size()) shift[i] = stats->mean(i);
      if (i < stats->std_size() && stats->std(i) > 0)
        scale[i] = 1.0f / stats->std(i);
    }
  }
};

// K uniformly drawn raw steps of each episode: obs [B, K, obs_dim], act
// [B, K, act_dim].
std::pair<torch::Tensor, torch::Tensor> SampleTransitions(
    const TrajectoryDataset& ds, const std::vector<int>& episodes, int64_t k,
    const ObsTransform& tf, Rng& rng) {
  const int64_t b = static_cast<int64_t>(episodes.size());
  const int od = ds.attrs.obs_dim, ad = ds.attrs.act_dim;
  auto obs = torch::empty({b, k, od});
  auto act = torch::empty({b, k, ad});
  float* po = obs.data_ptr<float>();
  float* pa = act.data_ptr<float>();
  for (int64_t i = 0; i < b; ++i) {
    const int ep = episodes[i];
    const auto eo = ds.EpisodeObservations(ep);
    const auto ea = ds.EpisodeActions(ep);
    const uint64_t len = static_cast<uint64_t>(ds.episodes[ep].length);
    for (int64_t j = 0; j < k; ++j) {
      const uint64_t t = rng.UniformInt(len);
      float* o = po + (i * k + j) * od;
      for (int d = 0; d < od; ++d)
        o[d] = (eo[t * od + d] - tf.shift[d]) * tf.scale[d];
      std::memcpy(pa + (i * k + j) * ad, ea.data() + t * ad,
                  ad * sizeof(float));
    }
  }
  return {obs, act};
}

// ---------------------------------------------------------------------------
// bookkeeping: the loop, the outputs of a finished run

// The loss terms and the monitor set's mu change per epoch.
std::vector<LossCurve> VteCurves(const std::string& label) {
  LossCurve loss{"train.csv",
                 "loss_curve.svg",
                 "epoch",
                 {{"train BC (-log p)", "bc"},
                  {"train KL", "kl"},
                  {"monitor BC (e = mu)", "val_bc"},
                  {"monitor KL", "val_kl"}},
                 {}};
  loss.chart.title = absl::StrCat(label, ": loss terms per epoch");
  loss.chart.x_label = "epoch";
  loss.chart.y_label = "loss";
  LossCurve mu{
      "train.csv", "mu_change.svg", "epoch", {{"mu change", "mu_change"}}, {}};
  mu.chart.title = absl::StrCat(
      label, ": mean |change| of the monitor set's posterior means");
  mu.chart.x_label = "epoch";
  mu.chart.y_label = "mu change";
  mu.chart.height = 300;
  return {loss, mu};
}

// The rows of a batch that a rank's shard holds.
std::vector<int> RowsOf(const std::vector<int>& rows, const Shard& shard) {
  return {rows.begin() + shard.begin, rows.begin() + shard.end};
}

EpochLoopOptions VteLoopOptions(const PipelineConfig& pc,
                                const std::string& env_id,
                                const VteRunOptions& options,
                                int64_t steps_per_epoch, absl::Time started) {
  const std::string label = absl::StrCat(
      pc.vte().input() == VteConfig::SKILL_LOGITS ? "vte " : "vte-mlp ",
      env_id);
  EpochLoopOptions o;
  o.out_dir = options.out_dir;
  o.label = label;
  o.steps_per_epoch = steps_per_epoch;
  o.epochs = pc.vte().epochs();
  o.stop_after = options.stop_after_epochs;
  o.keep_checkpoints =
      pc.vte().keep_checkpoints() > 0 ? pc.vte().keep_checkpoints() : 2;
  o.resume = options.resume;
  o.progress = options.progress;
  o.writer = options.group == nullptr || options.group->is_root();
  o.config = &pc;
  o.logs = {{"train.csv", kColumns}};
  o.curves = VteCurves(label);
  o.started = started;
  return o;
}

// The final weights, embedding tables and manifest of a finished run.
absl::Status FinishVteRun(const VteTrainingInputs& in,
                          const VteRunOptions& options, Vte& model,
                          const FeatureCache& cache,
                          const std::vector<int>& train_eps,
                          const Standardization* stats,
                          const EpochLoopBase& loop) {
  const TrajectoryDataset& ds = *in.dataset;
  const PipelineConfig& pc = in.config;
  const VteConfig& config = pc.vte();
  const std::string& out = options.out_dir;
  // posterior means of every episode, their statistics over training
  auto [mu_all, logvar_all] = EmbedCached(model, cache);
  const ColumnStatistics mu_stats = TrainingColumnStatistics(mu_all, train_eps);
  ModelManifest manifest;
  manifest.set_name(pc.env());
  manifest.set_env_id(ds.attrs.env_id);
  manifest.set_obs_dim(ds.attrs.obs_dim);
  manifest.set_act_dim(ds.attrs.act_dim);
  SetManifestActionBox(TaskActionBox(ds.attrs.env_id, ds.attrs.act_dim),
                       &manifest);
  for (const auto& n : ds.attrs.level_names) manifest.add_level_names(n);
  manifest.set_encoder(config.input() == VteConfig::SKILL_LOGITS
                           ? ModelManifest::VTE
                           : ModelManifest::VTE_MLP);
  manifest.set_embedding_dim(config.embedding_dim());
  *manifest.mutable_preprocessing() = pc.preprocessing();
  if (stats != nullptr) *manifest.mutable_observation_stats() = *stats;
  *manifest.mutable_embedding_stats() = ToStandardization(mu_stats);
  *manifest.mutable_vte() = config;
  if (pc.has_love()) *manifest.mutable_love() = pc.love();
  if (config.input() == VteConfig::SKILL_LOGITS)
    manifest.mutable_love()->set_num_skills(in.dims.num_skills);
  manifest.set_act_policy(ModelManifest::VTE_DECODER);
  manifest.set_act_conditioned_on(v1::ModelManifest::EMBEDDING);
  manifest.set_act_hidden(config.decoder_hidden());
  manifest.set_act_layers(config.decoder_layers());

  // weights, embedding tables, provenance
  VTE_RETURN_IF_ERROR(SaveVte(model, out + "/vte.pt"));
  VTE_ASSIGN_OR_RETURN((*manifest.mutable_files())["vte"],
                       ReadFileRef(out, "vte.pt"));
  if (config.input() == VteConfig::SKILL_LOGITS && !in.love_path.empty()) {
    vte::v1::FileRef love;
    love.set_path(in.love_path);
    if (auto bytes = ReadFile(in.love_path); bytes.ok()) {
      love.set_size(static_cast<int64_t>(bytes->size()));
      love.set_fnv1a64(Fnv1a64(*bytes));
    }
    (*manifest.mutable_files())["love"] = love;
  }
  const std::vector<int> all_eps = Rows(ds.num_episodes());
  VTE_RETURN_IF_ERROR(
      WriteEmbeddingCsv(out + "/embeddings.csv", ds, all_eps,
                        {{"mu_", mu_all}, {"logvar_", logvar_all}}));
  if (config.input() == VteConfig::SKILL_LOGITS) {
    std::vector<torch::Tensor> pooled;
    for (const auto& f : cache.features) {
      pooled.push_back(f.index({torch::indexing::Slice(),
                                torch::indexing::Slice(0, in.dims.num_skills)})
                           .mean(0));
    }
    VTE_RETURN_IF_ERROR(WriteEmbeddingCsv(out + "/skill_pooling.csv", ds,
                                          all_eps,
                                          {{"e_", torch::stack(pooled)}}));
  }
  auto* prov = manifest.mutable_provenance();
  StampTrainingProvenance(in.dataset_path, options.command_line, prov);
  (*prov->mutable_seeds())["vte"] = config.seed();
  (*prov->mutable_stage_seconds())["vte"] = loop.wall_seconds();
  VTE_RETURN_IF_ERROR(WriteTextProto(out + "/model.pbtxt", manifest));
  if (options.progress) {
    std::fprintf(stderr,
                 "wrote %s/vte.pt, model.pbtxt, embeddings.csv (%d episodes)\n",
                 out.c_str(), ds.num_episodes());
  }
  return absl::OkStatus();
}

// The checks of TrainVte's inputs; InvalidArgument naming the problem.
absl::Status CheckVteInputs(const VteTrainingInputs& in) {
  if (in.dataset == nullptr)
    return absl::InvalidArgumentError("TrainVte: no dataset");
  if (!in.features)
    return absl::InvalidArgumentError("TrainVte: no feature function");
  VTE_RETURN_IF_ERROR(ValidateVteConfig(in.config.vte()));
  const TrajectoryDataset& ds = *in.dataset;
  if (in.dims.obs_dim != ds.attrs.obs_dim ||
      in.dims.act_dim != ds.attrs.act_dim) {
    return absl::InvalidArgumentError(
        absl::StrCat("TrainVte: dims ", in.dims.obs_dim, "/", in.dims.act_dim,
                     " do not match the dataset's ", ds.attrs.obs_dim, "/",
                     ds.attrs.act_dim));
  }
  return absl::OkStatus();
}

}  // namespace

// ---------------------------------------------------------------------------
// public helpers

absl::Status WriteEmbeddingCsv(
    const std::string& path, const TrajectoryDataset& ds,
    const std::vector<int>& episodes,
    const std::vector<std::pair<std::string, torch::Tensor>>& blocks) {
  std::string text = "episode,level,split,return,length";
  for (const auto& [prefix, t] : blocks) {
    for (int64_t d = 0; d < t.size(1); ++d)
      absl::StrAppend(&text, ",", prefix, d);
  }
  text += "\n";
  for (size_t i = 0; i < episodes.size(); ++i) {
    const EpisodeInfo& e = ds.episodes[episodes[i]];
    absl::StrAppend(&text, episodes[i], ",", e.level, ",",
                    static_cast<int>(e.split), ",",
                    absl::StrFormat("%.17g", e.ret), ",", e.length);
    for (const auto& [prefix, t] : blocks) {
      const auto row = t[static_cast<int64_t>(i)].contiguous();
      const float* p = row.data_ptr<float>();
      for (int64_t d = 0; d < t.size(1); ++d)
        absl::StrAppend(&text, ",", absl::StrFormat("%.9g", p[d]));
    }
    text += "\n";
  }
  return WriteFileAtomically(path, text);
}

absl::StatusOr<FeatureCache> ComputeFeatures(const TrajectoryDataset& ds,
                                             const std::vector<int>& episodes,
                                             const SequencePreprocessing& pre,
                                             const Standardization* obs_stats,
                                             const FeatureFn& fn,
                                             int batch_size) {
  FeatureCache cache;
  cache.episodes = episodes;
  cache.features.resize(episodes.size());
  // similar lengths together: less padding per batch
  std::vector<int> order = Rows(static_cast<int64_t>(episodes.size()));
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return ds.episodes[episodes[a]].length > ds.episodes[episodes[b]].length;
  });
  c10::InferenceMode guard;
  for (size_t start = 0; start < order.size(); start += batch_size) {
    const size_t end = std::min(order.size(), start + batch_size);
    std::vector<TrajectoryView> views;
    for (size_t i = start; i < end; ++i) {
      const int ep = episodes[order[i]];
      views.push_back({ds.EpisodeObservations(ep), ds.EpisodeActions(ep),
                       ds.episodes[ep].length});
    }
    const TrajectoryBatch batch = PackTrajectories(
        views, ds.attrs.obs_dim, ds.attrs.act_dim, pre, obs_stats);
    auto features = fn(batch);
    if (!features.ok()) return features.status();
    if (features->dim() != 3 || features->size(0) != batch.batch() ||
        features->size(1) != batch.steps()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "feature function returned shape ", c10::str(features->sizes()),
          " for a batch of ", batch.batch(), " x ", batch.steps(), " steps"));
    }
    cache.feature_dim = features->size(2);
    const auto lengths = batch.lengths;
    for (size_t i = start; i < end; ++i) {
      const int64_t row = static_cast<int64_t>(i - start);
      const int64_t len = lengths[row].item<int64_t>();
      cache.features[order[i]] =
          features->index({row, torch::indexing::Slice(0, len)}).clone();
    }
  }
  return cache;
}

std::pair<torch::Tensor, torch::Tensor> PadFeatures(
    const FeatureCache& cache, const std::vector<int>& rows) {
  const int64_t b = static_cast<int64_t>(rows.size());
  int64_t longest = 0;
  for (int r : rows) longest = std::max(longest, cache.features[r].size(0));
  auto features = torch::zeros({b, longest, cache.feature_dim});
  auto mask = torch::zeros({b, longest}, torch::kBool);
  using torch::indexing::Slice;
  for (int64_t i = 0; i < b; ++i) {
    const auto& f = cache.features[rows[i]];
    features.index_put_({i, Slice(0, f.size(0))}, f);
    mask.index_put_({i, Slice(0, f.size(0))}, true);
  }
  return {features, mask};
}

std::pair<torch::Tensor, torch::Tensor> EmbedCached(Vte& model,
                                                    const FeatureCache& cache,
                                                    int batch_size) {
  const bool was_training = model->is_training();
  model->eval();
  std::vector<torch::Tensor> mus, logvars;
  {
    torch::NoGradGuard no_grad;
    const int64_t n = static_cast<int64_t>(cache.features.size());
    for (int64_t start = 0; start < n; start += batch_size) {
      std::vector<int> rows;
      for (int64_t i = start; i < std::min(n, start + batch_size); ++i)
        rows.push_back(static_cast<int>(i));
      auto [f, m] = PadFeatures(cache, rows);
      const VtePosterior q = model->Encode(f, m);
      mus.push_back(q.mu);
      logvars.push_back(q.logvar);
    }
  }
  model->train(was_training);
  if (mus.empty()) {
    return {torch::zeros({0, model->embedding_dim()}),
            torch::zeros({0, model->embedding_dim()})};
  }
  return {torch::cat(mus), torch::cat(logvars)};
}

// ---------------------------------------------------------------------------
// the training loop

namespace {

// The features of every dataset episode (cache rows are episode indices),
// checked against the width the config's input needs.
absl::StatusOr<FeatureCache> CacheFeatures(const VteTrainingInputs& in,
                                           const Standardization* stats,
                                           bool progress) {
  const TrajectoryDataset& ds = *in.dataset;
  const VteConfig& config = in.config.vte();
  const absl::Time start = absl::Now();
  VTE_ASSIGN_OR_RETURN(
      FeatureCache cache,
      ComputeFeatures(ds, Rows(ds.num_episodes()), in.config.preprocessing(),
                      stats, in.features));
  if (cache.feature_dim != VteFeatureDim(config, in.dims)) {
    return absl::InvalidArgumentError(
        absl::StrCat("TrainVte: features have ", cache.feature_dim,
                     " columns, the ", VteConfig::Input_Name(config.input()),
                     " input needs ", VteFeatureDim(config, in.dims)));
  }
  if (progress) {
    std::fprintf(
        stderr, "cached features of %d episodes (%lld columns) in %.1f s; %s\n",
        ds.num_episodes(), static_cast<long long>(cache.feature_dim),
        absl::ToDoubleSeconds(absl::Now() - start),
        DescribeComputeThreads().c_str());
  }
  return cache;
}

// The cached rows `rows` of `cache`.
FeatureCache SubCache(const FeatureCache& cache, const std::vector<int>& rows) {
  FeatureCache sub;
  sub.feature_dim = cache.feature_dim;
  for (int r : rows) {
    sub.episodes.push_back(cache.episodes[r]);
    sub.features.push_back(cache.features[r]);
  }
  return sub;
}

}  // namespace

absl::Status TrainVte(const VteTrainingInputs& in,
                      const VteRunOptions& options) {
  VTE_RETURN_IF_ERROR(CheckVteInputs(in));
  const TrajectoryDataset& ds = *in.dataset;
  const PipelineConfig& pc = in.config;
  const VteConfig& config = pc.vte();
  SetComputeThreads(pc.torch_threads() > 0 ? pc.torch_threads() : 1);
  const absl::Time started = absl::Now();

  // data: training episodes (split 0) and the early-stopping monitor set
  std::vector<int> train_eps, held_out_eps;
  for (int i = 0; i < ds.num_episodes(); ++i) {
    (ds.episodes[i].split == 0 ? train_eps : held_out_eps).push_back(i);
  }
  if (train_eps.empty())
    return absl::InvalidArgumentError("TrainVte: no training episodes");
  const std::vector<int> monitor_eps =
      MonitorEpisodes(train_eps, held_out_eps, config.seed());

  // data: observation statistics and the cached features of every episode
  const bool standardize = pc.preprocessing().standardize_observations();
  Standardization obs_stats = in.obs_stats;
  if (standardize && obs_stats.mean_size() == 0)
    obs_stats = ComputeObservationStats(ds, train_eps);
  const Standardization* stats = standardize ? &obs_stats : nullptr;
  const ObsTransform transform(ds.attrs.obs_dim, stats);
  VTE_ASSIGN_OR_RETURN(const FeatureCache cache,
                       CacheFeatures(in, stats, options.progress));
  const FeatureCache monitor_cache = SubCache(cache, monitor_eps);
  // fixed monitor transitions, so the monitor loss is comparable across epochs
  Rng monitor_rng(MonitorDrawSeed(config.seed()));
  const auto [monitor_obs, monitor_act] =
      SampleTransitions(ds, monitor_eps, config.transitions_per_trajectory(),
                        transform, monitor_rng);

  // model and optimiser
  torch::manual_seed(config.seed());
  Vte model(config, in.dims);
  // the decoder's actions live in the task's box
  const ActionBox box =
      TaskActionBox(in.dataset->attrs.env_id, in.dataset->attrs.act_dim);
  model->decoder()->SetActionBox(box.low, box.high);
  torch::optim::Adam opt(model->parameters(),
                         torch::optim::AdamOptions(config.lr()));
  Rng rng(config.seed() ^ 0x7E7E'7E7E'7E7E'7E7EULL);
  const int64_t batch = config.batch_trajectories();
  const int64_t steps_per_epoch = BatchesPerEpoch(train_eps.size(), batch);

  // bookkeeping: resume or start
  EpochLoop<VteTrainingCheckpoint> loop(
      VteLoopOptions(pc, ds.attrs.env_id, options, steps_per_epoch, started),
      *model, opt);
  VTE_RETURN_IF_ERROR(loop.Start());
  VTE_ASSIGN_OR_RETURN(std::unique_ptr<DataParallel> dp,
                       DataParallel::Create(options.group, *model));
  std::vector<float> prev_mu;
  int calm_epochs = 0;
  if (loop.resumed()) {
    rng.set_state(FromProto(loop.state().rng()));
    prev_mu.assign(loop.state().monitor_mu().begin(),
                   loop.state().monitor_mu().end());
    calm_epochs = loop.state().calm_epochs();
  }
  double last_change = std::nan("");

  while (loop.Running()) {
    // ALGO: one epoch over the training trajectories in a fresh random order
    const int64_t epoch = loop.epoch();
    model->train();
    std::vector<int> order = train_eps;
    Shuffle(order, rng);
    double sum_loss = 0, sum_bc = 0, sum_kl = 0;
    for (int64_t s = 0; s < steps_per_epoch; ++s) {
      // ALGO: every rank draws the global batch, trains on its shard
      const std::vector<int> rows = BatchRows(order, batch, s);
      const auto global = static_cast<int64_t>(rows.size());
      const Shard mine = ShardOf(global, dp->rank(), dp->world_size());
      auto [features, mask] = PadFeatures(cache, RowsOf(rows, mine));
      auto [obs, act] = SampleTransitions(
          ds, rows, config.transitions_per_trajectory(), transform, rng);
      const VteLossTerms t =
          model->Loss(features, mask, obs.narrow(0, mine.begin, mine.size()),
                      act.narrow(0, mine.begin, mine.size()), /*sample=*/true,
                      mine.begin, global);
      opt.zero_grad();
      VTE_RETURN_IF_ERROR(dp->Backward(
          t.loss * LossScale(mine.size(), global, dp->world_size())));
      opt.step();
      loop.StepDone();
      // the log's epoch means are the global batch's: each rank adds its
      // share (x 1.0 in one process)
      const double share =
          LossScale(mine.size(), global, dp->world_size()) / dp->world_size();
      sum_loss += t.loss.item<double>() * share;
      sum_bc += t.bc.item<double>() * share;
      sum_kl += t.kl.item<double>() * share;
      loop.Progress(absl::StrFormat(
          "epoch %d | loss %.4g bc %.4g kl %.4g | mu change %.3g", epoch + 1,
          t.loss.item<double>(), t.bc.item<double>(), t.kl.item<double>(),
          last_change));
    }

    std::vector<double> sums = {sum_loss, sum_bc, sum_kl};
    VTE_RETURN_IF_ERROR(dp->SumOverRanks(sums));
    sum_loss = sums[0], sum_bc = sums[1], sum_kl = sums[2];

    // ALGO: early stopping once the monitor set's posterior means stop moving
    VteLossTerms val;
    {
      model->eval();
      torch::NoGradGuard no_grad;
      auto [f, m] =
          PadFeatures(monitor_cache, Rows(monitor_cache.features.size()));
      val = model->Loss(f, m, monitor_obs, monitor_act, /*sample=*/false);
    }
    auto [mu_t, logvar_t] = EmbedCached(model, monitor_cache);
    const std::vector<float> mu(mu_t.data_ptr<float>(),
                                mu_t.data_ptr<float>() + mu_t.numel());
    double change = std::nan("");
    if (prev_mu.size() == mu.size()) {
      double sum = 0;
      for (size_t i = 0; i < mu.size(); ++i)
        sum += std::abs(mu[i] - prev_mu[i]);
      change = sum / std::max<size_t>(1, mu.size());
      calm_epochs = change < config.stop_mu_change() ? calm_epochs + 1 : 0;
    }
    prev_mu = mu;
    last_change = change;
    if (calm_epochs >= config.patience()) loop.Stop();
    VTE_RETURN_IF_ERROR(AgreeOnStop(dp->group(), loop));

    // bookkeeping: log, plot, checkpoint
    const double posterior_std =
        torch::exp(0.5 * logvar_t).mean().item<double>();
    VTE_RETURN_IF_ERROR(loop.Log(
        "train.csv",
        {static_cast<double>(loop.epoch()), static_cast<double>(loop.step()),
         loop.wall_seconds(), sum_loss / steps_per_epoch,
         sum_bc / steps_per_epoch, sum_kl / steps_per_epoch,
         val.loss.item<double>(), val.bc.item<double>(), val.kl.item<double>(),
         change, posterior_std, loop.steps_per_second()}));
    loop.DrawCurves();
    VTE_RETURN_IF_ERROR(
        loop.Checkpoint([&](const std::string&, VteTrainingCheckpoint* state) {
          state->set_epoch(static_cast<int32_t>(loop.epoch()));
          ToProto(rng.state(), state->mutable_rng());
          *state->mutable_monitor_mu() = {prev_mu.begin(), prev_mu.end()};
          state->set_calm_epochs(calm_epochs);
          return absl::OkStatus();
        }));
  }
  loop.Finish(loop.Summary());
  if (!loop.finished()) return absl::OkStatus();  // paused: resumable
  if (!dp->is_root()) return absl::OkStatus();    // rank 0 writes the results

  // final: weights, embedding tables, manifest
  return FinishVteRun(in, options, model, cache, train_eps, stats, loop);
}

absl::StatusOr<VteRun> LoadVteRun(const std::string& dir) {
  VteRun run;
  VTE_ASSIGN_OR_RETURN(run.manifest,
                       ReadTextProto<ModelManifest>(dir + "/model.pbtxt"));
  const auto& m = run.manifest;
  VteDims dims{m.obs_dim(), m.act_dim(), m.love().num_skills()};
  if (m.vte().input() == VteConfig::SKILL_LOGITS && dims.num_skills <= 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        dir, "/model.pbtxt: love.num_skills is needed for SKILL_LOGITS input"));
  }
  auto it = m.files().find("vte");
  const std::string file = it == m.files().end() ? "vte.pt" : it->second.path();
  if (it != m.files().end()) {
    VTE_RETURN_IF_ERROR(VerifyFileDigest(dir + "/" + file, it->second.size(),
                                         it->second.fnv1a64()));
  }
  VTE_ASSIGN_OR_RETURN(run.model, LoadVte(dir + "/" + file, m.vte(), dims));
  return run;
}

FeatureFn FrozenLoveFeatures(Love love) {
  return
      [love](
          const TrajectoryBatch& b) mutable -> absl::StatusOr<torch::Tensor> {
        try {
          const SkillLogits s = love->Extract(b);
          return SkillLogitFeatures(s.skill_logits, s.boundary_logits);
        } catch (const c10::Error& e) {
          return absl::InternalError(
              absl::StrCat("LOVE Extract: ", e.what_without_backtrace()));
        }
      };
}

bool EmbeddingTableDescribes(const EmbeddingTable& table,
                             const TrajectoryDataset& ds) {
  bool same = static_cast<int>(table.episodes.size()) == ds.num_episodes();
  for (size_t i = 0; same && i < table.episodes.size(); ++i) {
    const EpisodeInfo& e = ds.episodes[table.episodes[i]];
    same = e.level == table.levels[i] && e.split == table.splits[i] &&
           std::abs(e.ret - table.returns[i]) <=
               1e-6 * std::max(1.0, std::abs(e.ret));
  }
  return same;
}

absl::StatusOr<EmbeddingTable> ReadEmbeddingTable(const std::string& path) {
  VTE_ASSIGN_OR_RETURN(CsvWriter::Table t, CsvWriter::Read(path));
  const int ep = t.Column("episode"), lv = t.Column("level"),
            sp = t.Column("split"), rt = t.Column("return");
  if (ep < 0 || lv < 0 || sp < 0 || rt < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": needs columns episode, level, split, return"));
  }
  std::vector<int> cols;
  for (size_t c = 0; c < t.columns.size(); ++c) {
    if (absl::StartsWith(t.columns[c], "mu_") ||
        absl::StartsWith(t.columns[c], "e_")) {
      cols.push_back(static_cast<int>(c));
    }
  }
  if (cols.empty())
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": no mu_* or e_* columns"));
  EmbeddingTable out;
  const int64_t n = static_cast<int64_t>(t.rows.size()),
                dim = static_cast<int64_t>(cols.size());
  out.e = torch::empty({n, dim});
  float* p = out.e.data_ptr<float>();
  for (int64_t i = 0; i < n; ++i) {
    const auto& row = t.rows[i];
    out.episodes.push_back(static_cast<int>(row[ep]));
    out.levels.push_back(static_cast<int>(row[lv]));
    out.splits.push_back(static_cast<int>(row[sp]));
    out.returns.push_back(row[rt]);
    for (int64_t d = 0; d < dim; ++d)
      p[i * dim + d] = static_cast<float>(row[cols[d]]);
  }
  return out;
}

}  // namespace vte
