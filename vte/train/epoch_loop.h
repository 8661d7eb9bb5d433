// The loop of an offline training run (vte-trainer love, vte, vte-mlp, gcpc,
// gcpc-nr): `epochs` passes of `steps_per_epoch` optimiser steps over a fixed
// dataset, with everything around the algorithm that such a run needs:
//
//   - resume: the newest complete checkpoint of out_dir is continued (the
//     module with its optimiser, the torch generator, the step, the training
//     wall time, the early-stop flag), the loss CSVs are cut back to it, and
//     a folder that holds checkpoints is refused unless `resume` is set;
//     a new run writes out_dir/config.pbtxt;
//   - stop_after: the run pauses (as if killed) after that many units in
//     this process, resumable;
//   - early stop: the trainer calls Stop() and the run is finished;
//   - a progress line with rate and ETA, loss CSVs, SVG curves drawn from
//     them, and atomic checkpoints (vte/train/checkpoint_folder.h) every
//     `checkpoint_every` units, after the last step and after an early stop.
//
// The algorithm stays in the trainer, which drives the loop:
//
//   EpochLoop<VteTrainingCheckpoint> loop(options, *model, optimizer);
//   VTE_RETURN_IF_ERROR(loop.Start());
//   if (loop.resumed()) rng.set_state(FromProto(loop.state().rng()));
//   while (loop.Running()) {
//     // ALGO: one optimiser step on batch loop.step_in_epoch() of epoch
//     // loop.epoch()
//     loop.StepDone();
//     if (loop.CheckpointDue())
//       VTE_RETURN_IF_ERROR(loop.Checkpoint(
//           [&](const std::string& dir, VteTrainingCheckpoint* s) {
//             ToProto(rng.state(), s->mutable_rng());
//             return absl::OkStatus();
//           }));
//   }
//   loop.Finish(loop.Summary());
//
// Resuming equals an uninterrupted run when everything else the algorithm
// draws from (vte::Rng streams, selection state) goes into the checkpoint
// through `fill` and comes back through state().
//
// Threading: one thread; one loop per run folder at a time. Ownership: the
// loop refers to the module, the optimiser and options.config, which must
// outlive it; the generator handle shares its state with the caller's.
// Errors: absl::Status from Start (FailedPrecondition for an existing run
// without `resume`, InvalidArgument without a config or steps, the archive's
// and the file system's errors otherwise), from Log (Internal for a file not
// in options.logs) and from Checkpoint; curves are illustrations and their
// errors are ignored.
#ifndef VTE_TRAIN_EPOCH_LOOP_H_
#define VTE_TRAIN_EPOCH_LOOP_H_

#include <ATen/core/Generator.h>
#include <google/protobuf/message.h>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "vte/dist/process_group.h"
#include "vte/plot/plot.h"
#include "vte/train/checkpoint_folder.h"
#include "vte/util/csv_writer.h"
#include "vte/util/progress.h"
#include "vte/util/status_macros.h"

namespace torch {
namespace nn {
class Module;
}  // namespace nn
namespace optim {
class Optimizer;
}  // namespace optim
}  // namespace torch

namespace vte {

// ---------------------------------------------------------------------------
// an epoch over rows

// 0, 1, ..., n - 1.
std::vector<int> Rows(int64_t n);

// ceil(rows / batch): the steps of one epoch (batch > 0).
int64_t BatchesPerEpoch(int64_t rows, int64_t batch);

// Batch `index` of an epoch that visits `order` in batches of `batch`:
// order[index * batch, min(order.size(), (index + 1) * batch)).
std::vector<int> BatchRows(const std::vector<int>& order, int64_t batch,
                           int64_t index);

// ---------------------------------------------------------------------------
// outputs

// A CSV of the run folder: `file` (e.g. "train.csv") with its header.
struct LossLog {
  std::string file;
  std::vector<std::string> columns;
};

// A line chart of columns of a run folder's CSV: one series (legend name,
// column) per entry of `series` against `x_column`.
struct LossCurve {
  std::string csv;  // file names inside the run folder
  std::string svg;
  std::string x_column;
  std::vector<std::pair<std::string, std::string>> series;
  ChartOptions chart;
};

// Draws out_dir/curve.svg from out_dir/curve.csv; nothing when the CSV is
// missing or has no rows. Write errors are ignored.
void DrawLossCurve(const std::string& out_dir, const LossCurve& curve);

// ---------------------------------------------------------------------------
// the loop

struct EpochLoopOptions {
  std::string out_dir;
  std::string label;  // the progress line's, e.g. "vte Hopper-v4"
  int64_t steps_per_epoch = 1;
  int64_t epochs = 0;
  // The unit of stop_after and checkpoint_every, of checkpoint names
  // (checkpoints/ckpt-<unit>) and of the first CSV column the logs are cut
  // back to on resume. With kEpochs the trainer stops only at epoch ends.
  enum class Count { kSteps, kEpochs };
  Count count = Count::kEpochs;
  int64_t stop_after = -1;  // units in this process; -1 = to the end
  int64_t checkpoint_every = 1;
  int keep_checkpoints = 2;
  bool resume = false;
  bool progress = true;
  // Rank 0 of a data-parallel run writes; the other ranks (false) open and
  // resume from the same folder but write nothing to it: no config, logs,
  // curves, checkpoints or progress line.
  bool writer = true;
  // The module and optimiser archive in each checkpoint folder, and the key
  // of the module in it (vte/nn/module_archive.h).
  std::string model_file = "state.pt";
  std::string model_key = "model";
  // Written as config.pbtxt by a new run and into every checkpoint's
  // config_text; required.
  const google::protobuf::Message* config = nullptr;
  std::vector<LossLog> logs;
  std::vector<LossCurve> curves;  // drawn by DrawCurves
  // The origin of this process's wall time (default: Start), e.g. the
  // beginning of a trainer that prepares data first.
  std::optional<absl::Time> started;
  std::function<absl::Time()> clock = [] { return absl::Now(); };
};

// The state-proto-independent part of EpochLoop.
class EpochLoopBase {
 public:
  EpochLoopBase(const EpochLoopBase&) = delete;
  EpochLoopBase& operator=(const EpochLoopBase&) = delete;
  ~EpochLoopBase();

  bool resumed() const { return !resumed_from_.empty(); }
  const std::string& resumed_from() const { return resumed_from_; }  // folder

  // Not stopped early and not at the end of this process's share.
  bool Running() const { return !stopped_ && step_ < stop_at_; }
  // Stopped early or all epochs done.
  bool finished() const { return stopped_ || step_ >= total_steps_; }
  bool stopped() const { return stopped_; }

  int64_t step() const { return step_; }  // optimiser steps done, all runs
  int64_t total_steps() const { return total_steps_; }
  int64_t steps_per_epoch() const { return options_.steps_per_epoch; }
  int64_t epoch() const { return step_ / options_.steps_per_epoch; }
  int64_t step_in_epoch() const { return step_ % options_.steps_per_epoch; }

  // Counts one optimiser step.
  void StepDone() { ++step_; }
  // Early stop: the run is finished after this step.
  void Stop() { stopped_ = true; }
  // The step just done is a multiple of `steps` or the last one.
  bool EveryStep(int64_t steps) const {
    return step_ % steps == 0 || step_ == total_steps_;
  }
  // A checkpoint is due after the step just done.
  bool CheckpointDue() const;

  // Training seconds over all runs of this folder.
  double wall_seconds() const;
  // Steps per second in this process (0 before the first one).
  double steps_per_second() const;
  // Seconds per epoch in this process (0 before the first step).
  double seconds_per_epoch() const;

  // Appends `row` to the log of options.logs named `file`.
  absl::Status Log(const std::string& file, const std::vector<double>& row);
  void DrawCurves() const;

  // The progress line (when options.progress).
  void Progress(const std::string& tail);
  void Finish(const std::string& tail);
  // "paused after epoch 2", "early stop after epoch 3", "done after epoch 4"
  // (or "step" with Count::kSteps).
  std::string Summary() const;

 protected:
  // `generator`: default = the default CPU generator.
  EpochLoopBase(EpochLoopOptions options, torch::nn::Module& module,
                torch::optim::Optimizer& optimizer,
                std::optional<at::Generator> generator);

  const EpochLoopOptions& options() const { return options_; }

  // A fresh run or one resumed from the checkpoint `dir` (empty = fresh)
  // with the loop's part of its state.
  struct ResumePoint {
    std::string dir;
    int64_t step = 0;
    double wall_seconds = 0;
    bool stopped = false;
    std::string generator_state;
  };
  absl::Status PrepareFolder();
  absl::Status Open(const ResumePoint& from);

  // Creates the .tmp folder of the due checkpoint, saves the module and
  // optimiser into it and fills the loop's fields; returns the folder.
  struct CheckpointFields {
    std::string dir;
    std::string generator_state;
    double wall_seconds = 0;
    std::string config_text;
  };
  absl::StatusOr<CheckpointFields> BeginDueCheckpoint();
  int64_t checkpoint_id() const;

 private:
  const EpochLoopOptions options_;
  torch::nn::Module& module_;
  torch::optim::Optimizer& optimizer_;
  at::Generator generator_;
  int64_t total_steps_ = 0;
  int64_t step_ = 0;
  int64_t stop_at_ = 0;
  int64_t first_step_ = 0;  // of this process
  bool stopped_ = false;
  double wall_before_ = 0;  // training seconds of earlier runs
  absl::Time started_;      // wall time origin of this process
  absl::Time loop_started_;
  std::string resumed_from_;
  std::map<std::string, std::unique_ptr<CsvWriter>> logs_;
  std::unique_ptr<ProgressLine> progress_;
};

// The loop with its checkpoint proto `State`, which has the fields step,
// torch_generator, wall_seconds, stopped, files and config_text (the
// trainer's own fields beside them).
template <typename State>
class EpochLoop : public EpochLoopBase {
 public:
  // `generator`: the torch generator the algorithm draws noise from
  // (default: the default CPU generator).
  EpochLoop(EpochLoopOptions options, torch::nn::Module& module,
            torch::optim::Optimizer& optimizer,
            std::optional<at::Generator> generator = std::nullopt);

  // Resumes or starts; see the file comment. Call once, before anything
  // else.
  absl::Status Start();

  // The checkpoint resumed from (default when not resumed()).
  const State& state() const { return state_; }

  // Writes the due checkpoint: the loop's fields, the module and optimiser
  // archive, then `fill` completes the state (and may add files to the
  // folder `dir`, listing them with AddFileDigest).
  using Fill = absl::FunctionRef<absl::Status(const std::string& dir, State*)>;
  absl::Status Checkpoint(Fill fill);

 private:
  State state_;
};

// A data-parallel run stops early where its rank 0 does (rank 0's Stop
// is broadcast; the other ranks' own verdicts are overridden). Nothing
// without a group. The group's collective errors.
absl::Status AgreeOnStop(ProcessGroup* group, EpochLoopBase& loop);

// ---------------------------------------------------------------------------
// implementation

template <typename State>
EpochLoop<State>::EpochLoop(EpochLoopOptions options, torch::nn::Module& module,
                            torch::optim::Optimizer& optimizer,
                            std::optional<at::Generator> generator)
    : EpochLoopBase(std::move(options), module, optimizer,
                    std::move(generator)) {}

template <typename State>
absl::Status EpochLoop<State>::Start() {
  VTE_RETURN_IF_ERROR(PrepareFolder());
  auto latest = NewestValidCheckpoint(options().out_dir, &state_);
  VTE_RETURN_IF_ERROR(
      RefuseToOverwrite(options().out_dir, latest.ok(), options().resume));
  if (!latest.ok()) {
    state_.Clear();
    return Open(ResumePoint{});
  }
  return Open({*latest, state_.step(), state_.wall_seconds(), state_.stopped(),
               state_.torch_generator()});
}

template <typename State>
absl::Status EpochLoop<State>::Checkpoint(Fill fill) {
  if (!options().writer) return absl::OkStatus();
  VTE_ASSIGN_OR_RETURN(const CheckpointFields f, BeginDueCheckpoint());
  State s;
  s.set_step(step());
  s.set_torch_generator(f.generator_state);
  s.set_wall_seconds(f.wall_seconds);
  s.set_stopped(stopped());
  VTE_RETURN_IF_ERROR(
      AddFileDigest(f.dir, options().model_file, s.mutable_files()));
  VTE_RETURN_IF_ERROR(fill(f.dir, &s));
  s.set_config_text(f.config_text);
  return CommitCheckpoint(options().out_dir, checkpoint_id(), s,
                          options().keep_checkpoints)
      .status();
}

}  // namespace vte

#endif  // VTE_TRAIN_EPOCH_LOOP_H_
