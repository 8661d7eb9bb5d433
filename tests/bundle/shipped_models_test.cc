// The version the server serves of each model in models/models.pbtxt (as
// the model repository picks it: the highest that loads) is the newest
// folder, acts with a trained policy, and carries what the serving API
// promises beyond Embed: a search index and OOD calibration (a version
// without them would serve Search and OOD scores as FAILED_PRECONDITION).
// And models/ is the model repository only: baselines and milestones live
// under artifacts/.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <string>

#include "vte/bundle/torch_bundle.h"
#include "vte/serving/model_repository.h"
#include "vte/serving/servable.h"
#include "vte/util/artifact_paths.h"
#include "vte/util/proto_text.h"
#include "vte/v1/model_manifest.pb.h"
#include "vte/v1/model_repository_config.pb.h"

namespace vte {
namespace {

TEST(ShippedModelsTest, ServedVersionsLoadWithSearchIndexAndOodCalibration) {
  serving::ModelRepository::Options options;
  options.root = std::string(VTE_SOURCE_DIR) + "/models";
  options.poll_interval = absl::ZeroDuration();
  options.loader = &LoadBundle;
  auto repo = serving::ModelRepository::Create(std::move(options));
  ASSERT_TRUE(repo.ok()) << repo.status();
  const auto models = (*repo)->List();
  ASSERT_FALSE(models.empty());
  for (const auto& model : models) {
    ASSERT_FALSE(model.versions.empty()) << model.name << ": no version";
    const auto& newest = model.versions.back();
    ASSERT_TRUE(newest.available)
        << model.name << "/" << newest.version << ": " << newest.error;
    auto served = (*repo)->Get(model.name, 0);
    ASSERT_TRUE(served.ok()) << served.status();
    ASSERT_EQ(served->version, newest.version) << model.name;
    const std::string dir = model.name + "/" + std::to_string(newest.version);
    const auto& m = served->bundle->manifest();
    EXPECT_TRUE(m.has_ood()) << dir << " has no OOD calibration";
    EXPECT_TRUE(m.files().count("search_index") == 1)
        << dir << " has no search index";
    EXPECT_TRUE(m.act_policy() == vte::v1::ModelManifest::CONDITIONAL_IQ ||
                m.act_policy() == vte::v1::ModelManifest::BEHAVIOUR_CLONING)
        << dir << " serves no trained conditional policy";
  }
}

TEST(ShippedModelsTest, TheModelRepositoryHoldsOnlyTheServedNames) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(VTE_SOURCE_DIR) / kModelRepositoryDir;
  auto config = ReadTextProto<vte::v1::ModelRepositoryConfig>(
      (root / "models.pbtxt").string());
  ASSERT_TRUE(config.ok()) << config.status();
  std::set<std::string> allowed = {"models.pbtxt"};
  for (const auto& model : config->models()) allowed.insert(model.name());
  for (const auto& entry : fs::directory_iterator(root)) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(allowed.count(name) == 1)
        << root.string() << "/" << name
        << " is not served (models/models.pbtxt); baselines go to "
        << kBaselinesDir << ", milestones to artifacts/milestones";
  }
}

}  // namespace
}  // namespace vte
