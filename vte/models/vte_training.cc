#include "vte/models/vte_training.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <numeric>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "vte/models/love_training.h"
#include "vte/models/training_statistics.h"
#include "vte/nn/compute_threads.h"
#include "vte/nn/module_archive.h"
#include "vte/plot/plot.h"
#include "vte/train/checkpoint_folder.h"
#include "vte/train/file_ref.h"
#include "vte/util/build_info.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/progress.h"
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
constexpr uint64_t kMonitorSeedSalt = 0x4D4F'4E49'544F'52ULL;  // "MONITOR"

// ---------------------------------------------------------------------------
// bookkeeping helpers: the default generator, file digests

// The default CPU generator drives dropout and the reparameterisation noise.
std::string DefaultGeneratorState() {
  at::Generator gen = at::detail::getDefaultCPUGenerator();
  return GeneratorState(gen);
}

void SetDefaultGeneratorState(const std::string& bytes) {
  at::Generator gen = at::detail::getDefaultCPUGenerator();  // shares the state
  std::lock_guard<std::mutex> lock(gen.mutex());
  SetGeneratorState(gen, bytes);
}

absl::Status SaveState(Vte& model, torch::optim::Adam& opt,
                       const std::string& path) {
  return SaveModuleAndOptimizer(*model, opt, "model", path);
}

absl::Status LoadState(Vte& model, torch::optim::Adam& opt,
                       const std::string& path) {
  return LoadModuleAndOptimizer(*model, opt, "model", path);
}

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

std::vector<int> Rows(int64_t n) {
  std::vector<int> r(n);
  std::iota(r.begin(), r.end(), 0);
  return r;
}

// Fisher-Yates with the portable generator (std::shuffle is
// implementation-defined).
void Shuffle(std::vector<int>& v, Rng& rng) {
  for (size_t i = v.size(); i > 1; --i)
    std::swap(v[i - 1], v[rng.UniformInt(i)]);
}

// ---------------------------------------------------------------------------
// outputs

void WriteLossCurve(const std::string& out_dir, const std::string& title) {
  auto table = CsvWriter::Read(out_dir + "/train.csv");
  if (!table.ok() || table->rows.empty()) return;
  const int ep = table->Column("epoch");
  auto series = [&](const std::string& name, const std::string& col) {
    Series s{name, {}, {}, {}};
    const int c = table->Column(col);
    for (const auto& row : table->rows) {
      s.x.push_back(row[ep]);
      s.y.push_back(row[c]);
    }
    return s;
  };
  ChartOptions opt;
  opt.title = absl::StrCat(title, ": loss terms per epoch");
  opt.x_label = "epoch";
  opt.y_label = "loss";
  std::string svg = LinePlotSvg(
      {series("train BC (-log p)", "bc"), series("train KL", "kl"),
       series("monitor BC (e = mu)", "val_bc"), series("monitor KL", "val_kl")},
      opt);
  ChartOptions mopt;
  mopt.title = absl::StrCat(
      title, ": mean |change| of the monitor set's posterior means");
  mopt.x_label = "epoch";
  mopt.y_label = "mu change";
  mopt.height = 300;
  WriteSvg(out_dir + "/loss_curve.svg", svg).IgnoreError();
  WriteSvg(out_dir + "/mu_change.svg",
           LinePlotSvg({series("mu change", "mu_change")}, mopt))
      .IgnoreError();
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

absl::Status TrainVte(const VteTrainingInputs& in,
                      const VteRunOptions& options) {
  if (in.dataset == nullptr)
    return absl::InvalidArgumentError("TrainVte: no dataset");
  if (!in.features)
    return absl::InvalidArgumentError("TrainVte: no feature function");
  const TrajectoryDataset& ds = *in.dataset;
  const PipelineConfig& pc = in.config;
  const VteConfig& config = pc.vte();
  VTE_RETURN_IF_ERROR(ValidateVteConfig(config));
  if (in.dims.obs_dim != ds.attrs.obs_dim ||
      in.dims.act_dim != ds.attrs.act_dim) {
    return absl::InvalidArgumentError(
        absl::StrCat("TrainVte: dims ", in.dims.obs_dim, "/", in.dims.act_dim,
                     " do not match the dataset's ", ds.attrs.obs_dim, "/",
                     ds.attrs.act_dim));
  }
  SetComputeThreads(pc.torch_threads() > 0 ? pc.torch_threads() : 1);
  const std::string& out = options.out_dir;
  VTE_RETURN_IF_ERROR(MakeDirectories(out + "/checkpoints"));
  const absl::Time started = absl::Now();

  // data: training episodes (split 0) and the early-stopping monitor set
  std::vector<int> train_eps, held_out_eps;
  for (int i = 0; i < ds.num_episodes(); ++i) {
    (ds.episodes[i].split == 0 ? train_eps : held_out_eps).push_back(i);
  }
  if (train_eps.empty())
    return absl::InvalidArgumentError("TrainVte: no training episodes");
  std::vector<int> monitor_eps = held_out_eps;
  if (monitor_eps.empty()) {
    std::vector<int> pool = train_eps;
    Rng pick(config.seed() ^ kMonitorSeedSalt);
    Shuffle(pool, pick);
    pool.resize(std::max<size_t>(1, pool.size() / 10));
    std::sort(pool.begin(), pool.end());
    monitor_eps = pool;
  }

  // data: observation statistics and the cached features of every episode
  const bool standardize = pc.preprocessing().standardize_observations();
  Standardization obs_stats = in.obs_stats;
  if (standardize && obs_stats.mean_size() == 0)
    obs_stats = ComputeObservationStats(ds, train_eps);
  const Standardization* stats = standardize ? &obs_stats : nullptr;
  const ObsTransform transform(ds.attrs.obs_dim, stats);
  std::vector<int> all_eps = Rows(ds.num_episodes());
  const absl::Time cache_start = absl::Now();
  VTE_ASSIGN_OR_RETURN(
      const FeatureCache cache,
      ComputeFeatures(ds, all_eps, pc.preprocessing(), stats, in.features));
  const double cache_seconds = absl::ToDoubleSeconds(absl::Now() - cache_start);
  if (cache.feature_dim != VteFeatureDim(config, in.dims)) {
    return absl::InvalidArgumentError(
        absl::StrCat("TrainVte: features have ", cache.feature_dim,
                     " columns, the ", VteConfig::Input_Name(config.input()),
                     " input needs ", VteFeatureDim(config, in.dims)));
  }
  if (options.progress) {
    std::fprintf(
        stderr, "cached features of %d episodes (%lld columns) in %.1f s; %s\n",
        ds.num_episodes(), static_cast<long long>(cache.feature_dim),
        cache_seconds, DescribeComputeThreads().c_str());
  }
  // cache rows are dataset episode indices (all_eps is the identity)
  const std::vector<int>& train_rows = train_eps;
  const std::vector<int>& monitor_rows = monitor_eps;
  FeatureCache monitor_cache;
  monitor_cache.feature_dim = cache.feature_dim;
  for (int r : monitor_rows) {
    monitor_cache.episodes.push_back(r);
    monitor_cache.features.push_back(cache.features[r]);
  }
  // fixed monitor transitions, so the monitor loss is comparable across epochs
  Rng monitor_rng(config.seed() ^ (kMonitorSeedSalt + 1));
  const auto [monitor_obs, monitor_act] =
      SampleTransitions(ds, monitor_eps, config.transitions_per_trajectory(),
                        transform, monitor_rng);

  // model and optimiser
  torch::manual_seed(config.seed());
  Vte model(config, in.dims);
  torch::optim::Adam opt(model->parameters(),
                         torch::optim::AdamOptions(config.lr()));
  Rng rng(config.seed() ^ 0x7E7E'7E7E'7E7E'7E7EULL);

  const int64_t n_train = static_cast<int64_t>(train_rows.size());
  const int64_t batch = config.batch_trajectories();
  const int64_t steps_per_epoch = (n_train + batch - 1) / batch;
  int epoch = 0, calm_epochs = 0;
  int64_t step = 0;
  bool stopped = false;
  double wall_before = 0;
  std::vector<float> prev_mu;

  // bookkeeping: resume or start
  VteTrainingCheckpoint resumed;
  auto latest = NewestValidCheckpoint(out, &resumed);
  VTE_RETURN_IF_ERROR(RefuseToOverwrite(out, latest.ok(), options.resume));
  if (latest.ok()) {
    VTE_RETURN_IF_ERROR(LoadState(model, opt, *latest + "/state.pt"));
    rng.set_state(FromProto(resumed.rng()));
    SetDefaultGeneratorState(resumed.torch_generator());
    epoch = resumed.epoch();
    step = resumed.step();
    wall_before = resumed.wall_seconds();
    prev_mu.assign(resumed.monitor_mu().begin(), resumed.monitor_mu().end());
    calm_epochs = resumed.calm_epochs();
    stopped = resumed.stopped();
    VTE_RETURN_IF_ERROR(CsvWriter::TruncateAfter(out + "/train.csv", epoch));
    if (options.progress) {
      std::fprintf(stderr, "resuming VTE from epoch %d (%s)\n", epoch,
                   latest->c_str());
    }
  } else {
    VTE_RETURN_IF_ERROR(WriteTextProto(out + "/config.pbtxt", pc));
  }
  VTE_ASSIGN_OR_RETURN(auto csv, CsvWriter::Open(out + "/train.csv", kColumns));

  const std::string label = absl::StrCat(
      config.input() == VteConfig::SKILL_LOGITS ? "vte " : "vte-mlp ",
      ds.attrs.env_id);
  const int stop_epoch =
      options.stop_after_epochs >= 0
          ? std::min(config.epochs(), epoch + options.stop_after_epochs)
          : config.epochs();
  ProgressLine progress(
      label, static_cast<int64_t>(config.epochs()) * steps_per_epoch, step);
  const absl::Time loop_start = absl::Now();
  const int64_t step_at_start = step;
  double last_change = std::nan("");

  while (!stopped && epoch < stop_epoch) {
    // ALGO: one epoch over the training trajectories in a fresh random order
    model->train();
    std::vector<int> order = train_rows;
    Shuffle(order, rng);
    double sum_loss = 0, sum_bc = 0, sum_kl = 0;
    for (int64_t s = 0; s < steps_per_epoch; ++s) {
      const std::vector<int> rows(
          order.begin() + s * batch,
          order.begin() + std::min(n_train, (s + 1) * batch));
      auto [features, mask] = PadFeatures(cache, rows);
      auto [obs, act] = SampleTransitions(
          ds, rows, config.transitions_per_trajectory(), transform, rng);
      const VteLossTerms t =
          model->Loss(features, mask, obs, act, /*sample=*/true);
      opt.zero_grad();
      t.loss.backward();
      opt.step();
      ++step;
      sum_loss += t.loss.item<double>();
      sum_bc += t.bc.item<double>();
      sum_kl += t.kl.item<double>();
      if (options.progress) {
        progress.Update(
            step, absl::StrFormat(
                      "epoch %d | loss %.4g bc %.4g kl %.4g | mu change %.3g",
                      epoch + 1, t.loss.item<double>(), t.bc.item<double>(),
                      t.kl.item<double>(), last_change));
      }
    }
    ++epoch;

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
    stopped = calm_epochs >= config.patience();

    // bookkeeping: log, plot
    const double secs = absl::ToDoubleSeconds(absl::Now() - loop_start);
    const double wall =
        wall_before + absl::ToDoubleSeconds(absl::Now() - started);
    const double posterior_std =
        torch::exp(0.5 * logvar_t).mean().item<double>();
    VTE_RETURN_IF_ERROR(csv->Append(
        {static_cast<double>(epoch), static_cast<double>(step), wall,
         sum_loss / steps_per_epoch, sum_bc / steps_per_epoch,
         sum_kl / steps_per_epoch, val.loss.item<double>(),
         val.bc.item<double>(), val.kl.item<double>(), change, posterior_std,
         secs > 0 ? (step - step_at_start) / secs : 0.0}));
    WriteLossCurve(out, label);

    // bookkeeping: atomic checkpoint (a .tmp folder renamed when complete)
    VTE_ASSIGN_OR_RETURN(const std::string tmp_dir,
                         BeginCheckpoint(out, epoch));
    VTE_RETURN_IF_ERROR(SaveState(model, opt, tmp_dir + "/state.pt"));
    VteTrainingCheckpoint ckpt;
    ckpt.set_epoch(epoch);
    ckpt.set_step(step);
    ToProto(rng.state(), ckpt.mutable_rng());
    ckpt.set_torch_generator(DefaultGeneratorState());
    ckpt.set_wall_seconds(wall);
    *ckpt.mutable_monitor_mu() = {prev_mu.begin(), prev_mu.end()};
    ckpt.set_calm_epochs(calm_epochs);
    ckpt.set_stopped(stopped);
    VTE_RETURN_IF_ERROR(
        AddFileDigest(tmp_dir, "state.pt", ckpt.mutable_files()));
    google::protobuf::TextFormat::PrintToString(pc, ckpt.mutable_config_text());
    const int keep =
        config.keep_checkpoints() > 0 ? config.keep_checkpoints() : 2;
    VTE_RETURN_IF_ERROR(CommitCheckpoint(out, epoch, ckpt, keep).status());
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

  // final: posterior means of every episode, their statistics over training
  auto [mu_all, logvar_all] = EmbedCached(model, cache);
  const ColumnStatistics mu_stats =
      TrainingColumnStatistics(mu_all, train_rows);
  ModelManifest manifest;
  manifest.set_name(pc.env());
  manifest.set_env_id(ds.attrs.env_id);
  manifest.set_obs_dim(ds.attrs.obs_dim);
  manifest.set_act_dim(ds.attrs.act_dim);
  for (const auto& n : ds.attrs.level_names) manifest.add_level_names(n);
  manifest.set_encoder(config.input() == VteConfig::SKILL_LOGITS
                           ? ModelManifest::VTE
                           : ModelManifest::VTE_MLP);
  manifest.set_embedding_dim(config.embedding_dim());
  *manifest.mutable_preprocessing() = pc.preprocessing();
  if (standardize) *manifest.mutable_observation_stats() = obs_stats;
  *manifest.mutable_embedding_stats() = ToStandardization(mu_stats);
  *manifest.mutable_vte() = config;
  if (pc.has_love()) *manifest.mutable_love() = pc.love();
  if (config.input() == VteConfig::SKILL_LOGITS)
    manifest.mutable_love()->set_num_skills(in.dims.num_skills);
  manifest.set_act_policy(ModelManifest::VTE_DECODER);
  manifest.set_act_conditioning("embedding");
  manifest.set_act_hidden(config.decoder_hidden());
  manifest.set_act_layers(config.decoder_layers());

  // final: weights, embedding tables, manifest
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
  prov->set_dataset_path(in.dataset_path);
  if (!in.dataset_path.empty()) {
    if (auto digest = FileFnv1a64(in.dataset_path); digest.ok())
      prov->set_dataset_fnv1a64(*digest);
  }
  prov->set_git_commit(GitCommit());
  prov->set_created(UtcNowIso8601());
  prov->set_command_line(options.command_line);
  (*prov->mutable_seeds())["vte"] = config.seed();
  (*prov->mutable_stage_seconds())["vte"] =
      wall_before + absl::ToDoubleSeconds(absl::Now() - started);
  VTE_RETURN_IF_ERROR(WriteTextProto(out + "/model.pbtxt", manifest));
  if (options.progress) {
    std::fprintf(stderr,
                 "wrote %s/vte.pt, model.pbtxt, embeddings.csv (%d episodes)\n",
                 out.c_str(), ds.num_episodes());
  }
  return absl::OkStatus();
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
