// vte-trainer pipeline and eval as a user runs them: the real binary on a
// small synthetic three-level dataset with a tiny config (seconds), then
// the exported bundles loaded through the served interface.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "tests/trainer/tiny_pipeline.h"
#include "tests/trainer/trainer_process.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/serving/model_repository.h"
#include "vte/serving/servable.h"
#include "vte/train/file_ref.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"

namespace vte {
namespace {

// The paper's figures beside the eval tables (the tests run in a temp dir).
const std::string kPaperNumbers =
    std::string(VTE_SOURCE_DIR) + "/configs/paper_numbers.pbtxt";

namespace fs = std::filesystem;
using vte::v1::ModelManifest;

using Outcome = testing::TrainerOutcome;
using testing::RunTrainer;

int Count(const std::string& text, const std::string& needle) {
  int n = 0;
  for (size_t pos = text.find(needle); pos != std::string::npos;
       pos = text.find(needle, pos + 1))
    ++n;
  return n;
}

class PipelineTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = (fs::temp_directory_path() /
            absl::StrCat("vte_pipeline_test_", getpid()))
               .string();
    ASSERT_NO_FATAL_FAILURE(testing::MakeTinyPipelineFolder(dir_));
    first_ = RunTrainer(Flags(""));
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string Flags(const std::string& extra) {
    return absl::StrCat("pipeline --env hopper --config ", dir_,
                        "/pipeline.pbtxt --dataset ", dir_,
                        "/levels.h5 --runs ", dir_, "/runs --models ", dir_,
                        "/models --baselines ", dir_, "/baselines ", extra);
  }
  static inline std::string dir_;
  static inline Outcome first_;
};

TEST_F(PipelineTest, ExportsABundleTheServerLoads) {
  ASSERT_EQ(first_.rc, 0) << first_.output;
  auto bundle = LoadBundle(dir_ + "/models/hopper/1");
  ASSERT_TRUE(bundle.ok()) << bundle.status();
  const ModelManifest& m = (*bundle)->manifest();
  EXPECT_EQ(m.encoder(), ModelManifest::VTE);
  EXPECT_EQ(m.embedding_dim(), 4);
  EXPECT_EQ(m.act_policy(), ModelManifest::VTE_DECODER);
  for (const char* role : {"love", "vte", "classifier", "regressor"})
    EXPECT_TRUE(m.files().contains(role)) << role;
  for (const char* stage : {"love", "vte", "heads_vte"})
    EXPECT_TRUE(m.provenance().stage_seconds().contains(stage)) << stage;
  EXPECT_TRUE(m.metrics().contains("accuracy"));
  EXPECT_NE(m.provenance().dataset_fnv1a64(), 0u);
  EXPECT_EQ(m.heads().test_trajectories(), 9);
  // the served path embeds and classifies a dataset trajectory
  auto ds = ReadDataset(dir_ + "/levels.h5");
  ASSERT_TRUE(ds.ok());
  std::vector<float> mu, logvar, probs;
  TrajectoryInput t{ds->EpisodeObservations(0), ds->EpisodeActions(0),
                    ds->episodes[0].length, ds->EpisodeRewards(0)};
  ASSERT_TRUE((*bundle)->Embed({t}, &mu, &logvar).ok());
  ASSERT_EQ(mu.size(), 4u);
  ASSERT_TRUE((*bundle)->Classify(mu, &probs).ok());
  EXPECT_NEAR(probs[0] + probs[1] + probs[2], 1.0, 1e-5);
}

TEST_F(PipelineTest, RerunSkipsFinishedStagesAndDoesNotReexport) {
  ASSERT_EQ(first_.rc, 0) << first_.output;
  const Outcome again = RunTrainer(Flags(""));
  ASSERT_EQ(again.rc, 0) << again.output;
  EXPECT_EQ(Count(again.output, "finished earlier"), 3) << again.output;
  EXPECT_NE(again.output.find("exported earlier as"), std::string::npos)
      << again.output;
  EXPECT_FALSE(fs::exists(dir_ + "/models/hopper/2"));
  // an explicit version exports the same weights again
  const Outcome v5 = RunTrainer(Flags("--version 5"));
  ASSERT_EQ(v5.rc, 0) << v5.output;
  auto v1 = LoadBundle(dir_ + "/models/hopper/1");
  auto v2 = LoadBundle(dir_ + "/models/hopper/5");
  ASSERT_TRUE(v1.ok() && v2.ok());
  for (const char* role : {"love", "vte", "classifier", "regressor"}) {
    EXPECT_EQ((*v1)->manifest().files().at(role).fnv1a64(),
              (*v2)->manifest().files().at(role).fnv1a64())
        << role;
  }
  const Outcome taken = RunTrainer(Flags("--version 5"));
  EXPECT_NE(taken.rc, 0);
  EXPECT_NE(taken.output.find("5"), std::string::npos) << taken.output;

  // files added to an exported version later (a search index, a cloned
  // policy) do not make a rerun export the same weights again
  const std::string v5_manifest = dir_ + "/models/hopper/5/manifest.pbtxt";
  auto m = ReadTextProto<ModelManifest>(v5_manifest);
  ASSERT_TRUE(m.ok()) << m.status();
  (*m->mutable_files())["search_index"] = FileRefFor("search_index.bin", "x");
  ASSERT_TRUE(WriteTextProto(v5_manifest, *m).ok());
  const Outcome after_index = RunTrainer(Flags(""));
  ASSERT_EQ(after_index.rc, 0) << after_index.output;
  EXPECT_NE(after_index.output.find("exported earlier as"), std::string::npos)
      << after_index.output;
  EXPECT_FALSE(fs::exists(dir_ + "/models/hopper/6"));
}

TEST_F(PipelineTest, RefusesToReuseStagesTrainedOnAnotherDataset) {
  ASSERT_EQ(first_.rc, 0) << first_.output;
  // the dataset regenerated with other episodes (one observation changed)
  TrajectoryDataset other = testing::TinyLevelsDataset();
  other.observations[0] += 1.0f;
  const std::string path = dir_ + "/regenerated.h5";
  ASSERT_TRUE(WriteDataset(path, other).ok());
  const Outcome refused = RunTrainer(absl::StrCat(
      "pipeline --env hopper --config ", dir_, "/pipeline.pbtxt --dataset ",
      path, " --runs ", dir_, "/runs --models ", dir_, "/models"));
  EXPECT_EQ(refused.rc, 2) << refused.output;
  EXPECT_NE(refused.output.find("trained on another dataset"),
            std::string::npos)
      << refused.output;
  EXPECT_NE(refused.output.find("new --runs"), std::string::npos)
      << refused.output;
  // nothing was trained or exported for it
  EXPECT_EQ(refused.output.find("pipeline: love:"), std::string::npos);
  auto state =
      ReadTextProto<vte::v1::ProvenanceInfo>(dir_ + "/runs/pipeline.pbtxt");
  ASSERT_TRUE(state.ok()) << state.status();
  EXPECT_NE(state->dataset_fnv1a64(), 0u);
  EXPECT_EQ(state->dataset_path(), dir_ + "/levels.h5");
}

TEST_F(PipelineTest, BaselinesExportTheirOwnBundles) {
  ASSERT_EQ(first_.rc, 0) << first_.output;
  const Outcome mlp = RunTrainer(Flags("--baseline vte-mlp"));
  ASSERT_EQ(mlp.rc, 0) << mlp.output;
  // a baseline is exported beside the model repository, not into it
  auto b = LoadBundle(dir_ + "/baselines/hopper-vte-mlp/1");
  EXPECT_FALSE(fs::exists(dir_ + "/models/hopper-vte-mlp"));
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_EQ((*b)->manifest().encoder(), ModelManifest::VTE_MLP);
  EXPECT_FALSE((*b)->manifest().files().contains("love"));

  // skill pooling reuses the finished extractor and VTE runs
  const Outcome pool = RunTrainer(Flags("--baseline skill-pooling"));
  ASSERT_EQ(pool.rc, 0) << pool.output;
  EXPECT_EQ(Count(pool.output, "finished earlier"), 2) << pool.output;
  auto p = LoadBundle(dir_ + "/baselines/hopper-skill-pooling/1");
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ((*p)->manifest().encoder(), ModelManifest::SKILL_POOLING);
  EXPECT_EQ((*p)->manifest().embedding_dim(), 4);  // the number of skills

  // then eval reports all three through the served interface, VTE from
  // the model repository and the baselines from the baselines root
  const std::string report = dir_ + "/results.md";
  ASSERT_TRUE(WriteFileAtomically(report, "# Results\n\nkept text\n").ok());
  const std::string eval_flags = absl::StrCat(
      "eval --paper_numbers ", kPaperNumbers, " --env hopper --dataset ", dir_,
      "/levels.h5 --models ", dir_, "/models --baselines ", dir_,
      "/baselines --report ", report, " --figures ", dir_, "/figures");
  for (int pass = 0; pass < 2; ++pass) {
    const Outcome ev = RunTrainer(eval_flags);
    ASSERT_EQ(ev.rc, 0) << ev.output;
  }
  auto text = ReadFile(report);
  ASSERT_TRUE(text.ok());
  EXPECT_EQ(Count(*text, "<!-- eval hopper: begin -->"), 1) << *text;
  EXPECT_EQ(Count(*text, "<!-- eval hopper: end -->"), 1);
  EXPECT_NE(text->find("kept text"), std::string::npos);
  for (const char* row : {"| VTE | hopper/", "| VTE-MLP | hopper-vte-mlp/",
                          "| skill pooling | hopper-skill-pooling/"}) {
    EXPECT_NE(text->find(row), std::string::npos) << row << "\n" << *text;
  }
  for (const char* fig :
       {"hopper_tsne.svg", "hopper_pca.svg", "hopper_wasserstein.svg",
        "hopper-skill-pooling_pca.svg"}) {
    auto svg = ReadFile(dir_ + "/figures/" + fig);
    ASSERT_TRUE(svg.ok()) << fig;
    EXPECT_NE(svg->find("<svg"), std::string::npos) << fig;
  }
}

constexpr char kTinyGcpcConfig[] = R"pb(
  env: "hopper"
  torch_threads: 1
  preprocessing { time_stride: 2 max_steps: 32 standardize_observations: true }
  gcpc {
    model_width: 16
    layers: 1
    heads: 2
    ffn_width: 32
    dropout: 0.1
    decoder_layers: 1
    num_slots: 4
    slot_dim: 2
    mask_ratio: 0.5
    lr: 3e-3
    grad_clip: 1.0
    batch_trajectories: 8
    epochs: 2
    patience: 5
    seed: 1
    policy_hidden: 16
    policy_layers: 2
    policy_lr: 1e-3
    policy_steps: 30
    policy_batch: 32
  }
)pb";

TEST_F(PipelineTest, GcpcBaselinesExportBundlesTheServedPathAndEvalRead) {
  ASSERT_TRUE(WriteFileAtomically(dir_ + "/gcpc.pbtxt", kTinyGcpcConfig).ok());
  auto ds = ReadDataset(dir_ + "/levels.h5");
  ASSERT_TRUE(ds.ok());
  for (const std::string baseline : {"gcpc", "gcpc-nr"}) {
    const Outcome run = RunTrainer(Flags(absl::StrCat(
        "--baseline ", baseline, " --gcpc_config ", dir_, "/gcpc.pbtxt")));
    ASSERT_EQ(run.rc, 0) << run.output;
    auto b = LoadBundle(dir_ + "/baselines/hopper-" + baseline + "/1");
    ASSERT_TRUE(b.ok()) << b.status();
    const ModelManifest& m = (*b)->manifest();
    EXPECT_EQ(m.encoder(), baseline == "gcpc" ? ModelManifest::GCPC
                                              : ModelManifest::GCPC_NR);
    EXPECT_EQ(m.embedding_dim(), 8);
    EXPECT_EQ(m.act_policy(), ModelManifest::BEHAVIOUR_CLONING);
    for (const char* role : {"gcpc", "policy", "classifier", "regressor"})
      EXPECT_TRUE(m.files().contains(role)) << role;
    EXPECT_FALSE(m.files().contains("love"));
    EXPECT_TRUE(m.metrics().contains("accuracy"));
    // Embed (with the rewards), Classify and Act through the served path
    TrajectoryInput t{ds->EpisodeObservations(0), ds->EpisodeActions(0),
                      ds->episodes[0].length, ds->EpisodeRewards(0)};
    std::vector<float> mu, logvar, probs, actions;
    ASSERT_TRUE((*b)->Embed({t}, &mu, &logvar).ok());
    ASSERT_EQ(mu.size(), 8u);
    ASSERT_TRUE((*b)->Classify(mu, &probs).ok());
    EXPECT_NEAR(probs[0] + probs[1] + probs[2], 1.0, 1e-5);
    const std::vector<float> state(
        ds->EpisodeObservations(0).begin(),
        ds->EpisodeObservations(0).begin() + ds->attrs.obs_dim);
    ASSERT_TRUE((*b)->Act(state, mu, true, 0, &actions).ok());
    EXPECT_EQ(actions.size(), static_cast<size_t>(ds->attrs.act_dim));
  }
  const std::string report = dir_ + "/results_gcpc.md";
  ASSERT_TRUE(WriteFileAtomically(report, "# Results\n").ok());
  const Outcome ev = RunTrainer(absl::StrCat(
      "eval --paper_numbers ", kPaperNumbers, " --env hopper --dataset ", dir_,
      "/levels.h5 --models ", dir_, "/models --baselines ", dir_,
      "/baselines --names hopper-gcpc,hopper-gcpc-nr --report ", report,
      " --figures ", dir_, "/figures"));
  ASSERT_EQ(ev.rc, 0) << ev.output;
  auto text = ReadFile(report);
  ASSERT_TRUE(text.ok());
  for (const char* row :
       {"| GCPC | hopper-gcpc/", "| GCPC-NR | hopper-gcpc-nr/"})
    EXPECT_NE(text->find(row), std::string::npos) << row << "\n" << *text;
}

// Data without a simulator: a dataset and config naming custom/<task> train
// through LOVE, VTE and the heads to a bundle the server's loader accepts
// and that embeds, classifies and predicts returns (and acts through the
// decoder) on the data's own dimensions.
TEST(CustomTaskPipelineTest, TrainsAndExportsWithoutASimulator) {
  const std::string dir = (fs::temp_directory_path() /
                           absl::StrCat("vte_custom_task_test_", getpid()))
                              .string();
  fs::remove_all(dir);
  fs::create_directories(dir);
  TrajectoryDataset ds = testing::TinyLevelsDataset();
  ds.attrs.env_id = "custom/arm";
  ASSERT_TRUE(WriteDataset(dir + "/arm.h5", ds).ok());
  std::string config = testing::TinyPipelineConfig();
  config.replace(config.find("env: \"hopper\""), 14, "env: \"custom/arm\"");
  ASSERT_TRUE(WriteFileAtomically(dir + "/arm.pbtxt", config).ok());
  const Outcome r = RunTrainer(absl::StrCat(
      "pipeline --env custom/arm --config ", dir, "/arm.pbtxt --dataset ", dir,
      "/arm.h5 --runs ", dir, "/runs --models ", dir, "/models --name arm"));
  ASSERT_EQ(r.rc, 0) << r.output;
  auto bundle = LoadBundle(dir + "/models/arm/1");
  ASSERT_TRUE(bundle.ok()) << bundle.status();
  const ModelManifest& m = (*bundle)->manifest();
  EXPECT_EQ(m.env_id(), "custom/arm");
  EXPECT_TRUE(m.action_low().empty());  // no task box: [-1, 1]
  EXPECT_TRUE(serving::ValidateBundle(**bundle, "arm", 1).ok());
  TrajectoryInput t{ds.EpisodeObservations(0), ds.EpisodeActions(0),
                    ds.episodes[0].length, ds.EpisodeRewards(0)};
  std::vector<float> mu, logvar, probs, returns, actions;
  ASSERT_TRUE((*bundle)->Embed({t}, &mu, &logvar).ok());
  ASSERT_TRUE((*bundle)->Classify(mu, &probs).ok());
  ASSERT_TRUE((*bundle)->PredictReturn(mu, &returns).ok());
  ASSERT_EQ(returns.size(), 1u);
  EXPECT_TRUE(std::isfinite(returns[0]));
  std::vector<float> state(testing::kObs, 0.0f);
  ASSERT_TRUE((*bundle)->Act(state, mu, true, 0, &actions).ok());
  EXPECT_EQ(actions.size(), static_cast<size_t>(testing::kAct));
  // the eval report works from embeddings alone
  const Outcome ev = RunTrainer(absl::StrCat(
      "eval --env custom/arm --dataset ", dir, "/arm.h5 --models ", dir,
      "/models --names arm --report ", dir, "/arm.md --figures ", dir,
      "/figures --paper_numbers ", kPaperNumbers));
  ASSERT_EQ(ev.rc, 0) << ev.output;
  auto report = ReadFile(dir + "/arm.md");
  ASSERT_TRUE(report.ok());
  EXPECT_NE(report->find("| VTE | arm/1 |"), std::string::npos) << *report;
  // a name that is neither registered nor custom/ is refused up front
  const Outcome bad = RunTrainer(
      absl::StrCat("pipeline --env arm --config ", dir, "/arm.pbtxt --dataset ",
                   dir, "/arm.h5 --runs ", dir, "/runs2"));
  EXPECT_EQ(bad.rc, 2) << bad.output;
  EXPECT_NE(bad.output.find("custom/<name>"), std::string::npos) << bad.output;
  fs::remove_all(dir);
}

TEST(TrainerFlagsTest, BadFlagsAreRefusedWithTheFlagNamed) {
  const Outcome bad = RunTrainer("pipeline --env hopper --baseline nope");
  EXPECT_EQ(bad.rc, 2);
  EXPECT_NE(bad.output.find("--baseline"), std::string::npos) << bad.output;
  const Outcome env = RunTrainer("pipeline --env Ant-v4");
  EXPECT_EQ(env.rc, 2);
  EXPECT_NE(env.output.find("--env"), std::string::npos) << env.output;
  const Outcome missing = RunTrainer(
      "eval --env hopper --dataset /nonexistent/vte_no_such_dataset.h5");
  EXPECT_EQ(missing.rc, 2);
  EXPECT_NE(missing.output.find("vte_no_such_dataset.h5"), std::string::npos)
      << missing.output;
}

TEST(CollectCommandTest, RefusesAnUnwritableOutputBeforeCollecting) {
  const std::string policies =
      std::string(VTE_SOURCE_DIR) + "/artifacts/level-policies/halfcheetah";
  if (!fs::exists(policies + "/expert/manifest.pbtxt"))
    GTEST_SKIP() << "no shipped level policies in " << policies;
  // /proc refuses new folders: the command must say so at once instead of
  // after collecting for minutes
  const Outcome r =
      RunTrainer(absl::StrCat("collect --env halfcheetah --policies ", policies,
                              " --out /proc/vte_no_such/x.h5"));
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_NE(r.output.find("--out"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("[collect"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace vte
