// `vte-trainer vte`, `love`, `gcpc` and `heads` data-parallel: two ranks
// (processes on a local port) train what one process does, rank 0 alone
// writes the run folder, a run paused by two ranks finishes on one, and a
// killed rank is named by the other.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/time/time.h"
#include "tests/bundle/bundle_fixture.h"
#include "tests/test_util/free_port.h"
#include "tests/test_util/wait_until.h"
#include "tests/trainer/tiny_pipeline.h"
#include "tests/trainer/trainer_process.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/models/gcpc.h"
#include "vte/models/heads.h"
#include "vte/models/love_training.h"
#include "vte/models/vte_training.h"
#include "vte/rl/iq_learn.h"
#include "vte/rl/iq_learn_training.h"
#include "vte/rl/sac.h"
#include "vte/rl/sac_training.h"
#include "vte/train/checkpoint_folder.h"
#include "vte/util/child_process.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/v1/checkpoint.pb.h"
#include "vte/v1/gcpc_config.pb.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using v1::ModelManifest;
using v1::TrainingCheckpoint;

// Largest |a - b| over two lists of tensors of the same shapes.
double MaxDistance(const std::vector<torch::Tensor>& a,
                   const std::vector<torch::Tensor>& b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i)
    worst = std::max(worst, (a[i] - b[i]).abs().max().item<double>());
  return worst;
}

// The trainer binary and `command_line` split at spaces.
std::vector<std::string> TrainerArgv(const std::string& command_line) {
  std::vector<std::string> argv = {VTE_TRAINER_BINARY};
  for (absl::string_view a :
       absl::StrSplit(command_line, ' ', absl::SkipEmpty()))
    argv.emplace_back(a);
  return argv;
}

// The off-policy part of the tiny SAC and IQ-Learn configs: 600 Hopper
// steps, 400 updates of batch 32.
constexpr char kTinyOffPolicy[] = R"pb(
  off_policy {
    env: "hopper"
    seed: 3
    total_steps: 600
    learning_starts: 200
    hidden_width: 32
    hidden_layers: 2
    batch_size: 32
    actor_lr: 1e-3
    critic_lr: 1e-3
    gamma: 0.99
    tau: 0.005
    buffer_capacity: 2000
    updates_per_step: 1
    eval_every: 300
    checkpoint_every: 300
    keep_checkpoints: 2
    torch_threads: 1
  }
)pb";

class DistributedStageTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        (fs::temp_directory_path() /
         absl::StrCat(
             "vte_distributed_stage_test_", getpid(), "_",
             ::testing::UnitTest::GetInstance()->current_test_info()->name()))
            .string();
    ASSERT_NO_FATAL_FAILURE(testing::MakeTinyPipelineFolder(dir_));
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::vector<std::string> VteArgs(const std::string& out) const {
    return {VTE_TRAINER_BINARY,
            "vte",
            "--config",
            dir_ + "/pipeline.pbtxt",
            "--dataset",
            dir_ + "/levels.h5",
            "--out",
            out,
            "--baseline",
            "vte-mlp",
            "--quiet"};
  }

  // `world` ranks of `vte-trainer <argv_of(rank)>`, each told its rank,
  // the world size and a free port, logging to <log_prefix>.rank<r>.log.
  static std::vector<std::unique_ptr<ChildProcess>> SpawnRanks(
      int world, const std::string& log_prefix,
      const std::function<std::vector<std::string>(int)>& argv_of) {
    const int port = testing::FreePort();
    std::vector<std::unique_ptr<ChildProcess>> ranks;
    for (int r = 0; r < world; ++r) {
      std::vector<std::string> argv = argv_of(r);
      for (const std::string& a :
           {std::string("--rank"), absl::StrCat(r), std::string("--world_size"),
            absl::StrCat(world), std::string("--master_port"),
            absl::StrCat(port)}) {
        argv.push_back(a);
      }
      const std::string log = absl::StrCat(log_prefix, ".rank", r, ".log");
      auto child = ChildProcess::Spawn(argv, {log, log});
      EXPECT_TRUE(child.ok()) << child.status();
      if (child.ok()) ranks.push_back(std::move(*child));
    }
    return ranks;
  }

  // Waits for every rank; their exit codes (-1: still running after
  // `timeout`), with the log of any that failed.
  static std::vector<int> WaitForRanks(
      std::vector<std::unique_ptr<ChildProcess>>& ranks,
      absl::Duration timeout = absl::Seconds(240)) {
    std::vector<int> codes;
    for (auto& r : ranks) {
      auto code = r->Wait(timeout);
      EXPECT_TRUE(code.ok()) << code.status();
      if (code.ok() && *code != 0) ADD_FAILURE() << r->LogTail();
      codes.push_back(code.ok() ? *code : -1);
    }
    return codes;
  }

  // `world` ranks of `vte-trainer vte` (plus `extra` flags) into `out`;
  // their exit codes.
  std::vector<int> RunRanks(int world, const std::string& out,
                            const std::vector<std::string>& extra = {}) {
    auto ranks = SpawnRanks(world, out, [&](int) {
      std::vector<std::string> argv = VteArgs(out);
      argv.insert(argv.end(), extra.begin(), extra.end());
      return argv;
    });
    return WaitForRanks(ranks);
  }

  // Once out/train.csv has two rows, kills rank 1 of `ranks` without a word
  // and expects rank 0 to stop within a minute, failing, naming it.
  static void KillRankOneAndExpectItNamed(
      std::vector<std::unique_ptr<ChildProcess>>& ranks,
      const std::string& out) {
    ASSERT_EQ(ranks.size(), 2u);
    ASSERT_TRUE(testing::WaitUntil(
        [&] {
          auto log = CsvWriter::Read(out + "/train.csv");
          return log.ok() && log->rows.size() >= 2;
        },
        absl::Seconds(120)))
        << ranks[0]->LogTail();
    ranks[1]->Kill();
    auto code = ranks[0]->Wait(absl::Seconds(60));
    ASSERT_TRUE(code.ok()) << "rank 0 did not stop: " << code.status();
    EXPECT_NE(*code, 0);
    EXPECT_NE(ranks[0]->LogTail().find("rank 1 stopped"), std::string::npos)
        << ranks[0]->LogTail();
  }

  // Largest |a - b| over the two runs' VTE weights.
  static double WeightDistance(const std::string& a, const std::string& b) {
    auto ra = LoadVteRun(a), rb = LoadVteRun(b);
    EXPECT_TRUE(ra.ok()) << ra.status();
    EXPECT_TRUE(rb.ok()) << rb.status();
    if (!ra.ok() || !rb.ok()) return 1e9;
    return MaxDistance(ra->model->parameters(), rb->model->parameters());
  }

  std::string dir_;
};

TEST_F(DistributedStageTest, TwoRanksTrainTheVteOneRankDoes) {
  const testing::TrainerOutcome one = testing::RunTrainer(absl::StrCat(
      "vte --config ", dir_, "/pipeline.pbtxt --dataset ", dir_,
      "/levels.h5 --out ", dir_, "/one --baseline vte-mlp --quiet"));
  ASSERT_EQ(one.rc, 0) << one.output;
  ASSERT_EQ(RunRanks(2, dir_ + "/two"), (std::vector<int>{0, 0}));
  // float32 gradients summed in another order, through the tiny config's
  // Adam steps
  const double distance = WeightDistance(dir_ + "/one", dir_ + "/two");
  std::printf("max |w(1 rank) - w(2 ranks)| = %.3g\n", distance);
  EXPECT_LT(distance, 2e-4);
  // one train.csv, written by rank 0 alone, as long as one process's
  auto log1 = CsvWriter::Read(dir_ + "/one/train.csv");
  auto log2 = CsvWriter::Read(dir_ + "/two/train.csv");
  ASSERT_TRUE(log1.ok() && log2.ok());
  EXPECT_EQ(log1->rows.size(), log2->rows.size());
}

// LOVE's batch statistics are the global batch's on every rank
// (LoveShard): 2 ranks train the extractor one process does, through the
// same hard boundary and skill choices, and rank 0 alone writes the run.
TEST_F(DistributedStageTest, TwoRanksTrainTheLoveOneRankDoes) {
  const std::string common =
      absl::StrCat("love --config ", dir_, "/pipeline.pbtxt --dataset ", dir_,
                   "/levels.h5 --quiet");
  const testing::TrainerOutcome one =
      testing::RunTrainer(absl::StrCat(common, " --out ", dir_, "/love1"));
  ASSERT_EQ(one.rc, 0) << one.output;
  auto ranks = SpawnRanks(2, dir_ + "/love", [&](int) {
    std::vector<std::string> argv = TrainerArgv(common);
    argv.push_back("--out");
    argv.push_back(dir_ + "/love2");
    return argv;
  });
  ASSERT_EQ(WaitForRanks(ranks, absl::Seconds(120)), (std::vector<int>{0, 0}));
  auto a = LoadTrainedLove(dir_ + "/love1");
  auto b = LoadTrainedLove(dir_ + "/love2");
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_EQ(a->manifest.metrics().at("love_best_step"),
            b->manifest.metrics().at("love_best_step"));
  const double worst =
      MaxDistance(a->love->parameters(), b->love->parameters());
  std::printf("love: max |w(1 rank) - w(2 ranks)| = %.3g\n", worst);
  EXPECT_LT(worst, 1e-4);
  // one train.csv (rank 0's) with the global batch's terms, step by step
  auto log1 = CsvWriter::Read(dir_ + "/love1/train.csv");
  auto log2 = CsvWriter::Read(dir_ + "/love2/train.csv");
  ASSERT_TRUE(log1.ok() && log2.ok());
  ASSERT_EQ(log1->rows.size(), log2->rows.size());
  for (const char* column : {"loss", "recon", "infocost", "segments"}) {
    const int c = log1->Column(column);
    ASSERT_GE(c, 0) << column;
    for (size_t r = 0; r < log1->rows.size(); ++r) {
      EXPECT_NEAR(log1->rows[r][c], log2->rows[r][c],
                  1e-3 * std::max(1.0, std::abs(log1->rows[r][c])))
          << column << " row " << r + 1;
    }
  }
}

// bc-policy: 2 ranks clone the policy 1 rank does, and rank 0 alone
// exports it (one new version).
TEST_F(DistributedStageTest, TwoRanksCloneThePolicyOneRankDoes) {
  testing::TinyDims dims;
  dims.obs = testing::kObs;
  dims.act = testing::kAct;
  int64_t version = 0;
  testing::MakeAndExportBundle(ModelManifest::VTE, false, dir_ + "/models",
                               "hopper", &version, dims);
  auto argv_for = [&](const std::string& name) {
    return std::vector<std::string>{
        VTE_TRAINER_BINARY, "bc-policy",
        "--bundle",         absl::StrCat(dir_, "/models/hopper/", version),
        "--dataset",        dir_ + "/levels.h5",
        "--out_root",       dir_ + "/" + name,
        "--work_dir",       dir_ + "/" + name + "_work",
        "--steps",          "150"};
  };
  auto one = SpawnRanks(1, dir_ + "/bc1", [&](int) { return argv_for("one"); });
  ASSERT_EQ(WaitForRanks(one, absl::Seconds(120)), (std::vector<int>{0}));
  auto two = SpawnRanks(2, dir_ + "/bc2", [&](int) { return argv_for("two"); });
  ASSERT_EQ(WaitForRanks(two, absl::Seconds(120)), (std::vector<int>{0, 0}));
  // rank 0's version, nothing from rank 1
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_ + "/two/hopper"),
                          fs::directory_iterator{}),
            1);
  EXPECT_NE(two[0]->LogTail().find("exported version"), std::string::npos);
  EXPECT_EQ(two[1]->LogTail().find("exported version"), std::string::npos);
  // the default policy: 2 x 256 on (x, the 3-dim embedding)
  auto a = LoadActor(dir_ + "/one_work/policy.pt", dims.obs + dims.emb,
                     dims.act, 2, 256);
  auto b = LoadActor(dir_ + "/two_work/policy.pt", dims.obs + dims.emb,
                     dims.act, 2, 256);
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok()) << b.status();
  const double worst = MaxDistance((*a)->parameters(), (*b)->parameters());
  std::printf("bc-policy: max |w(1 rank) - w(2 ranks)| = %.3g\n", worst);
  EXPECT_LT(worst, 2e-4);
}

// SAC data-parallel: each rank steps its own copy of the environment (the
// same seeds and actions) and computes half of every update; after 400
// updates on 600 Hopper steps both ranks hold what one process trains.
TEST_F(DistributedStageTest, TwoRanksTrainTheSacAgentOneRankDoes) {
  const std::string kSac = absl::StrCat(kTinyOffPolicy, R"pb(
    alpha_lr: 1e-3
    policy_frequency: 1
    autotune_alpha: true
    init_alpha: 1.0
    target_entropy_scale: 1.0
    eval_episodes: 2
  )pb");
  ASSERT_TRUE(WriteFileAtomically(dir_ + "/sac.pbtxt", kSac).ok());
  auto argv_for = [&](const std::string& out) {
    return std::vector<std::string>{VTE_TRAINER_BINARY,  "sac",   "--config",
                                    dir_ + "/sac.pbtxt", "--out", out};
  };
  auto one = SpawnRanks(1, dir_ + "/sac1",
                        [&](int) { return argv_for(dir_ + "/sac_one"); });
  ASSERT_EQ(WaitForRanks(one, absl::Seconds(120)), (std::vector<int>{0}));
  auto two = SpawnRanks(2, dir_ + "/sac2",
                        [&](int) { return argv_for(dir_ + "/sac_two"); });
  ASSERT_EQ(WaitForRanks(two, absl::Seconds(120)), (std::vector<int>{0, 0}));
  auto config = ReadSacConfig(dir_ + "/sac.pbtxt");
  ASSERT_TRUE(config.ok()) << config.status();
  const SacHyper hyper = SacHyper::FromConfig(*config);
  std::vector<std::vector<torch::Tensor>> weights;
  for (const std::string& out : {dir_ + "/sac_one", dir_ + "/sac_two"}) {
    auto latest = LatestValidCheckpoint(out);
    ASSERT_TRUE(latest.ok()) << latest.status();
    EXPECT_NE(fs::path(*latest).filename().string().find("600"),
              std::string::npos)
        << *latest;
    Sac sac(11, 3, hyper);
    ASSERT_TRUE(sac.Load(*latest + "/agent.pt").ok());
    EXPECT_EQ(sac.updates(), 400);
    std::vector<torch::Tensor> w = sac.actor()->parameters();
    for (const auto& p : sac.critic()->parameters()) w.push_back(p);
    weights.push_back(w);
  }
  const double worst = MaxDistance(weights[0], weights[1]);
  std::printf("sac: max |w(1 rank) - w(2 ranks)| = %.3g\n", worst);
  EXPECT_LT(worst, 1e-5);
  // rank 0's evaluations only, the same returns
  auto log1 = CsvWriter::Read(dir_ + "/sac_one/eval.csv");
  auto log2 = CsvWriter::Read(dir_ + "/sac_two/eval.csv");
  ASSERT_TRUE(log1.ok() && log2.ok());
  ASSERT_EQ(log1->rows.size(), 2u);
  ASSERT_EQ(log2->rows.size(), 2u);
  const int ret = log1->Column("eval_return_mean");
  for (size_t r = 0; r < 2; ++r)
    EXPECT_NEAR(log1->rows[r][ret], log2->rows[r][ret],
                1e-2 * std::abs(log1->rows[r][ret]) + 1e-3);
}

// Conditional IQ-Learn (Known-Abl conditioning) shares its updates as SAC
// does: 2 ranks end where 1 rank does, rank 0 alone evaluating.
TEST_F(DistributedStageTest, TwoRanksTrainTheIqLearnAgentOneRankDoes) {
  const std::string kIq = absl::StrCat(kTinyOffPolicy, R"pb(
    temperature: 0.01
    critic_loss: V0
    regularizer_alpha: 0.5
    actor_update_frequency: 1
    expert_episodes: ALL_EPISODES
    eval_episodes_per_demo: 1
  )pb");
  ASSERT_TRUE(WriteFileAtomically(dir_ + "/iq.pbtxt", kIq).ok());
  testing::TinyDims dims;
  dims.obs = testing::kObs;
  dims.act = testing::kAct;
  int64_t version = 0;
  testing::MakeAndExportBundle(ModelManifest::VTE, false, dir_ + "/models",
                               "hopper", &version, dims);
  auto argv_for = [&](const std::string& out) {
    return std::vector<std::string>{
        VTE_TRAINER_BINARY,
        "iq-learn",
        "--config",
        dir_ + "/iq.pbtxt",
        "--bundle",
        absl::StrCat(dir_, "/models/hopper/", version),
        "--dataset",
        dir_ + "/levels.h5",
        "--conditioning",
        "one_hot_level",
        "--quiet",
        "--out",
        out};
  };
  auto one = SpawnRanks(1, dir_ + "/iq1",
                        [&](int) { return argv_for(dir_ + "/iq_one"); });
  ASSERT_EQ(WaitForRanks(one, absl::Seconds(180)), (std::vector<int>{0}));
  auto two = SpawnRanks(2, dir_ + "/iq2",
                        [&](int) { return argv_for(dir_ + "/iq_two"); });
  ASSERT_EQ(WaitForRanks(two, absl::Seconds(180)), (std::vector<int>{0, 0}));
  auto config = ReadIqLearnConfig(dir_ + "/iq.pbtxt");
  ASSERT_TRUE(config.ok()) << config.status();
  std::vector<std::vector<torch::Tensor>> weights;
  for (const std::string& out : {dir_ + "/iq_one", dir_ + "/iq_two"}) {
    TrainingCheckpoint ckpt;
    auto latest = NewestValidCheckpoint(out, &ckpt);
    ASSERT_TRUE(latest.ok()) << latest.status();
    EXPECT_EQ(ckpt.step(), 600);
    IqLearn iq(testing::kObs, 3, testing::kAct,
               IqLearnHyper::FromConfig(*config));
    ASSERT_TRUE(iq.Load(*latest + "/agent.pt").ok());
    std::vector<torch::Tensor> w = iq.actor()->parameters();
    for (const auto& p : iq.critic()->parameters()) w.push_back(p);
    weights.push_back(w);
  }
  const double worst = MaxDistance(weights[0], weights[1]);
  std::printf("iq-learn: max |w(1 rank) - w(2 ranks)| = %.3g\n", worst);
  EXPECT_LT(worst, 1e-5);
  auto log1 = CsvWriter::Read(dir_ + "/iq_one/eval.csv");
  auto log2 = CsvWriter::Read(dir_ + "/iq_two/eval.csv");
  ASSERT_TRUE(log1.ok() && log2.ok());
  EXPECT_EQ(log1->rows.size(), log2->rows.size());
}

// The heads on one VTE-MLP run's embeddings: 2 ranks give 1 rank's heads.
TEST_F(DistributedStageTest, TwoRanksTrainTheHeadsOneRankDoes) {
  const std::string common = absl::StrCat(
      " --config ", dir_, "/pipeline.pbtxt --dataset ", dir_, "/levels.h5");
  ASSERT_EQ(testing::RunTrainer(absl::StrCat("vte", common, " --out ", dir_,
                                             "/mlp --baseline vte-mlp --quiet"))
                .rc,
            0);
  const testing::TrainerOutcome one = testing::RunTrainer(absl::StrCat(
      "heads", common, " --vte ", dir_, "/mlp --out ", dir_, "/heads1"));
  ASSERT_EQ(one.rc, 0) << one.output;
  auto ranks = SpawnRanks(2, dir_ + "/heads", [&](int) {
    return std::vector<std::string>{VTE_TRAINER_BINARY,
                                    "heads",
                                    "--config",
                                    dir_ + "/pipeline.pbtxt",
                                    "--dataset",
                                    dir_ + "/levels.h5",
                                    "--vte",
                                    dir_ + "/mlp",
                                    "--out",
                                    dir_ + "/heads2"};
  });
  ASSERT_EQ(WaitForRanks(ranks, absl::Seconds(120)), (std::vector<int>{0, 0}));
  auto m = ReadTextProto<ModelManifest>(dir_ + "/heads1/heads.pbtxt");
  ASSERT_TRUE(m.ok()) << m.status();
  const std::vector<int64_t> hidden(m->heads().hidden().begin(),
                                    m->heads().hidden().end());
  double worst = 0;
  for (const auto& [role, classes] :
       {std::pair<std::string, int>{"classifier", m->level_names_size()},
        {"regressor", 1}}) {
    auto a = LoadHead(dir_ + "/heads1/" + role + ".pt", m->embedding_dim(),
                      hidden, classes);
    auto b = LoadHead(dir_ + "/heads2/" + role + ".pt", m->embedding_dim(),
                      hidden, classes);
    ASSERT_TRUE(a.ok() && b.ok()) << role;
    worst =
        std::max(worst, MaxDistance((*a)->parameters(), (*b)->parameters()));
  }
  std::printf("heads: max |w(1 rank) - w(2 ranks)| = %.3g\n", worst);
  EXPECT_LT(worst, 2e-4);
}

// GCPC's encoder (the tiny config of the pipeline test, without dropout):
// the masked-step MSE weighted by each shard's share of the hidden steps.
TEST_F(DistributedStageTest, TwoRanksTrainTheGcpcEncoderOneRankDoes) {
  constexpr char kGcpc[] = R"pb(
    env: "hopper"
    torch_threads: 1
    preprocessing {
      time_stride: 2
      max_steps: 32
      standardize_observations: true
    }
    gcpc {
      model_width: 16
      layers: 1
      heads: 2
      ffn_width: 32
      dropout: 0.0
      decoder_layers: 1
      num_slots: 4
      slot_dim: 2
      mask_ratio: 0.5
      lr: 3e-3
      grad_clip: 1.0
      batch_trajectories: 8
      epochs: 3
      patience: 5
      seed: 1
      policy_hidden: 16
      policy_layers: 2
      policy_lr: 1e-3
      policy_steps: 10
      policy_batch: 32
    }
  )pb";
  ASSERT_TRUE(WriteFileAtomically(dir_ + "/gcpc.pbtxt", kGcpc).ok());
  const std::string common =
      absl::StrCat(" --env hopper --config ", dir_, "/gcpc.pbtxt --dataset ",
                   dir_, "/levels.h5 --quiet");
  const testing::TrainerOutcome one = testing::RunTrainer(
      absl::StrCat("gcpc", common, " --out ", dir_, "/gcpc1"));
  ASSERT_EQ(one.rc, 0) << one.output;
  auto ranks = SpawnRanks(2, dir_ + "/gcpc", [&](int) {
    std::vector<std::string> argv = {VTE_TRAINER_BINARY, "gcpc"};
    for (absl::string_view a : absl::StrSplit(common, ' ', absl::SkipEmpty()))
      argv.emplace_back(a);
    argv.push_back("--out");
    argv.push_back(dir_ + "/gcpc2");
    return argv;
  });
  ASSERT_EQ(WaitForRanks(ranks, absl::Seconds(120)), (std::vector<int>{0, 0}));
  auto config = ReadTextProto<v1::GcpcRunConfig>(dir_ + "/gcpc.pbtxt");
  ASSERT_TRUE(config.ok()) << config.status();
  const GcpcDims dims{testing::kObs, testing::kAct};
  auto a = LoadGcpc(dir_ + "/gcpc1/gcpc.pt", config->gcpc(), dims);
  auto b = LoadGcpc(dir_ + "/gcpc2/gcpc.pt", config->gcpc(), dims);
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok()) << b.status();
  const double worst = MaxDistance((*a)->parameters(), (*b)->parameters());
  std::printf("gcpc: max |w(1 rank) - w(2 ranks)| = %.3g\n", worst);
  // the encoders compute the same function: the logged training loss (the
  // global batch's) and the monitor MSE agree to float precision, epoch by
  // epoch ...
  auto log1 = CsvWriter::Read(dir_ + "/gcpc1/train.csv");
  auto log2 = CsvWriter::Read(dir_ + "/gcpc2/train.csv");
  ASSERT_TRUE(log1.ok() && log2.ok());
  ASSERT_EQ(log1->rows.size(), log2->rows.size());
  for (const char* column : {"loss", "monitor_mse"}) {
    const int c = log1->Column(column);
    ASSERT_GE(c, 0) << column;
    for (size_t r = 0; r < log1->rows.size(); ++r) {
      EXPECT_NEAR(log1->rows[r][c], log2->rows[r][c],
                  1e-4 * std::abs(log1->rows[r][c]))
          << column << " epoch " << r + 1;
    }
  }
  // ... while a weight may differ by up to a few Adam steps (lr 3e-3):
  // Adam normalises each gradient entry, so a near-zero entry whose float
  // value the other summation order changes can move the other way
  EXPECT_LT(worst, 1e-2);
}

TEST_F(DistributedStageTest, ARunPausedOnTwoRanksFinishesOnOne) {
  const testing::TrainerOutcome one = testing::RunTrainer(absl::StrCat(
      "vte --config ", dir_, "/pipeline.pbtxt --dataset ", dir_,
      "/levels.h5 --out ", dir_, "/one --baseline vte-mlp --quiet"));
  ASSERT_EQ(one.rc, 0) << one.output;
  ASSERT_EQ(RunRanks(2, dir_ + "/split", {"--stop_after", "2"}),
            (std::vector<int>{0, 0}));
  EXPECT_FALSE(fs::exists(dir_ + "/split/vte.pt"));  // paused
  const testing::TrainerOutcome rest = testing::RunTrainer(absl::StrCat(
      "vte --config ", dir_, "/pipeline.pbtxt --dataset ", dir_,
      "/levels.h5 --out ", dir_, "/split --baseline vte-mlp --quiet --resume"));
  ASSERT_EQ(rest.rc, 0) << rest.output;
  EXPECT_LT(WeightDistance(dir_ + "/one", dir_ + "/split"), 2e-4);
}

// A rank killed mid-run: the other stops within the collective timeout
// with the dead rank named, and the run continues from its last checkpoint
// on another world size.
TEST_F(DistributedStageTest, AKilledRankStopsTheRunWhichResumesOnOneRank) {
  const std::string out = dir_ + "/killed";
  auto ranks = SpawnRanks(2, out, [&](int) {
    std::vector<std::string> argv = VteArgs(out);
    for (const char* a : {"--epochs", "400", "--dist_timeout", "20"})
      argv.push_back(a);
    return argv;
  });
  // once a checkpoint exists, rank 1 dies without a word
  ASSERT_NO_FATAL_FAILURE(KillRankOneAndExpectItNamed(ranks, out));
  EXPECT_FALSE(fs::exists(out + "/vte.pt"));
  // the rest on one rank, from the last checkpoint
  const testing::TrainerOutcome rest = testing::RunTrainer(absl::StrCat(
      "vte --config ", dir_, "/pipeline.pbtxt --dataset ", dir_,
      "/levels.h5 --out ", out, " --baseline vte-mlp --epochs 400 --resume"));
  ASSERT_EQ(rest.rc, 0) << rest.output;
  EXPECT_NE(rest.output.find("resuming"), std::string::npos) << rest.output;
  EXPECT_TRUE(fs::exists(out + "/vte.pt"));
}

TEST_F(DistributedStageTest, ALoveRunPausedOnTwoRanksFinishesOnOne) {
  const std::string common =
      absl::StrCat("love --config ", dir_, "/pipeline.pbtxt --dataset ", dir_,
                   "/levels.h5 --quiet");
  ASSERT_EQ(
      testing::RunTrainer(absl::StrCat(common, " --out ", dir_, "/one")).rc, 0);
  auto ranks = SpawnRanks(2, dir_ + "/split", [&](int) {
    std::vector<std::string> argv = TrainerArgv(common);
    for (const std::string& a :
         {std::string("--out"), dir_ + "/split", std::string("--stop_after"),
          std::string("7")}) {
      argv.push_back(a);
    }
    return argv;
  });
  ASSERT_EQ(WaitForRanks(ranks, absl::Seconds(120)), (std::vector<int>{0, 0}));
  const testing::TrainerOutcome rest = testing::RunTrainer(
      absl::StrCat(common, " --out ", dir_, "/split --resume"));
  ASSERT_EQ(rest.rc, 0) << rest.output;
  auto a = LoadTrainedLove(dir_ + "/one");
  auto b = LoadTrainedLove(dir_ + "/split");
  ASSERT_TRUE(a.ok() && b.ok());
  const double worst =
      MaxDistance(a->love->parameters(), b->love->parameters());
  EXPECT_LT(worst, 1e-4);
}

// LOVE's collectives run inside its forward pass too (the batch
// statistics): a rank killed there is named as well.
TEST_F(DistributedStageTest, AKilledLoveRankIsNamedByTheOther) {
  const std::string out = dir_ + "/love_killed";
  auto ranks = SpawnRanks(2, out, [&](int) {
    return std::vector<std::string>{VTE_TRAINER_BINARY,
                                    "love",
                                    "--config",
                                    dir_ + "/pipeline.pbtxt",
                                    "--dataset",
                                    dir_ + "/levels.h5",
                                    "--out",
                                    out,
                                    "--epochs",
                                    "2000",
                                    "--dist_timeout",
                                    "20",
                                    "--quiet"};
  });
  // once a checkpoint exists, rank 1 dies without a word
  ASSERT_NO_FATAL_FAILURE(KillRankOneAndExpectItNamed(ranks, out));
}

TEST_F(DistributedStageTest, RanksOnAnotherDatasetAreRefused) {
  TrajectoryDataset other = testing::TinyLevelsDataset();
  other.attrs.creator = "another collection";
  ASSERT_TRUE(WriteDataset(dir_ + "/other.h5", other).ok());
  auto ranks = SpawnRanks(2, dir_ + "/mixed", [&](int r) {
    std::vector<std::string> argv = VteArgs(dir_ + "/mixed");
    argv[5] = r == 0 ? dir_ + "/levels.h5" : dir_ + "/other.h5";
    return argv;
  });
  ASSERT_EQ(ranks.size(), 2u);
  for (auto& r : ranks) {
    auto code = r->Wait(absl::Seconds(60));
    ASSERT_TRUE(code.ok()) << code.status();
    EXPECT_EQ(*code, 2) << r->LogTail();
    EXPECT_NE(r->LogTail().find("refused at rendezvous: rank 1 has digest"),
              std::string::npos)
        << r->LogTail();
  }
  EXPECT_FALSE(fs::exists(dir_ + "/mixed/vte.pt"));
}

// scripts/train-distributed.sh starts the ranks and passes a rank's
// failure on.
TEST_F(DistributedStageTest, TheLaunchScriptRunsTheRanksAndPassesFailuresOn) {
  const std::string build =
      fs::path(VTE_TRAINER_BINARY).parent_path().parent_path().string();
  const std::string script =
      absl::StrCat(VTE_SOURCE_DIR, "/scripts/train-distributed.sh");
  auto run = [&](const std::string& flags) {
    const std::string cmd = absl::StrCat(
        "BUILD_DIR=", build, " MASTER_PORT=", testing::FreePort(),
        " VTE_DIST_LOGS=", dir_, "/logs ", script, " 2 vte --dataset ", dir_,
        "/levels.h5 --baseline vte-mlp --quiet ", flags, " > ", dir_,
        "/script.log 2>&1");
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  EXPECT_EQ(run(absl::StrCat("--config ", dir_, "/pipeline.pbtxt --out ", dir_,
                             "/script")),
            0)
      << ReadFile(dir_ + "/script.log").value_or("");
  EXPECT_TRUE(fs::exists(dir_ + "/script/vte.pt"));
  EXPECT_TRUE(fs::exists(dir_ + "/logs/rank1.log"));
  EXPECT_EQ(run(absl::StrCat("--config ", dir_, "/missing.pbtxt --out ", dir_,
                             "/failed")),
            2);
}

}  // namespace
}  // namespace vte
