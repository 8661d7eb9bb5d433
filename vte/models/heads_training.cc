#include "vte/models/heads_training.h"

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>

#include "absl/strings/str_cat.h"
#include "vte/dist/data_parallel.h"
#include "vte/models/training_statistics.h"
#include "vte/plot/plot.h"
#include "vte/train/file_ref.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/random.h"
#include "vte/util/status_macros.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {
namespace {

using vte::v1::HeadsConfig;
using LossFn = std::function<torch::Tensor(const torch::Tensor& out,
                                           const torch::Tensor& y)>;
using MetricFn =
    std::function<double(const torch::Tensor& out, const torch::Tensor& y)>;

torch::Tensor Index(const std::vector<int>& rows) {
  return torch::tensor(std::vector<int64_t>(rows.begin(), rows.end()),
                       torch::kInt64);
}

std::vector<int64_t> HiddenOf(const HeadsConfig& c) {
  return {c.hidden().begin(), c.hidden().end()};
}

// A copy of every parameter and buffer, to keep the best epoch's.
std::vector<torch::Tensor> Snapshot(Head& head) {
  std::vector<torch::Tensor> s;
  for (const auto& p : head->parameters()) s.push_back(p.detach().clone());
  return s;
}

void Restore(Head& head, const std::vector<torch::Tensor>& s) {
  torch::NoGradGuard no_grad;
  size_t i = 0;
  for (auto& p : head->parameters()) p.copy_(s[i++]);
}

// The common loop: Adam, shuffled mini-batches, best validation loss kept.
// `loss` sees the head's standardised output, `metric` too.
absl::StatusOr<HeadTrainingResult> Fit(
    Head head, const torch::Tensor& x, const torch::Tensor& y,
    const HeadsSplit& split, const HeadsConfig& config, const LossFn& loss,
    const MetricFn& metric, ProcessGroup* group) {
  HeadTrainingResult r;
  VTE_ASSIGN_OR_RETURN(std::unique_ptr<DataParallel> dp,
                       DataParallel::Create(group, *head));
  const auto x_val = x.index_select(0, Index(split.validation));
  const auto y_val = y.index_select(0, Index(split.validation));
  torch::optim::Adam opt(head->parameters(),
                         torch::optim::AdamOptions(config.lr()));
  Rng rng(config.seed() ^ 0x4EAD'0000'7A1EULL);
  std::vector<int> order = split.train;
  const int64_t n = static_cast<int64_t>(order.size()),
                bs = config.batch_size();
  std::vector<torch::Tensor> best = Snapshot(head);
  r.best_val_loss = std::numeric_limits<double>::infinity();
  for (int epoch = 1; epoch <= config.epochs(); ++epoch) {
    // ALGO: one pass over the training split in random order
    head->train();
    Shuffle(order, rng);
    double sum = 0;
    for (int64_t start = 0; start < n; start += bs) {
      // ALGO: each rank takes its shard of the mini-batch
      const int64_t global = std::min(n, start + bs) - start;
      const Shard mine = ShardOf(global, dp->rank(), dp->world_size());
      const auto idx =
          Index(std::vector<int>(order.begin() + start + mine.begin,
                                 order.begin() + start + mine.end));
      auto l = loss(head->Standardized(x.index_select(0, idx)),
                    y.index_select(0, idx));
      opt.zero_grad();
      VTE_RETURN_IF_ERROR(
          dp->Backward(l * LossScale(mine.size(), global, dp->world_size())));
      opt.step();
      sum += l.item<double>() * idx.size(0);
    }
    // ALGO: keep the parameters of the best validation loss
    head->eval();
    torch::NoGradGuard no_grad;
    const auto out = head->Standardized(x_val);
    const double vl = loss(out, y_val).item<double>();
    std::vector<double> total = {sum};
    VTE_RETURN_IF_ERROR(dp->SumOverRanks(total));
    sum = total[0];
    r.train_loss.push_back(sum / n);
    r.val_loss.push_back(vl);
    r.val_metric.push_back(metric(out, y_val));
    if (vl < r.best_val_loss) {
      r.best_val_loss = vl;
      r.val_metric_at_best = r.val_metric.back();
      r.best_epoch = epoch;
      best = Snapshot(head);
    }
  }
  Restore(head, best);
  head->eval();
  torch::NoGradGuard no_grad;
  r.test_metric =
      metric(head->Standardized(x.index_select(0, Index(split.test))),
             y.index_select(0, Index(split.test)));
  r.head = head;
  return r;
}

// Input statistics of the training split, std floored so constant dimensions
// (a collapsed embedding) do not divide by zero.
void SetTrainInputStats(Head& head, const torch::Tensor& x,
                        const HeadsSplit& split) {
  const ColumnStatistics s = TrainingColumnStatistics(x, split.train);
  head->SetInputStats(s.mean, s.std);
}

absl::Status CheckInputs(const torch::Tensor& x, size_t n,
                         const HeadsSplit& split) {
  if (x.dim() != 2 || x.size(0) != static_cast<int64_t>(n)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "heads: embeddings must be [", n, ", dim], got ", c10::str(x.sizes())));
  }
  for (const auto* part : {&split.train, &split.validation, &split.test}) {
    if (part->empty())
      return absl::InvalidArgumentError("heads: a split is empty");
    for (int i : *part) {
      if (i < 0 || i >= static_cast<int64_t>(n)) {
        return absl::InvalidArgumentError(
            absl::StrCat("heads: split index ", i, " out of range"));
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<HeadTrainingResult> TrainClassifier(
    const torch::Tensor& x, absl::Span<const int> labels, int num_classes,
    const HeadsSplit& split, const HeadsConfig& config, ProcessGroup* group) {
  VTE_RETURN_IF_ERROR(ValidateHeadsConfig(config));
  VTE_RETURN_IF_ERROR(CheckInputs(x, labels.size(), split));
  for (int l : labels) {
    if (l < 0 || l >= num_classes) {
      return absl::InvalidArgumentError(
          absl::StrCat("heads: label ", l, " not in [0, ", num_classes, ")"));
    }
  }
  torch::manual_seed(config.seed());
  const auto xf = x.to(torch::kFloat32).contiguous();
  Head head(xf.size(1), HiddenOf(config), num_classes);
  SetTrainInputStats(head, xf, split);
  const auto y = torch::tensor(
      std::vector<int64_t>(labels.begin(), labels.end()), torch::kInt64);
  return Fit(
      head, xf, y, split, config,
      [](const torch::Tensor& out, const torch::Tensor& t) {
        return torch::cross_entropy_loss(out, t);
      },
      [](const torch::Tensor& out, const torch::Tensor& t) {
        return out.argmax(1).eq(t).to(torch::kFloat64).mean().item<double>();
      },
      group);
}

absl::StatusOr<HeadTrainingResult> TrainRegressor(
    const torch::Tensor& x, absl::Span<const double> targets,
    const HeadsSplit& split, const HeadsConfig& config, ProcessGroup* group) {
  VTE_RETURN_IF_ERROR(ValidateHeadsConfig(config));
  VTE_RETURN_IF_ERROR(CheckInputs(x, targets.size(), split));
  torch::manual_seed(config.seed() + 1);
  const auto xf = x.to(torch::kFloat32).contiguous();
  Head head(xf.size(1), HiddenOf(config), 1);
  SetTrainInputStats(head, xf, split);
  const auto y =
      torch::tensor(std::vector<double>(targets.begin(), targets.end()),
                    torch::kFloat64)
          .to(torch::kFloat32)
          .unsqueeze(1);
  // standardised targets: the network predicts (y - mean) / std
  const ColumnStatistics y_stats = TrainingColumnStatistics(y, split.train);
  const torch::Tensor mean = y_stats.mean, sd = y_stats.std;
  head->SetTargetStats(mean, sd);
  // ALGO: loss and metric are both the relative error of the prediction in
  // return units
  auto rel = [mean, sd](const torch::Tensor& out, const torch::Tensor& t) {
    return RelativeError(out * sd + mean, t);
  };
  return Fit(
      head, xf, y, split, config, rel,
      [rel](const torch::Tensor& out, const torch::Tensor& t) {
        return rel(out, t).item<double>();
      },
      group);
}

absl::StatusOr<HeadsReport> RunHeads(
    const EmbeddingTable& table, const std::vector<std::string>& level_names,
    const HeadsConfig& config, const std::string& out_dir,
    const std::string& title, ProcessGroup* group) {
  VTE_RETURN_IF_ERROR(ValidateHeadsConfig(config));
  HeadsReport report;
  std::vector<int> levels;
  std::vector<double> returns;
  for (size_t i = 0; i < table.episodes.size(); ++i) {
    if (table.splits[i] == 0 && table.levels[i] >= 0) {
      report.rows.push_back(static_cast<int>(i));
      levels.push_back(table.levels[i]);
      returns.push_back(table.returns[i]);
    }
  }
  const int num_classes = static_cast<int>(level_names.size());
  if (num_classes < 2)
    return absl::InvalidArgumentError("heads: need at least two level names");
  VTE_ASSIGN_OR_RETURN(report.split, SplitForHeads(levels, config));
  const auto x = table.e.index_select(0, Index(report.rows));
  VTE_ASSIGN_OR_RETURN(
      report.classifier,
      TrainClassifier(x, levels, num_classes, report.split, config, group));
  VTE_ASSIGN_OR_RETURN(report.regressor,
                       TrainRegressor(x, returns, report.split, config, group));
  report.accuracy = report.classifier.test_metric;
  report.regression_rel_error = report.regressor.test_metric;
  report.spread = ComputeSpread(x);
  if (out_dir.empty() || (group != nullptr && !group->is_root())) {
    return report;
  }

  // bookkeeping: weights, per-epoch log, curves, summary
  VTE_RETURN_IF_ERROR(MakeDirectories(out_dir));
  VTE_RETURN_IF_ERROR(
      SaveHead(report.classifier.head, out_dir + "/classifier.pt"));
  VTE_RETURN_IF_ERROR(
      SaveHead(report.regressor.head, out_dir + "/regressor.pt"));
  const std::string csv_path = out_dir + "/heads.csv";
  std::error_code ec;
  std::filesystem::remove(csv_path, ec);
  {
    VTE_ASSIGN_OR_RETURN(
        auto csv,
        CsvWriter::Open(csv_path, {"epoch", "cls_train_loss", "cls_val_loss",
                                   "cls_val_accuracy", "reg_train_rel_error",
                                   "reg_val_rel_error"}));
    const auto& c = report.classifier;
    const auto& r = report.regressor;
    for (size_t e = 0; e < c.train_loss.size(); ++e) {
      VTE_RETURN_IF_ERROR(csv->Append(
          {static_cast<double>(e + 1), c.train_loss[e], c.val_loss[e],
           c.val_metric[e], r.train_loss[e], r.val_loss[e]}));
    }
  }
  auto series = [](const std::string& name, const std::vector<double>& y) {
    return Series{name, {}, y, {}};
  };
  ChartOptions opt;
  opt.title = absl::StrCat(title, ": heads per epoch");
  opt.x_label = "epoch - 1";
  opt.y_label = "loss";
  VTE_RETURN_IF_ERROR(WriteSvg(
      out_dir + "/heads_curves.svg",
      LinePlotSvg(
          {series("classifier train CE", report.classifier.train_loss),
           series("classifier val CE", report.classifier.val_loss),
           series("classifier val accuracy", report.classifier.val_metric),
           series("regressor train rel. error", report.regressor.train_loss),
           series("regressor val rel. error", report.regressor.val_loss)},
          opt)));
  vte::v1::ModelManifest m;
  for (const auto& n : level_names) m.add_level_names(n);
  m.set_embedding_dim(static_cast<int32_t>(x.size(1)));
  *m.mutable_heads() = config;
  m.set_return_mean(report.regressor.head->target_mean()[0].item<double>());
  m.set_return_std(report.regressor.head->target_std()[0].item<double>());
  for (const char* role : {"classifier", "regressor"}) {
    VTE_ASSIGN_OR_RETURN((*m.mutable_files())[role],
                         ReadFileRef(out_dir, absl::StrCat(role, ".pt")));
  }
  auto& metrics = *m.mutable_metrics();
  metrics["accuracy"] = report.accuracy;
  metrics["regression_rel_error"] = report.regression_rel_error;
  metrics["val_accuracy"] = report.classifier.val_metric_at_best;
  metrics["val_regression_rel_error"] = report.regressor.val_metric_at_best;
  metrics["embedding_spread_mean_std"] = report.spread.mean_std;
  metrics["embedding_spread_min_std"] = report.spread.min_std;
  metrics["embedding_spread_max_std"] = report.spread.max_std;
  metrics["test_trajectories"] = static_cast<double>(report.split.test.size());
  metrics["train_trajectories"] =
      static_cast<double>(report.split.train.size());
  metrics["validation_trajectories"] =
      static_cast<double>(report.split.validation.size());
  VTE_RETURN_IF_ERROR(WriteTextProto(out_dir + "/heads.pbtxt", m));
  return report;
}

}  // namespace vte
