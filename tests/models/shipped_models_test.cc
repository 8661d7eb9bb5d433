// The version the server would serve of each model in models/models.pbtxt
// (the highest) loads, acts with a trained policy, and carries what the
// serving API promises beyond Embed: a search index and OOD calibration.
// Session 8 shipped a HalfCheetah version without either, unnoticed.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>

#include "vte/models/bundle.h"
#include "vte/util/proto_text.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {
namespace {

namespace fs = std::filesystem;

TEST(ShippedModelsTest, ServedVersionsLoadWithSearchIndexAndOodCalibration) {
  const std::string root = std::string(VTE_SOURCE_DIR) + "/models";
  auto repo =
      ReadTextProto<vte::v1::ModelRepositoryConfig>(root + "/models.pbtxt");
  ASSERT_TRUE(repo.ok()) << repo.status();
  ASSERT_GT(repo->models_size(), 0);
  for (const auto& model : repo->models()) {
    const std::string base = model.base_path().empty()
                                 ? root + "/" + model.name()
                                 : model.base_path();
    int64_t newest = -1;
    for (const auto& e : fs::directory_iterator(base)) {
      const std::string v = e.path().filename().string();
      if (!v.empty() && v.find_first_not_of("0123456789") == std::string::npos)
        newest = std::max<int64_t>(newest, std::stoll(v));
    }
    ASSERT_GE(newest, 0) << "no version folder in " << base;
    const std::string dir = base + "/" + std::to_string(newest);
    auto bundle = Bundle::Load(dir);
    ASSERT_TRUE(bundle.ok()) << dir << ": " << bundle.status();
    const auto& m = (*bundle)->manifest();
    EXPECT_TRUE(m.has_ood()) << dir << " has no OOD calibration";
    EXPECT_TRUE(m.files().count("search_index") == 1)
        << dir << " has no search index";
    EXPECT_TRUE(m.act_policy() == vte::v1::ModelManifest::CONDITIONAL_IQ ||
                m.act_policy() == vte::v1::ModelManifest::BEHAVIOUR_CLONING)
        << dir << " serves no trained conditional policy";
  }
}

}  // namespace
}  // namespace vte
