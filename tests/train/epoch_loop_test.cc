// The offline epoch loop driven by a toy trainer (a linear regression with
// Adam, torch noise and a vte::Rng stream, like the real trainers): resuming
// equals an uninterrupted run, in steps and in epochs; stop_after pauses after
// that many units; an early stop finishes and checkpoints the run; the wall
// time of an injected clock accumulates across resumes; logs and curves.
#include "vte/train/epoch_loop.h"

#include <gtest/gtest.h>
#include <torch/torch.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/time.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/random.h"
#include "vte/v1/checkpoint.pb.h"
#include "vte/v1/pipeline_config.pb.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using Count = EpochLoopOptions::Count;
using vte::v1::VteTrainingCheckpoint;

constexpr int kRows = 10, kBatch = 4;  // 3 steps per epoch, the last short

std::string FreshDir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/epoch_loop_test_" + name +
                        "_" + std::to_string(::getpid());
  fs::remove_all(d);
  return d;
}

struct ToyRun {
  std::vector<float> weights;
  int64_t step = 0;
  bool resumed = false;
  bool stopped = false;
  bool finished = false;
  std::string summary;
};

// What the toy trainer is asked to do beyond the loop's options.
struct ToyPlan {
  int64_t stop_early_at_step = -1;  // loop.Stop() after this step
  absl::Time* clock = nullptr;      // advanced by one second per step
};

// Batches of a per-epoch seeded order (resumable mid-epoch), noise from a
// torch generator the loop checkpoints, a loss weight jitter from an Rng
// stream the trainer checkpoints through `fill`. Logs one row per unit.
absl::StatusOr<ToyRun> TrainToy(EpochLoopOptions options,
                                const ToyPlan& plan = {}) {
  torch::manual_seed(1);
  torch::nn::Linear net(3, 1);
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(0.05));
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(7);
  Rng jitter(3);
  const torch::Tensor x = torch::linspace(-1, 1, kRows * 3).reshape({kRows, 3});
  const torch::Tensor y = x.matmul(torch::tensor({1.0f, -2.0f, 0.5f})) + 0.3;
  vte::v1::PipelineConfig config;
  config.set_env("toy");
  const bool by_steps = options.count == Count::kSteps;
  options.config = &config;
  options.steps_per_epoch = BatchesPerEpoch(kRows, kBatch);
  options.progress = false;
  options.logs = {{"train.csv", {"unit", "step", "loss", "wall_seconds"}}};
  options.curves = {
      {"train.csv", "loss_curve.svg", "step", {{"toy loss", "loss"}}, {}}};
  if (plan.clock != nullptr) options.clock = [&plan] { return *plan.clock; };
  EpochLoop<VteTrainingCheckpoint> loop(options, *net, opt, gen);
  const absl::Status started = loop.Start();
  if (!started.ok()) return started;
  if (loop.resumed()) jitter.set_state(FromProto(loop.state().rng()));
  double sum = 0;
  int64_t steps = 0;
  while (loop.Running()) {
    std::vector<int> order = Rows(kRows);
    Rng order_rng(100 + static_cast<uint64_t>(loop.epoch()));
    Shuffle(order, order_rng);
    const std::vector<int> rows =
        BatchRows(order, kBatch, loop.step_in_epoch());
    const torch::Tensor idx =
        torch::tensor(std::vector<int64_t>(rows.begin(), rows.end()));
    const torch::Tensor xb =
        x.index_select(0, idx) +
        0.01 * torch::randn({static_cast<int64_t>(rows.size()), 3}, gen);
    const torch::Tensor loss =
        (net->forward(xb).squeeze(1) - y.index_select(0, idx)).pow(2).mean();
    opt.zero_grad();
    (loss * (0.5 + jitter.Uniform())).backward();
    opt.step();
    loop.StepDone();
    if (plan.clock != nullptr) *plan.clock += absl::Seconds(1);
    sum += loss.item<double>();
    ++steps;
    if (loop.step() == plan.stop_early_at_step) loop.Stop();
    if (by_steps || loop.step_in_epoch() == 0 || loop.stopped()) {
      const double unit = by_steps ? loop.step() : loop.epoch();
      const absl::Status logged =
          loop.Log("train.csv", {unit, static_cast<double>(loop.step()),
                                 sum / steps, loop.wall_seconds()});
      if (!logged.ok()) return logged;
      sum = 0;
      steps = 0;
    }
    if (loop.CheckpointDue()) {
      const absl::Status saved =
          loop.Checkpoint([&](const std::string&, VteTrainingCheckpoint* s) {
            s->set_epoch(static_cast<int32_t>(loop.epoch()));
            ToProto(jitter.state(), s->mutable_rng());
            return absl::OkStatus();
          });
      if (!saved.ok()) return saved;
    }
  }
  loop.DrawCurves();
  ToyRun run;
  const torch::Tensor w =
      torch::cat({net->weight.flatten(), net->bias.flatten()}).contiguous();
  run.weights.assign(w.data_ptr<float>(), w.data_ptr<float>() + w.numel());
  run.step = loop.step();
  run.resumed = loop.resumed();
  run.stopped = loop.stopped();
  run.finished = loop.finished();
  run.summary = loop.Summary();
  return run;
}

EpochLoopOptions Options(const std::string& dir, Count count) {
  EpochLoopOptions o;
  o.out_dir = dir;
  o.label = "toy";
  o.epochs = 4;
  o.count = count;
  o.checkpoint_every = 2;
  return o;
}

std::vector<double> Column(const std::string& dir, const std::string& name) {
  auto t = CsvWriter::Read(dir + "/train.csv");
  EXPECT_TRUE(t.ok()) << t.status();
  std::vector<double> v;
  if (!t.ok()) return v;
  for (const auto& row : t->rows) v.push_back(row[t->Column(name)]);
  return v;
}

// The name and state of the newest checkpoint, without its wall time and
// the archive's digest (torch's archive of optimiser state is not
// byte-stable; the weights are compared on their own).
std::string NewestState(const std::string& dir) {
  const std::vector<std::string> dirs = CheckpointDirsNewestFirst(dir);
  EXPECT_FALSE(dirs.empty());
  if (dirs.empty()) return "";
  auto s = ReadTextProto<VteTrainingCheckpoint>(dirs.front() + "/state.pbtxt");
  EXPECT_TRUE(s.ok()) << s.status();
  s->clear_wall_seconds();
  for (auto& f : *s->mutable_files()) {
    f.clear_size();
    f.clear_fnv1a64();
  }
  return absl::StrCat(fs::path(dirs.front()).filename().string(), "\n",
                      s->SerializeAsString());
}

std::string WholeDir(Count count) {
  return FreshDir(count == Count::kSteps ? "whole_steps" : "whole_epochs");
}

// Equal up to the 10 significant digits a resumed log keeps of the rows
// before its checkpoint.
void ExpectSameLog(const std::vector<double>& a, const std::vector<double>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i)
    EXPECT_NEAR(a[i], b[i], 1e-9 * std::abs(b[i])) << "row " << i;
}

class ResumeTest : public ::testing::TestWithParam<Count> {};

TEST_P(ResumeTest, ResumingEqualsAnUninterruptedRun) {
  const Count count = GetParam();
  const bool by_steps = count == Count::kSteps;
  const std::string whole_dir = WholeDir(count);
  auto whole = TrainToy(Options(whole_dir, count));
  ASSERT_TRUE(whole.ok()) << whole.status();
  EXPECT_EQ(whole->step, 12);
  EXPECT_TRUE(whole->finished);
  EXPECT_FALSE(whole->stopped);
  EXPECT_EQ(whole->summary,
            by_steps ? "done after step 12" : "done after epoch 4");

  // paused after 5 steps (the last checkpoint at step 4) or 3 epochs (at 2)
  EpochLoopOptions part = Options(FreshDir("parts"), count);
  part.stop_after = by_steps ? 5 : 3;
  auto paused = TrainToy(part);
  ASSERT_TRUE(paused.ok()) << paused.status();
  EXPECT_EQ(paused->step, by_steps ? 5 : 9);
  EXPECT_FALSE(paused->finished);
  EXPECT_EQ(paused->summary,
            by_steps ? "paused after step 5" : "paused after epoch 3");
  const std::vector<std::string> ckpts =
      CheckpointDirsNewestFirst(part.out_dir);
  ASSERT_FALSE(ckpts.empty());
  EXPECT_EQ(fs::path(ckpts.front()).filename().string(),
            by_steps ? "ckpt-0000000004" : "ckpt-0000000002");

  // a second start needs `resume`; then the steps after the checkpoint are
  // redone and the run ends exactly where the uninterrupted one did
  part.stop_after = -1;
  EXPECT_EQ(TrainToy(part).status().code(),
            absl::StatusCode::kFailedPrecondition);
  part.resume = true;
  auto resumed = TrainToy(part);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_TRUE(resumed->resumed);
  EXPECT_TRUE(resumed->finished);
  EXPECT_EQ(resumed->step, 12);
  EXPECT_EQ(resumed->weights, whole->weights);
  EXPECT_EQ(Column(part.out_dir, "unit"), Column(whole_dir, "unit"));
  EXPECT_EQ(Column(part.out_dir, "step"), Column(whole_dir, "step"));
  ExpectSameLog(Column(part.out_dir, "loss"), Column(whole_dir, "loss"));
  EXPECT_EQ(Column(part.out_dir, "loss").back(),
            Column(whole_dir, "loss").back());
  EXPECT_TRUE(NewestState(part.out_dir) == NewestState(whole_dir))
      << "the final checkpoints differ";
  EXPECT_TRUE(FileExists(part.out_dir + "/loss_curve.svg"));
}

TEST_P(ResumeTest, EarlyStopFinishesAndCheckpointsTheRun) {
  const Count count = GetParam();
  const bool by_steps = count == Count::kSteps;
  EpochLoopOptions o = Options(FreshDir("early"), count);
  ToyPlan plan;
  plan.stop_early_at_step = by_steps ? 5 : 6;  // mid-epoch / end of epoch 2
  auto stopped = TrainToy(o, plan);
  ASSERT_TRUE(stopped.ok()) << stopped.status();
  EXPECT_TRUE(stopped->stopped);
  EXPECT_TRUE(stopped->finished);
  EXPECT_EQ(stopped->step, plan.stop_early_at_step);
  EXPECT_EQ(stopped->summary,
            by_steps ? "early stop after step 5" : "early stop after epoch 2");
  // checkpointed although not at a multiple of checkpoint_every (steps)
  const std::vector<std::string> ckpts = CheckpointDirsNewestFirst(o.out_dir);
  ASSERT_FALSE(ckpts.empty());
  EXPECT_EQ(fs::path(ckpts.front()).filename().string(),
            by_steps ? "ckpt-0000000005" : "ckpt-0000000002");
  auto state =
      ReadTextProto<VteTrainingCheckpoint>(ckpts.front() + "/state.pbtxt");
  ASSERT_TRUE(state.ok()) << state.status();
  EXPECT_TRUE(state->stopped());
  EXPECT_EQ(state->step(), plan.stop_early_at_step);

  // resuming a stopped run trains no further
  o.resume = true;
  auto again = TrainToy(o);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_TRUE(again->resumed);
  EXPECT_TRUE(again->stopped);
  EXPECT_EQ(again->step, stopped->step);
  EXPECT_EQ(again->weights, stopped->weights);
}

INSTANTIATE_TEST_SUITE_P(StepsAndEpochs, ResumeTest,
                         ::testing::Values(Count::kSteps, Count::kEpochs));

TEST(EpochLoopTest, StopAfterAdvancesThatManyEpochsPerRun) {
  auto whole = TrainToy(Options(FreshDir("one_go"), Count::kEpochs));
  ASSERT_TRUE(whole.ok()) << whole.status();
  EpochLoopOptions o = Options(FreshDir("epoch_by_epoch"), Count::kEpochs);
  o.checkpoint_every = 1;
  o.stop_after = 0;  // nothing to do, but a started run
  auto none = TrainToy(o);
  ASSERT_TRUE(none.ok()) << none.status();
  EXPECT_EQ(none->step, 0);
  EXPECT_FALSE(none->finished);
  EXPECT_TRUE(FileExists(o.out_dir + "/config.pbtxt"));
  o.resume = true;  // (with no checkpoint yet it starts afresh)
  o.stop_after = 1;
  for (int epoch = 1; epoch <= 4; ++epoch) {
    auto run = TrainToy(o);
    ASSERT_TRUE(run.ok()) << run.status();
    EXPECT_EQ(run->step, 3 * epoch);
    EXPECT_EQ(run->finished, epoch == 4);
    if (epoch == 4) {
      EXPECT_EQ(run->weights, whole->weights);
    }
  }
  auto after = TrainToy(o);  // finished: stays where it is
  ASSERT_TRUE(after.ok()) << after.status();
  EXPECT_EQ(after->step, 12);
  EXPECT_EQ(after->summary, "done after epoch 4");
}

TEST(EpochLoopTest, WallTimeOfTheInjectedClockAccumulatesAcrossResumes) {
  absl::Time now = absl::UnixEpoch();
  ToyPlan plan;
  plan.clock = &now;
  const std::string whole_dir = FreshDir("clock_whole");
  ASSERT_TRUE(TrainToy(Options(whole_dir, Count::kEpochs), plan).ok());
  EpochLoopOptions part = Options(FreshDir("clock_parts"), Count::kEpochs);
  part.stop_after = 3;  // 9 s, checkpoint at epoch 2 (6 s)
  ASSERT_TRUE(TrainToy(part, plan).ok());
  now += absl::Hours(1);  // time between the two processes does not count
  part.stop_after = -1;
  part.resume = true;
  ASSERT_TRUE(TrainToy(part, plan).ok());
  for (const std::string& dir : {whole_dir, part.out_dir}) {
    auto state = ReadTextProto<VteTrainingCheckpoint>(
        CheckpointDirsNewestFirst(dir).front() + "/state.pbtxt");
    ASSERT_TRUE(state.ok()) << state.status();
    EXPECT_EQ(state->wall_seconds(), 12.0) << dir;
    EXPECT_EQ(Column(dir, "wall_seconds"), (std::vector<double>{3, 6, 9, 12}))
        << dir;
  }
}

TEST(EpochLoopTest, WritesTheConfigOnceAndIntoEveryCheckpoint) {
  const std::string dir = FreshDir("config");
  ASSERT_TRUE(TrainToy(Options(dir, Count::kEpochs)).ok());
  auto written = ReadFile(dir + "/config.pbtxt");
  ASSERT_TRUE(written.ok()) << written.status();
  EXPECT_EQ(*written, "env: \"toy\"\n");
  for (const std::string& ckpt : CheckpointDirsNewestFirst(dir)) {
    auto state = ReadTextProto<VteTrainingCheckpoint>(ckpt + "/state.pbtxt");
    ASSERT_TRUE(state.ok()) << state.status();
    EXPECT_EQ(state->config_text(), *written);
    ASSERT_EQ(state->files_size(), 1);
    EXPECT_EQ(state->files(0).name(), "state.pt");
  }
  EXPECT_EQ(CheckpointDirsNewestFirst(dir).size(), 2u);  // keep_checkpoints
  auto svg = ReadFile(dir + "/loss_curve.svg");
  ASSERT_TRUE(svg.ok()) << svg.status();
  EXPECT_NE(svg->find("toy loss"), std::string::npos);
}

TEST(EpochLoopTest, BatchesCoverAnEpochWithAShortLastOne) {
  EXPECT_EQ(BatchesPerEpoch(10, 4), 3);
  EXPECT_EQ(BatchesPerEpoch(8, 4), 2);
  const std::vector<int> order = {9, 8, 7, 6, 5, 4, 3, 2, 1, 0};
  EXPECT_EQ(BatchRows(order, 4, 0), (std::vector<int>{9, 8, 7, 6}));
  EXPECT_EQ(BatchRows(order, 4, 2), (std::vector<int>{1, 0}));
  EXPECT_EQ(Rows(3), (std::vector<int>{0, 1, 2}));
}

TEST(EpochLoopTest, DrawLossCurveSkipsAMissingLog) {
  const std::string dir = FreshDir("no_log");
  ASSERT_TRUE(MakeDirectories(dir).ok());
  DrawLossCurve(dir, {"train.csv", "curve.svg", "step", {{"a", "a"}}, {}});
  EXPECT_FALSE(FileExists(dir + "/curve.svg"));
}

}  // namespace
}  // namespace vte
