// LoadModuleChecked, the one loader every saved model goes through (LOVE,
// VTE, GCPC, heads, actors, the bundle's policy): a file saved for another
// config is refused by name and shape rather than adopted, as torch's own
// loader would.
#include "vte/nn/module_archive.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <fstream>

#include "tests/data/dataset_fixture.h"
#include "vte/nn/squashed_gaussian_actor.h"
#include "vte/rl/sac.h"

namespace vte {
namespace {

using ::testing::HasSubstr;

// A module whose only state is a buffer, to show buffers are checked too.
struct WithBufferImpl : torch::nn::Module {
  explicit WithBufferImpl(int64_t n) {
    stats = register_buffer("stats", torch::arange(n, torch::kFloat32));
  }
  torch::Tensor stats;
};
TORCH_MODULE(WithBuffer);

using ModuleArchiveTest = data_testing::TempDirTest;

TEST_F(ModuleArchiveTest, LoadsTheSavedWeightsInEvalMode) {
  torch::manual_seed(1);
  SquashedGaussianActor saved(5, 2, std::vector<int64_t>{8, 8});
  ASSERT_TRUE(SaveModuleAtomically(*saved, "actor", Path("a.pt")).ok());

  torch::manual_seed(2);
  SquashedGaussianActor loaded(5, 2, std::vector<int64_t>{8, 8});
  ASSERT_FALSE(torch::equal(loaded->parameters()[0], saved->parameters()[0]));
  ASSERT_TRUE(loaded->is_training());
  ASSERT_TRUE(LoadModuleChecked(*loaded, "actor", Path("a.pt")).ok());
  EXPECT_FALSE(loaded->is_training());
  const auto a = saved->named_parameters(), b = loaded->named_parameters();
  ASSERT_EQ(a.size(), b.size());
  for (const auto& p : a) EXPECT_TRUE(torch::equal(p.value(), b[p.key()]));
}

TEST_F(ModuleArchiveTest, RefusesAFileOfAnotherShapeNamingTheTensor) {
  SquashedGaussianActor saved(5, 2, std::vector<int64_t>{8, 8});
  ASSERT_TRUE(SaveModuleAtomically(*saved, "actor", Path("a.pt")).ok());
  SquashedGaussianActor wider(5, 2, std::vector<int64_t>{16, 8});
  const absl::Status s =
      LoadModuleChecked(*wider, "actor", Path("a.pt"), " (2 x 16)");
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("(2 x 16)"));
  EXPECT_THAT(s.message(), HasSubstr("has shape [8, 5]"));
  EXPECT_THAT(s.message(), HasSubstr("expects [16, 5]"));

  // LoadActor used to adopt whatever the file held
  auto actor = LoadActor(Path("a.pt"), 5, 2, 2, 16);
  EXPECT_EQ(actor.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(actor.status().message(), HasSubstr("2 x 16"));
  EXPECT_TRUE(LoadActor(Path("a.pt"), 5, 2, 2, 8).ok());
}

TEST_F(ModuleArchiveTest, ChecksBuffersToo) {
  WithBuffer saved(3);
  ASSERT_TRUE(SaveModuleAtomically(*saved, "stats", Path("b.pt")).ok());
  WithBuffer same(3), longer(4);
  EXPECT_TRUE(LoadModuleChecked(*same, "stats", Path("b.pt")).ok());
  const absl::Status s = LoadModuleChecked(*longer, "stats", Path("b.pt"));
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("stats has shape [3]"));
}

TEST_F(ModuleArchiveTest, MissingAndUnreadableFiles) {
  SquashedGaussianActor actor(5, 2, std::vector<int64_t>{8});
  const absl::Status missing =
      LoadModuleChecked(*actor, "actor", Path("none.pt"));
  EXPECT_EQ(missing.code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(missing.message(), HasSubstr("none.pt"));

  std::ofstream(Path("junk.pt")) << "not an archive";
  const absl::Status junk = LoadModuleChecked(*actor, "actor", Path("junk.pt"));
  EXPECT_EQ(junk.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(junk.message(), HasSubstr("cannot load actor"));
}

}  // namespace
}  // namespace vte
