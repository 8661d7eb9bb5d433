#include "vte/train/epoch_loop.h"

#include <torch/torch.h>

#include <algorithm>
#include <cstdio>
#include <mutex>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "vte/nn/module_archive.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"

namespace vte {

std::vector<int> Rows(int64_t n) {
  std::vector<int> r(n);
  std::iota(r.begin(), r.end(), 0);
  return r;
}

int64_t BatchesPerEpoch(int64_t rows, int64_t batch) {
  return (rows + batch - 1) / batch;
}

std::vector<int> BatchRows(const std::vector<int>& order, int64_t batch,
                           int64_t index) {
  const int64_t n = static_cast<int64_t>(order.size());
  return std::vector<int>(order.begin() + std::min(n, index * batch),
                          order.begin() + std::min(n, (index + 1) * batch));
}

void DrawLossCurve(const std::string& out_dir, const LossCurve& curve) {
  auto table = CsvWriter::Read(out_dir + "/" + curve.csv);
  if (!table.ok() || table->rows.empty()) return;
  const int x = table->Column(curve.x_column);
  std::vector<Series> series;
  for (const auto& [name, column] : curve.series) {
    Series s{name, {}, {}, {}};
    const int c = table->Column(column);
    for (const auto& row : table->rows) {
      s.x.push_back(row[x]);
      s.y.push_back(row[c]);
    }
    series.push_back(std::move(s));
  }
  WriteSvg(out_dir + "/" + curve.svg, LinePlotSvg(series, curve.chart))
      .IgnoreError();
}

EpochLoopBase::EpochLoopBase(EpochLoopOptions options,
                             torch::nn::Module& module,
                             torch::optim::Optimizer& optimizer,
                             std::optional<at::Generator> generator)
    : options_(std::move(options)),
      module_(module),
      optimizer_(optimizer),
      generator_(generator ? *std::move(generator)
                           : at::detail::getDefaultCPUGenerator()) {}

EpochLoopBase::~EpochLoopBase() = default;

absl::Status EpochLoopBase::PrepareFolder() {
  if (options_.config == nullptr)
    return absl::InvalidArgumentError("EpochLoop: no config");
  if (options_.steps_per_epoch <= 0)
    return absl::InvalidArgumentError("EpochLoop: steps_per_epoch must be > 0");
  started_ = options_.started ? *options_.started : options_.clock();
  if (!options_.writer) return absl::OkStatus();
  return MakeDirectories(options_.out_dir + "/checkpoints");
}

absl::Status EpochLoopBase::Open(const ResumePoint& from) {
  const std::string& out = options_.out_dir;
  const bool by_epoch = options_.count == EpochLoopOptions::Count::kEpochs;
  total_steps_ = options_.epochs * options_.steps_per_epoch;
  if (!from.dir.empty()) {
    VTE_RETURN_IF_ERROR(
        LoadModuleAndOptimizer(module_, optimizer_, options_.model_key,
                               from.dir + "/" + options_.model_file));
    {
      std::lock_guard<std::mutex> lock(generator_.mutex());
      SetGeneratorState(generator_, from.generator_state);
    }
    resumed_from_ = from.dir;
    step_ = from.step;
    wall_before_ = from.wall_seconds;
    stopped_ = from.stopped;
    // the logs as of the checkpoint (rows after it are redone)
    for (const LossLog& log :
         options_.writer ? options_.logs : std::vector<LossLog>{}) {
      VTE_RETURN_IF_ERROR(CsvWriter::TruncateAfter(
          out + "/" + log.file, static_cast<double>(checkpoint_id())));
    }
    if (options_.progress && options_.writer) {
      std::fprintf(stderr, "resuming %s from %s %lld (%s)\n",
                   options_.label.c_str(), by_epoch ? "epoch" : "step",
                   static_cast<long long>(checkpoint_id()),
                   resumed_from_.c_str());
    }
  } else if (options_.writer) {
    VTE_RETURN_IF_ERROR(
        WriteTextProto(out + "/config.pbtxt", *options_.config));
  }
  for (const LossLog& log :
       options_.writer ? options_.logs : std::vector<LossLog>{}) {
    VTE_ASSIGN_OR_RETURN(logs_[log.file],
                         CsvWriter::Open(out + "/" + log.file, log.columns));
  }
  const int64_t share = options_.stop_after < 0 ? total_steps_
                        : by_epoch
                            ? options_.stop_after * options_.steps_per_epoch
                            : options_.stop_after;
  stop_at_ = std::min(total_steps_, step_ + share);
  first_step_ = step_;
  progress_ =
      std::make_unique<ProgressLine>(options_.label, total_steps_, step_);
  loop_started_ = options_.clock();
  return absl::OkStatus();
}

int64_t EpochLoopBase::checkpoint_id() const {
  return options_.count == EpochLoopOptions::Count::kEpochs ? epoch() : step_;
}

bool EpochLoopBase::CheckpointDue() const {
  if (stopped_ || step_ == total_steps_) return true;
  if (options_.count == EpochLoopOptions::Count::kSteps)
    return step_ % options_.checkpoint_every == 0;
  return step_in_epoch() == 0 && epoch() % options_.checkpoint_every == 0;
}

double EpochLoopBase::wall_seconds() const {
  return wall_before_ + absl::ToDoubleSeconds(options_.clock() - started_);
}

double EpochLoopBase::steps_per_second() const {
  const double secs = absl::ToDoubleSeconds(options_.clock() - loop_started_);
  return secs > 0 ? (step_ - first_step_) / secs : 0.0;
}

double EpochLoopBase::seconds_per_epoch() const {
  if (step_ <= first_step_) return 0.0;
  const double secs = absl::ToDoubleSeconds(options_.clock() - loop_started_);
  return secs / (step_ - first_step_) * options_.steps_per_epoch;
}

absl::Status EpochLoopBase::Log(const std::string& file,
                                const std::vector<double>& row) {
  if (!options_.writer) return absl::OkStatus();
  auto it = logs_.find(file);
  if (it == logs_.end())
    return absl::InternalError(absl::StrCat("EpochLoop: no log ", file));
  return it->second->Append(row);
}

void EpochLoopBase::DrawCurves() const {
  if (!options_.writer) return;
  for (const LossCurve& curve : options_.curves)
    DrawLossCurve(options_.out_dir, curve);
}

void EpochLoopBase::Progress(const std::string& tail) {
  if (options_.progress && options_.writer && progress_ != nullptr)
    progress_->Update(step_, tail);
}

void EpochLoopBase::Finish(const std::string& tail) {
  if (options_.progress && options_.writer && progress_ != nullptr)
    progress_->Finish(tail);
}

std::string EpochLoopBase::Summary() const {
  const bool by_epoch = options_.count == EpochLoopOptions::Count::kEpochs;
  const char* what = stopped_ ? "early stop" : finished() ? "done" : "paused";
  return absl::StrFormat("%s after %s %d", what, by_epoch ? "epoch" : "step",
                         by_epoch ? epoch() : step_);
}

absl::StatusOr<EpochLoopBase::CheckpointFields>
EpochLoopBase::BeginDueCheckpoint() {
  CheckpointFields f;
  f.wall_seconds = wall_seconds();
  VTE_ASSIGN_OR_RETURN(f.dir,
                       BeginCheckpoint(options_.out_dir, checkpoint_id()));
  VTE_RETURN_IF_ERROR(
      SaveModuleAndOptimizer(module_, optimizer_, options_.model_key,
                             f.dir + "/" + options_.model_file));
  f.generator_state = GeneratorState(generator_);
  google::protobuf::TextFormat::PrintToString(*options_.config, &f.config_text);
  return f;
}

absl::Status AgreeOnStop(ProcessGroup* group, EpochLoopBase& loop) {
  if (group == nullptr || group->world_size() == 1) return absl::OkStatus();
  std::vector<at::Tensor> flag = {
      torch::full({1}, loop.stopped() ? 1.0f : 0.0f)};
  VTE_RETURN_IF_ERROR(group->Broadcast(flag, 0));
  if (flag[0].item<float>() > 0.5f) loop.Stop();
  return absl::OkStatus();
}

}  // namespace vte
