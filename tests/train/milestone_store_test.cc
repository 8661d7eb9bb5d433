// The milestone store on fake run folders (tiny files standing in for the
// networks): which SAC actors are kept, runs without a milestone, the IQ
// name mapping, the pipeline's checkpoints, restore, and that a failing or
// interrupted save loses nothing already stored.
#include "vte/train/milestone_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "tests/data/dataset_fixture.h"
#include "tests/test_util/status_matchers.h"
#include "vte/train/checkpoint_folder.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/v1/checkpoint.pb.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using testing::StatusIs;

constexpr char kEvalHeader[] =
    "step,wall_seconds,eval_return_mean,sample_return_mean\n";

class MilestoneStoreTest : public data_testing::TempDirTest {
 protected:
  void SetUp() override {
    TempDirTest::SetUp();
    runs_ = Path("runs");
    store_ = Path("store");
    auto paper = ParseTextProto<vte::v1::PaperNumbers>(
        R"pb(envs {
               env_id: "Hopper-v4"
               level_returns { mean: 409 }
               level_returns { mean: 885 }
               level_returns { mean: 3207 }
             }
             envs { env_id: "Pusher-v4" })pb",
        "paper");
    ASSERT_TRUE(paper.ok()) << paper.status();
    paper_ = *paper;
  }

  static void Write(const std::string& path, const std::string& text) {
    ASSERT_TRUE(MakeDirectories(fs::path(path).parent_path().string()).ok());
    ASSERT_TRUE(WriteFileAtomically(path, text).ok()) << path;
  }
  static std::string Read(const std::string& path) {
    auto text = ReadFile(path);
    return text.ok() ? *text : "<missing " + path + ">";
  }
  // The sorted base names in `dir` (empty if it does not exist).
  static std::vector<std::string> Names(const std::string& dir) {
    std::vector<std::string> names;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
      names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

  // A run's milestone/: agent.pt and a state.pbtxt of `step` with its digest.
  static void WriteRunMilestone(const std::string& run, int64_t step,
                                const std::string& agent) {
    const std::string dir = run + "/milestone";
    Write(dir + "/agent.pt", agent);
    vte::v1::TrainingCheckpoint c;
    c.set_step(step);
    ASSERT_TRUE(AddFileDigest(dir, "agent.pt", c.mutable_files()).ok());
    ASSERT_TRUE(WriteTextProto(dir + "/state.pbtxt", c).ok());
  }

  // sac_<name> with a milestone at `step`, an eval.csv of (step, sample
  // return) rows and an actor for each row.
  void WriteSacRun(const std::string& name, int64_t step,
                   const std::vector<std::pair<int64_t, double>>& evals,
                   const std::string& agent = "agent") {
    const std::string run = runs_ + "/sac_" + name;
    WriteRunMilestone(run, step, agent);
    std::string csv = kEvalHeader;
    for (const auto& [s, ret] : evals) {
      absl::StrAppend(&csv, s, ",1,", ret, ",", ret, "\n");
      Write(run + "/actors/" + StepName("actor", s, ".pt"),
            absl::StrCat("actor ", s));
    }
    Write(run + "/eval.csv", csv);
    Write(run + "/config.pbtxt", "env: \"Hopper-v4\"\n");
    Write(run + "/learning_curve.svg", "<svg/>");
  }

  absl::StatusOr<MilestoneSaveResult> Save(
      MilestoneKind kind, std::vector<std::string> names = {}) {
    MilestoneSaveOptions o;
    o.kind = kind;
    o.runs_dir = runs_;
    o.store_dir = store_;
    o.names = std::move(names);
    o.paper_numbers = &paper_;
    return SaveMilestones(o);
  }

  std::string runs_, store_;
  vte::v1::PaperNumbers paper_;
};

TEST_F(MilestoneStoreTest, SacSaveKeepsExactlyTheActorsNearALevelTarget) {
  // Hopper's levels 409, 885, 3207: 400 and 3000 are within 25 %, 600 and
  // 5000 are not
  WriteSacRun("hopper", 4000,
              {{1000, 400}, {2000, 600}, {3000, 3000}, {4000, 5000}});
  auto saved = Save(MilestoneKind::kSac);
  ASSERT_TRUE(saved.ok()) << saved.status();
  ASSERT_EQ(saved->saved.size(), 1u);
  EXPECT_EQ(saved->saved[0].name, "hopper");
  EXPECT_EQ(saved->saved[0].step, 4000);
  EXPECT_EQ(saved->saved[0].actors, 2);
  const std::string dst = store_ + "/hopper";
  EXPECT_THAT(Names(dst),
              ElementsAre("actors", "agent.pt", "config.pbtxt", "eval.csv",
                          "learning_curve.svg", "state.pbtxt"));
  EXPECT_THAT(Names(dst + "/actors"),
              ElementsAre("actor-0000001000.pt", "actor-0000003000.pt"));
  EXPECT_EQ(Read(dst + "/agent.pt"), "agent");
  EXPECT_THAT(Names(store_), ElementsAre("hopper"));  // no .tmp or .old left
}

TEST_F(MilestoneStoreTest, SacActorsOfAnEarlierSaveStay) {
  WriteSacRun("hopper", 2000, {{1000, 400}, {2000, 600}});
  ASSERT_TRUE(Save(MilestoneKind::kSac).ok());
  // the run continued from the milestone on another machine: its folder
  // only has the later evaluations
  fs::remove_all(runs_ + "/sac_hopper");
  WriteSacRun("hopper", 5000, {{3000, 3000}, {4000, 900}, {5000, 5000}},
              "agent 2");
  auto saved = Save(MilestoneKind::kSac, {"hopper"});
  ASSERT_TRUE(saved.ok()) << saved.status();
  EXPECT_THAT(Names(store_ + "/hopper/actors"),
              ElementsAre("actor-0000001000.pt", "actor-0000003000.pt",
                          "actor-0000004000.pt"));
  EXPECT_EQ(Read(store_ + "/hopper/agent.pt"), "agent 2");
  EXPECT_EQ(saved->saved[0].step, 5000);
}

TEST_F(MilestoneStoreTest, TasksWithoutPaperLevelsTakeTheirOwnReturnRange) {
  // Pusher: lowest -200, best -40: targets -160, -120 and -40
  EXPECT_THAT(SacActorTargets(&paper_, "Pusher-v4", {-200, -100, -40}),
              ElementsAre(-160, -120, -40));
  EXPECT_THAT(SacActorTargets(&paper_, "Hopper-v4", {1, 2}),
              ElementsAre(409, 885, 3207));
  EXPECT_THAT(SacActorTargets(nullptr, "Hopper-v4", {0, 100}),
              ElementsAre(25, 50, 100));
  EXPECT_THAT(SacActorTargets(&paper_, "Pusher-v4", {}), IsEmpty());
  EXPECT_TRUE(NearLevelTarget(-45, {-40}));
  EXPECT_FALSE(NearLevelTarget(-55, {-40}));
  EXPECT_TRUE(NearLevelTarget(3207 * 1.25, {3207}));
  EXPECT_FALSE(NearLevelTarget(std::nan(""), {3207}));

  WriteSacRun("pusher", 5000,
              {{1000, -200}, {2000, -130}, {3000, -80}, {4000, -45}});
  auto saved = Save(MilestoneKind::kSac, {"pusher"});
  ASSERT_TRUE(saved.ok()) << saved.status();
  // targets -161.25, -122.5, -45
  EXPECT_THAT(Names(store_ + "/pusher/actors"),
              ElementsAre("actor-0000001000.pt", "actor-0000002000.pt",
                          "actor-0000004000.pt"));
}

TEST_F(MilestoneStoreTest, RunWithoutAMilestoneIsSkippedWithAMessage) {
  WriteSacRun("hopper", 1000, {{1000, 400}});
  Write(runs_ + "/sac_walker2d/eval.csv", kEvalHeader);
  Write(runs_ + "/iq_hopper/eval.csv", "");  // another kind's run
  auto saved = Save(MilestoneKind::kSac);
  ASSERT_TRUE(saved.ok()) << saved.status();
  ASSERT_EQ(saved->saved.size(), 1u);
  EXPECT_EQ(saved->saved[0].name, "hopper");
  ASSERT_EQ(saved->skipped.size(), 1u);
  EXPECT_THAT(saved->skipped[0], HasSubstr("sac_walker2d has no milestone"));
  EXPECT_THAT(Names(store_), ElementsAre("hopper"));

  auto named = Save(MilestoneKind::kSac, {"halfcheetah"});
  ASSERT_TRUE(named.ok()) << named.status();
  EXPECT_THAT(named->saved, IsEmpty());
  ASSERT_EQ(named->skipped.size(), 1u);
  EXPECT_THAT(named->skipped[0], HasSubstr("no run folder"));
}

TEST_F(MilestoneStoreTest, IqRunFoldersMapToEnvDotMethod) {
  for (const auto& [folder, name] :
       std::vector<std::pair<std::string, std::string>>{
           {"iq_hopper", "hopper.vte"},
           {"iq_mlp_walker2d", "walker2d.vte-mlp"},
           {"iq_known_halfcheetah", "halfcheetah.known-abl"}}) {
    auto n = MilestoneNameFor(MilestoneKind::kIq, folder);
    ASSERT_TRUE(n.ok()) << n.status();
    EXPECT_EQ(*n, name);
    auto f = RunFolderFor(MilestoneKind::kIq, name);
    ASSERT_TRUE(f.ok()) << f.status();
    EXPECT_EQ(*f, folder);
  }
  EXPECT_THAT(
      MilestoneNameFor(MilestoneKind::kIq, "sac_hopper"),
      StatusIs(absl::StatusCode::kInvalidArgument, "not a iq_* run folder"));
  EXPECT_THAT(RunFolderFor(MilestoneKind::kIq, "hopper.bc"),
              StatusIs(absl::StatusCode::kInvalidArgument, "<env>.vte"));
  EXPECT_THAT(RunFolderFor(MilestoneKind::kSac, "../hopper"),
              StatusIs(absl::StatusCode::kInvalidArgument, "../hopper"));
  EXPECT_EQ(*RunFolderFor(MilestoneKind::kSac, "walker2d_seed2"),
            "sac_walker2d_seed2");
  EXPECT_EQ(*RunFolderFor(MilestoneKind::kPipeline, "hopper"),
            "pipeline_hopper");

  WriteRunMilestone(runs_ + "/iq_known_hopper", 700, "iq agent");
  Write(runs_ + "/iq_known_hopper/milestone/run.pbtxt", "env_id: \"x\"\n");
  Write(runs_ + "/iq_hopper/eval.csv", "");  // no milestone yet
  auto saved = Save(MilestoneKind::kIq);
  ASSERT_TRUE(saved.ok()) << saved.status();
  ASSERT_EQ(saved->saved.size(), 1u);
  EXPECT_EQ(saved->saved[0].name, "hopper.known-abl");
  EXPECT_EQ(saved->saved[0].step, 700);
  EXPECT_THAT(saved->skipped, ElementsAre(HasSubstr("iq_hopper has no")));
  EXPECT_THAT(Names(store_ + "/hopper.known-abl"),
              ElementsAre("agent.pt", "run.pbtxt", "state.pbtxt"));
}

TEST_F(MilestoneStoreTest, PipelineKeepsOnlyTheNewestCheckpointOfAnOpenStage) {
  const std::string run = runs_ + "/pipeline_hopper";
  Write(run + "/pipeline.pbtxt",
        "dataset_path: \"data/hopper.h5\"\n"
        "stage_seconds { key: \"love\" value: 12 }\n");
  Write(run + "/love/love.pt", "love");
  Write(run + "/love/checkpoints/ckpt-0000000010/state.pbtxt", "");
  Write(run + "/vte/train.csv", "epoch\n1\n");
  Write(run + "/vte/train.csv.tmp.12.0", "torn");
  for (const char* ckpt :
       {"ckpt-0000000010", "ckpt-0000000020", "ckpt-0000000030.tmp"}) {
    Write(absl::StrCat(run, "/vte/checkpoints/", ckpt, "/model.pt"), ckpt);
  }
  auto saved = Save(MilestoneKind::kPipeline);
  ASSERT_TRUE(saved.ok()) << saved.status();
  ASSERT_EQ(saved->saved.size(), 1u);
  EXPECT_EQ(saved->saved[0].finished_stages, 1);
  const std::string dst = store_ + "/hopper";
  EXPECT_THAT(Names(dst), ElementsAre("love", "pipeline.pbtxt", "vte"));
  EXPECT_THAT(Names(dst + "/love"), ElementsAre("love.pt"));
  EXPECT_THAT(Names(dst + "/vte"), ElementsAre("checkpoints", "train.csv"));
  EXPECT_THAT(Names(dst + "/vte/checkpoints"), ElementsAre("ckpt-0000000020"));
  EXPECT_EQ(Read(dst + "/vte/checkpoints/ckpt-0000000020/model.pt"),
            "ckpt-0000000020");

  // a pipeline.pbtxt that is not a ProvenanceInfo is refused by name
  Write(run + "/pipeline.pbtxt", "no_such_field: 1\n");
  EXPECT_THAT(Save(MilestoneKind::kPipeline),
              StatusIs(absl::StatusCode::kInvalidArgument, "pipeline.pbtxt"));
  EXPECT_EQ(Read(dst + "/love/love.pt"), "love");
}

TEST_F(MilestoneStoreTest, RestoreRoundTrip) {
  // pipeline: copied to a fresh machine's runs folder
  const std::string run = runs_ + "/pipeline_walker2d";
  Write(run + "/pipeline.pbtxt", "stage_seconds { key: \"love\" value: 1 }\n");
  Write(run + "/love/love.pt", "love weights");
  ASSERT_TRUE(Save(MilestoneKind::kPipeline).ok());
  const std::string fresh = Path("fresh_runs");
  auto r =
      RestoreMilestone(MilestoneKind::kPipeline, "walker2d", store_, fresh);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_THAT(r->restored_run, HasSubstr("fresh_runs/pipeline_walker2d"));
  EXPECT_TRUE(r->warm_start.empty());
  EXPECT_EQ(Read(fresh + "/pipeline_walker2d/love/love.pt"), "love weights");
  EXPECT_EQ(Read(fresh + "/pipeline_walker2d/pipeline.pbtxt"),
            Read(run + "/pipeline.pbtxt"));
  // an existing run folder is left alone
  Write(fresh + "/pipeline_walker2d/love/love.pt", "newer");
  r = RestoreMilestone(MilestoneKind::kPipeline, "walker2d", store_, fresh);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->restored_run.empty());
  EXPECT_THAT(r->message, HasSubstr("nothing restored"));
  EXPECT_EQ(Read(fresh + "/pipeline_walker2d/love/love.pt"), "newer");

  // sac: the training command warm-starts from the store in place
  WriteSacRun("hopper", 3000, {{3000, 3000}});
  ASSERT_TRUE(Save(MilestoneKind::kSac).ok());
  const std::string sac_store = store_;
  r = RestoreMilestone(MilestoneKind::kSac, "hopper", sac_store, fresh);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->warm_start, fs::absolute(store_ + "/hopper").string());
  EXPECT_THAT(r->message, HasSubstr("at step 3000"));
  Write(fresh + "/sac_hopper/checkpoints/ckpt-0000004000/state.pbtxt", "");
  r = RestoreMilestone(MilestoneKind::kSac, "hopper", sac_store, fresh);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_THAT(r->message, HasSubstr("resumes from them"));

  // nothing stored under the name: not an error
  r = RestoreMilestone(MilestoneKind::kSac, "pusher", sac_store, fresh);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->warm_start.empty());
  EXPECT_THAT(r->message, HasSubstr("no stored milestone"));
  EXPECT_THAT(RestoreMilestone(MilestoneKind::kIq, "hopper", sac_store, fresh),
              StatusIs(absl::StatusCode::kInvalidArgument, "hopper"));
}

TEST_F(MilestoneStoreTest, FailingSaveLeavesThePreviousMilestoneIntact) {
  WriteSacRun("hopper", 2000, {{1000, 400}, {2000, 3000}});
  ASSERT_TRUE(Save(MilestoneKind::kSac).ok());
  const std::string dst = store_ + "/hopper";
  const std::vector<std::string> before = Names(dst);

  // a newer milestone, but the run lost its config.pbtxt: the copy fails
  // after agent.pt, state.pbtxt and eval.csv were written into hopper.tmp
  WriteSacRun("hopper", 3000, {{1000, 400}, {2000, 3000}, {3000, 3100}},
              "agent 2");
  fs::remove(runs_ + "/sac_hopper/config.pbtxt");
  EXPECT_THAT(Save(MilestoneKind::kSac),
              StatusIs(absl::StatusCode::kNotFound, "config.pbtxt"));
  EXPECT_EQ(Read(dst + "/agent.pt"), "agent");
  EXPECT_EQ(Names(dst), before);
  EXPECT_THAT(Names(dst + "/actors"),
              ElementsAre("actor-0000001000.pt", "actor-0000002000.pt"));
  EXPECT_THAT(Names(store_), ElementsAre("hopper"));

  // a torn milestone in the run (agent.pt does not match its digest)
  Write(runs_ + "/sac_hopper/config.pbtxt", "env: \"Hopper-v4\"\n");
  Write(runs_ + "/sac_hopper/milestone/agent.pt", "torn");
  EXPECT_THAT(Save(MilestoneKind::kSac),
              StatusIs(absl::StatusCode::kDataLoss, "agent.pt"));
  EXPECT_EQ(Read(dst + "/agent.pt"), "agent");

  // a save killed between its two renames left only hopper.old: the next
  // call puts it back
  fs::rename(dst, dst + ".old");
  auto listed = ListMilestones(MilestoneKind::kSac, store_);
  ASSERT_TRUE(listed.ok()) << listed.status();
  ASSERT_EQ(listed->size(), 1u);
  EXPECT_EQ((*listed)[0].name, "hopper");
  EXPECT_EQ((*listed)[0].step, 2000);
  EXPECT_EQ((*listed)[0].actors, 2);
  EXPECT_GT((*listed)[0].bytes, 0);
  EXPECT_THAT(Names(store_), ElementsAre("hopper"));
}

}  // namespace
}  // namespace vte
