// The pipeline's stage calls refuse mismatched or missing inputs with an
// error naming the file, before any training, and the encoder table maps
// every --baseline value to its run folders.
#include "vte/models/pipeline_stages.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include "absl/strings/str_cat.h"
#include "tests/test_util/scripted_dataset.h"
#include "tests/test_util/status_matchers.h"
#include "vte/util/file_util.h"

namespace vte {
namespace {

using ::vte::testing::StatusIs;
using ::vte::v1::ModelManifest;

std::string Source(const std::string& rel) {
  return absl::StrCat(VTE_SOURCE_DIR, "/", rel);
}

TEST(PipelineStagesTest, EveryBaselineFlagHasItsEncoderAndFolders) {
  struct Want {
    const char* flag;
    ModelManifest::Encoder kind;
    const char* encoder_stage;
    const char* heads_stage;
    bool love;
  };
  for (const Want& w : {
           Want{"", ModelManifest::VTE, "vte", "heads_vte", true},
           Want{"vte-mlp", ModelManifest::VTE_MLP, "vte_mlp", "heads_vte_mlp",
                false},
           Want{"skill-pooling", ModelManifest::SKILL_POOLING, "vte",
                "heads_skill_pooling", true},
           Want{"gcpc", ModelManifest::GCPC, "gcpc", "heads_gcpc", false},
           Want{"gcpc-nr", ModelManifest::GCPC_NR, "gcpc_nr", "heads_gcpc_nr",
                false},
       }) {
    auto e = PipelineEncoderFromFlag(w.flag);
    ASSERT_TRUE(e.ok()) << w.flag;
    EXPECT_EQ(e->kind, w.kind) << w.flag;
    EXPECT_STREQ(e->encoder_stage, w.encoder_stage);
    EXPECT_STREQ(e->heads_stage, w.heads_stage);
    EXPECT_EQ(e->trains_love, w.love);
    EXPECT_EQ(e->gcpc, w.kind == ModelManifest::GCPC ||
                           w.kind == ModelManifest::GCPC_NR);
  }
  EXPECT_THAT(PipelineEncoderFromFlag("vae").status(),
              StatusIs(absl::StatusCode::kInvalidArgument, "vte-mlp"));
}

class PipelineStagesInputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = absl::StrCat(::testing::TempDir(), "/pipeline_stages_", getpid());
    ASSERT_TRUE(MakeDirectories(dir_).ok());
    dataset_ = dir_ + "/hopper.h5";
    ASSERT_TRUE(
        WriteDataset(dataset_, testing::ScriptedHopperDataset(
                                   {0.5, -0.5}, {"plus", "minus"}, 3, 1, 30))
            .ok());
  }
  std::string dir_, dataset_;
};

TEST_F(PipelineStagesInputTest, AConfigForAnotherTaskIsRefusedNamingBothFiles) {
  StageOptions o;
  o.out_dir = dir_ + "/love";
  const std::string config = Source("configs/pipeline_walker2d.pbtxt");
  auto love = RunLoveStage(config, dataset_, o);
  EXPECT_THAT(love.status(),
              StatusIs(absl::StatusCode::kInvalidArgument, dataset_));
  EXPECT_THAT(love.status(),
              StatusIs(absl::StatusCode::kInvalidArgument, "Walker2d-v4"));
  o.out_dir = dir_ + "/vte";
  EXPECT_THAT(RunVteStage(config, dataset_, "", o),
              StatusIs(absl::StatusCode::kInvalidArgument, config));
  EXPECT_FALSE(FileExists(dir_ + "/vte/model.pbtxt"));
}

TEST_F(PipelineStagesInputTest, MissingInputsAreNamed) {
  const std::string config = Source("configs/pipeline_hopper.pbtxt");
  StageOptions o;
  o.out_dir = dir_ + "/vte";
  EXPECT_THAT(RunVteStage(config, dataset_, dir_ + "/no_love/love.pt", o),
              StatusIs(absl::StatusCode::kNotFound, "no_love"));
  EXPECT_THAT(
      RunHeadsStage(config, dataset_, dir_ + "/no_vte", false, dir_ + "/h")
          .status(),
      StatusIs(absl::StatusCode::kNotFound, "no_vte"));
  EXPECT_THAT(RunGcpcStage("Walker2d-v4", Source("configs/gcpc_hopper.pbtxt"),
                           dataset_, true, o),
              StatusIs(absl::StatusCode::kInvalidArgument, "Walker2d-v4"));
}

}  // namespace
}  // namespace vte
