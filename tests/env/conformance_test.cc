// Our shipped MJCF files against Gymnasium's v4 reference models: the same
// compiled model and the same trajectory. Every clone compares with the
// golden data in tests/testdata/env/ (written from the reference models by
// env_golden_writer); where the reference models themselves are present
// (../shared/reference/mujoco-v4, or $VTE_SHARED_DIR), the test also
// compares with them directly and checks that the golden data is current.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <ostream>
#include <string>
#include <vector>

#include "tests/env/golden_data.h"
#include "tests/env/mujoco_fixture.h"
#include "vte/env/mujoco_model.h"
#include "vte/env/tasks.h"
#include "vte/util/file_util.h"

namespace vte {
namespace {

using testing::GoldenArray;
using testing::GoldenData;

struct Case {
  const char* env;
  const char* file;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.env; }

class ConformanceTest : public testing::MujocoTest,
                        public ::testing::WithParamInterface<Case> {
 protected:
  void SetUp() override {
    testing::MujocoTest::SetUp();
    auto task = TaskFor(GetParam().env);
    ASSERT_TRUE(task.ok()) << task.status();
    task_ = *std::move(task);
    ASSERT_EQ(task_.model_file, GetParam().file);
  }

  // The golden record of our shipped model (compiled from the embedded text).
  GoldenData Ours() const {
    auto xml = EmbeddedModelXml(task_.model_file);
    EXPECT_TRUE(xml.ok()) << xml.status();
    if (!xml.ok()) return {};
    auto model = LoadModelFromXml(task_.model_file, *xml);
    EXPECT_TRUE(model.ok()) << model.status();
    if (!model.ok()) return {};
    return testing::GoldenFor(**model, task_.frame_skip);
  }

  std::string ReferencePath() const {
    return testing::ReferenceModelDir() + "/" + task_.model_file;
  }

  std::string GoldenPath() const {
    return std::string(VTE_SOURCE_DIR) + "/tests/testdata/env/" +
           testing::GoldenFileName(task_.model_file);
  }

  MujocoTask task_;
};

std::vector<std::string> Names(const GoldenData& d) {
  std::vector<std::string> names;
  for (const GoldenArray& a : d.arrays) names.push_back(a.name);
  return names;
}

// Every array of `expected` is in `actual`, bit for bit.
void ExpectSameRecord(const GoldenData& actual, const GoldenData& expected,
                      const std::string& what) {
  EXPECT_EQ(Names(actual), Names(expected)) << what;
  for (const GoldenArray& e : expected.arrays) {
    const GoldenArray* a = actual.Find(e.name);
    ASSERT_NE(a, nullptr) << what << ": no array " << e.name;
    ASSERT_EQ(a->values.size(), e.values.size()) << what << ": " << e.name;
    int mismatches = 0;
    for (size_t i = 0; i < e.values.size(); ++i) {
      if (a->values[i] == e.values[i]) continue;
      if (++mismatches <= 3) {
        ADD_FAILURE() << what << ": " << e.name << "[" << i << "] is "
                      << a->values[i] << ", expected " << e.values[i];
      }
    }
    EXPECT_EQ(mismatches, 0) << what << ": " << e.name;
  }
}

TEST_P(ConformanceTest, CompiledModelAndTrajectoryMatchGoldenData) {
  auto text = ReadFile(GoldenPath());
  ASSERT_TRUE(text.ok()) << text.status()
                         << " (write it with env_golden_writer)";
  auto golden = testing::ParseGolden(*text);
  ASSERT_TRUE(golden.ok()) << golden.status();
  const GoldenArray* version = golden->Find("mujoco_version");
  ASSERT_NE(version, nullptr);
  ASSERT_EQ(version->values.size(), 1u);
  if (version->values[0] != mj_version()) {
    GTEST_SKIP() << GoldenPath() << " was written with MuJoCo "
                 << version->values[0] << ", this build links " << mj_version()
                 << ": compiled numbers and trajectories are only "
                    "bit-comparable under one version; skipping";
  }
  const GoldenData ours = Ours();
  ExpectSameRecord(ours, *golden, "ours vs golden data");

  // and the bodies actually moved
  const GoldenArray* qpos0 = ours.Find("qpos0");
  const GoldenArray* last =
      ours.Find("qpos@" + std::to_string(testing::kGoldenSteps));
  ASSERT_NE(qpos0, nullptr);
  ASSERT_NE(last, nullptr);
  EXPECT_NE(qpos0->values, last->values);
}

TEST_P(ConformanceTest, CompiledModelAndTrajectoryMatchReference) {
  if (!FileExists(ReferencePath())) {
    GTEST_SKIP() << "reference model " << ReferencePath()
                 << " not found (../shared is only present in CI; the "
                    "golden-data test covers this clone); skipping";
  }
  auto ref = LoadModelFromFile(ReferencePath());
  ASSERT_TRUE(ref.ok()) << ref.status();
  ExpectSameRecord(Ours(), testing::GoldenFor(**ref, task_.frame_skip),
                   "ours vs reference");
}

TEST_P(ConformanceTest, GoldenDataIsCurrent) {
  if (!FileExists(ReferencePath())) {
    GTEST_SKIP() << "reference model " << ReferencePath()
                 << " not found (../shared is only present in CI); skipping";
  }
  auto ref = LoadModelFromFile(ReferencePath());
  ASSERT_TRUE(ref.ok()) << ref.status();
  auto text = ReadFile(GoldenPath());
  ASSERT_TRUE(text.ok()) << text.status();
  auto golden = testing::ParseGolden(*text);
  ASSERT_TRUE(golden.ok()) << golden.status();
  ExpectSameRecord(*golden, testing::GoldenFor(**ref, task_.frame_skip),
                   "golden data vs reference (rerun env_golden_writer)");
}

INSTANTIATE_TEST_SUITE_P(
    AllEnvs, ConformanceTest,
    ::testing::Values(Case{"Hopper-v4", "hopper.xml"},
                      Case{"Walker2d-v4", "walker2d.xml"},
                      Case{"HalfCheetah-v4", "half_cheetah.xml"},
                      Case{"Pusher-v4", "pusher.xml"},
                      Case{"HumanoidStandup-v4", "humanoidstandup.xml"}),
    [](const auto& info) {
      std::string n = info.param.env;
      return n.substr(0, n.find('-'));
    });

}  // namespace
}  // namespace vte
