#include "vte/rl/bc_policy.h"

#include <cstring>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "vte/dist/data_parallel.h"
#include "vte/nn/mlp.h"
#include "vte/plot/plot.h"
#include "vte/train/obs_standardizer.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/progress.h"
#include "vte/util/random.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

constexpr int64_t kLogEvery = 100;

void WriteCurve(const std::string& dir, const std::string& label) {
  auto t = CsvWriter::Read(dir + "/policy.csv");
  if (!t.ok()) return;
  const int step = t->Column("step"), nll = t->Column("nll");
  if (step < 0 || nll < 0) return;
  Series s;
  s.name = "BC -log pi(a | x, c)";
  for (const auto& row : t->rows) {
    s.x.push_back(row[step]);
    s.y.push_back(row[nll]);
  }
  ChartOptions opt;
  opt.title = label + ": conditional policy (behaviour cloning)";
  opt.x_label = "step";
  opt.y_label = "nll";
  WriteSvg(dir + "/policy_curve.svg", LinePlotSvg({s}, opt)).IgnoreError();
}

// A copy of every parameter and buffer, to return the best-scored weights.
std::vector<torch::Tensor> Snapshot(SquashedGaussianActor& policy) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> out;
  for (const auto& p : policy->parameters()) out.push_back(p.clone());
  for (const auto& b : policy->buffers()) out.push_back(b.clone());
  return out;
}

void Restore(SquashedGaussianActor& policy,
             const std::vector<torch::Tensor>& saved) {
  torch::NoGradGuard no_grad;
  size_t i = 0;
  for (auto& p : policy->parameters()) p.copy_(saved[i++]);
  for (auto& b : policy->buffers()) b.copy_(saved[i++]);
}

}  // namespace

absl::StatusOr<SquashedGaussianActor> TrainBcPolicy(
    const TrajectoryDataset& ds, const std::vector<int>& train_episodes,
    const torch::Tensor& conditioning,
    const vte::v1::Standardization* obs_stats, const BcPolicyOptions& o,
    BcSelection* selection) {
  const int od = ds.attrs.obs_dim, ad = ds.attrs.act_dim;
  if (conditioning.dim() != 2 || conditioning.size(0) != ds.num_episodes() ||
      conditioning.scalar_type() != torch::kFloat32) {
    return absl::InvalidArgumentError(
        absl::StrCat("conditioning must be float32 [", ds.num_episodes(),
                     ", C], one row per episode"));
  }
  if (o.steps <= 0 || o.batch <= 0 || o.layers <= 0 || o.hidden <= 0)
    return absl::InvalidArgumentError(
        "steps, batch, layers and hidden must be positive");
  if (o.select_every < 0 || (o.select_every > 0 && !o.score))
    return absl::InvalidArgumentError(
        "select_every must be >= 0, and a positive one needs a score");
  const int64_t c_dim = conditioning.size(1);
  VTE_ASSIGN_OR_RETURN(const ObsStandardizer standardize,
                       ObsStandardizer::Create(obs_stats, od));
  // every training step once: its episode and step index
  std::vector<std::pair<int, int64_t>> steps;
  for (int ep : train_episodes) {
    for (int64_t t = 0; t < ds.episodes[ep].length; ++t)
      steps.emplace_back(ep, t);
  }
  if (steps.empty()) return absl::InvalidArgumentError("no training steps");
  torch::manual_seed(o.seed + 1);
  SquashedGaussianActor policy(od + c_dim, ad, Hidden(o.layers, o.hidden));
  policy->SetActionBox(o.action_low, o.action_high);
  torch::optim::Adam opt(policy->parameters(), torch::optim::AdamOptions(o.lr));
  VTE_ASSIGN_OR_RETURN(std::unique_ptr<DataParallel> dp,
                       DataParallel::Create(o.group, *policy));
  const Shard mine = ShardOf(o.batch, dp->rank(), dp->world_size());
  if (mine.size() == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("a batch of ", o.batch, " steps leaves rank ", dp->rank(),
                     " of ", dp->world_size(), " without rows"));
  }
  const double loss_scale = LossScale(mine.size(), o.batch, dp->world_size());
  Rng rng(o.seed ^ 0xB0B0'B0B0'B0B0'B0B0ULL);
  const bool writes = !o.out_dir.empty() && dp->is_root();
  const int64_t select_every = dp->is_root() ? o.select_every : 0;
  std::unique_ptr<CsvWriter> csv;
  if (writes) {
    VTE_RETURN_IF_ERROR(MakeDirectories(o.out_dir));
    // retrained from scratch after any interruption
    if (FileExists(o.out_dir + "/policy.csv"))
      VTE_RETURN_IF_ERROR(
          CsvWriter::TruncateAfter(o.out_dir + "/policy.csv", 0));
    VTE_ASSIGN_OR_RETURN(
        csv, CsvWriter::Open(o.out_dir + "/policy.csv", {"step", "nll"}));
  }
  std::unique_ptr<CsvWriter> selection_csv;
  if (writes && select_every > 0) {
    const std::string path = o.out_dir + "/policy_selection.csv";
    if (FileExists(path))
      VTE_RETURN_IF_ERROR(CsvWriter::TruncateAfter(path, 0));
    VTE_ASSIGN_OR_RETURN(selection_csv,
                         CsvWriter::Open(path, {"step", "score"}));
  }
  BcSelection best;
  std::vector<torch::Tensor> best_weights;
  // ALGO: model selection, the best-scored weights so far
  auto select = [&](int64_t step) -> absl::Status {
    policy->eval();
    absl::StatusOr<double> score = o.score(policy);
    policy->train();
    if (!score.ok()) return score.status();
    if (selection_csv)
      VTE_RETURN_IF_ERROR(
          selection_csv->Append({static_cast<double>(step), *score}));
    if (best.step < 0 || *score < best.score) {
      best = {step, *score};
      best_weights = Snapshot(policy);
    }
    return absl::OkStatus();
  };
  const float* cond = conditioning.data_ptr<float>();
  ProgressLine progress(o.label + " policy", o.steps);
  double window = 0;
  auto x = torch::empty({mine.size(), od + c_dim});
  auto a = torch::empty({mine.size(), ad});
  for (int64_t step = 1; step <= o.steps; ++step) {
    // ALGO: every rank draws the global batch and keeps its shard's rows
    float* px = x.data_ptr<float>();
    float* pa = a.data_ptr<float>();
    for (int64_t i = 0; i < o.batch; ++i) {
      const auto [ep, t] = steps[rng.UniformInt(steps.size())];
      if (i < mine.begin || i >= mine.end) continue;
      const int64_t k = i - mine.begin;
      float* row = px + k * (od + c_dim);
      standardize.Apply(ds.EpisodeObservations(ep).subspan(t * od, od), row);
      std::memcpy(row + od, cond + ep * c_dim, c_dim * sizeof(float));
      std::memcpy(pa + k * ad, ds.EpisodeActions(ep).data() + t * ad,
                  ad * sizeof(float));
    }
    // ALGO: behaviour cloning, maximise log pi(a_t | x_t, c)
    auto loss = -policy->LogProb(x, a).mean();
    opt.zero_grad();
    VTE_RETURN_IF_ERROR(dp->Backward(loss * loss_scale));
    opt.step();
    // the log's means are the global batch's: each rank adds its share
    window += loss.item<double>() * loss_scale / dp->world_size();
    if (step % kLogEvery == 0 || step == o.steps) {
      std::vector<double> sum = {window};
      VTE_RETURN_IF_ERROR(dp->SumOverRanks(sum));
      const int64_t in_window = (step - 1) % kLogEvery + 1;
      if (csv) {
        VTE_RETURN_IF_ERROR(
            csv->Append({static_cast<double>(step),
                         sum[0] / static_cast<double>(in_window)}));
      }
      window = 0;
    }
    if (select_every > 0 && (step % select_every == 0 || step == o.steps))
      VTE_RETURN_IF_ERROR(select(step));
    if (o.progress && dp->is_root()) {
      progress.Update(
          step,
          best.step < 0
              ? absl::StrFormat("nll %.4g", loss.item<double>())
              : absl::StrFormat("nll %.4g | best score %.4g at %d",
                                loss.item<double>(), best.score, best.step));
    }
  }
  if (!best_weights.empty()) Restore(policy, best_weights);
  if (selection != nullptr) *selection = best;
  if (o.progress && dp->is_root()) {
    progress.Finish(best.step < 0
                        ? std::string("done")
                        : absl::StrFormat("done, kept step %d", best.step));
  }
  if (writes) WriteCurve(o.out_dir, o.label);
  policy->eval();
  return policy;
}

}  // namespace vte
