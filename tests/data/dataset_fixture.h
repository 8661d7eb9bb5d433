// Shared helpers of the dataset tests: a synthetic dataset, field-by-field
// comparison and a fresh temporary folder per test.
#ifndef VTE_TESTS_DATA_DATASET_FIXTURE_H_
#define VTE_TESTS_DATA_DATASET_FIXTURE_H_

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/util/file_util.h"

// ASSERT/EXPECT that an absl::Status is OK, printing it otherwise.
#define VTE_ASSERT_OK(expr)               \
  do {                                    \
    const ::absl::Status vte_s_ = (expr); \
    ASSERT_TRUE(vte_s_.ok()) << vte_s_;   \
  } while (false)
#define VTE_EXPECT_OK(expr)               \
  do {                                    \
    const ::absl::Status vte_s_ = (expr); \
    EXPECT_TRUE(vte_s_.ok()) << vte_s_;   \
  } while (false)

namespace vte::data_testing {

inline DatasetAttributes TestAttributes(int obs_dim = 5, int act_dim = 2) {
  DatasetAttributes a;
  a.env_id = "Hopper-v4";
  a.obs_dim = obs_dim;
  a.act_dim = act_dim;
  a.level_names = {"flat", "hills", "stairs"};
  a.creator = "vte-trainer collect --env=Hopper-v4 --episodes=6";
  a.git_commit = "0123456789abcdef";
  a.created = "2024-01-02T03:04:05Z";
  return a;
}

// `episodes` episodes of 1..max_len steps with random values; levels cycle
// through -1, 0, 1, 2, every third episode is held out, odd episodes end
// terminated and even ones timed out.
inline TrajectoryDataset MakeDataset(int episodes, int max_len, uint32_t seed,
                                     int obs_dim = 5, int act_dim = 2) {
  TrajectoryDataset ds;
  ds.attrs = TestAttributes(obs_dim, act_dim);
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (int e = 0; e < episodes; ++e) {
    const int len =
        1 + static_cast<int>(rng() % static_cast<uint32_t>(max_len));
    std::vector<float> obs(len * obs_dim), next(len * obs_dim),
        act(len * act_dim), rew(len);
    std::vector<uint8_t> term(len, 0), timeout(len, 0);
    for (float& v : obs) v = normal(rng);
    for (float& v : next) v = normal(rng);
    for (float& v : act) v = normal(rng);
    for (float& v : rew) v = 1.0f + normal(rng);
    (e % 2 == 1 ? term : timeout)[len - 1] = 1;
    EpisodeInfo meta;
    meta.length = len;
    meta.ret = std::numeric_limits<double>::quiet_NaN();
    meta.level = e % 4 - 1;
    meta.split = e % 3 == 0 ? 1 : 0;
    meta.seed = 1000 + e;
    meta.policy = absl::StrCat("runs/sac/ckpt_", e, e == 1 ? "_\xc3\xbc" : "");
    const absl::Status s =
        ds.AppendEpisode(obs, next, act, rew, term, timeout, meta);
    EXPECT_TRUE(s.ok()) << s;
  }
  return ds;
}

inline void ExpectSameDataset(const TrajectoryDataset& a,
                              const TrajectoryDataset& b) {
  EXPECT_EQ(a.attrs.env_id, b.attrs.env_id);
  EXPECT_EQ(a.attrs.obs_dim, b.attrs.obs_dim);
  EXPECT_EQ(a.attrs.act_dim, b.attrs.act_dim);
  EXPECT_EQ(a.attrs.level_names, b.attrs.level_names);
  EXPECT_EQ(a.attrs.creator, b.attrs.creator);
  EXPECT_EQ(a.attrs.git_commit, b.attrs.git_commit);
  EXPECT_EQ(a.attrs.created, b.attrs.created);
  EXPECT_EQ(a.observations, b.observations);
  EXPECT_EQ(a.next_observations, b.next_observations);
  EXPECT_EQ(a.actions, b.actions);
  EXPECT_EQ(a.rewards, b.rewards);
  EXPECT_EQ(a.terminals, b.terminals);
  EXPECT_EQ(a.timeouts, b.timeouts);
  ASSERT_EQ(a.episodes.size(), b.episodes.size());
  for (size_t i = 0; i < a.episodes.size(); ++i) {
    SCOPED_TRACE(absl::StrCat("episode ", i));
    const EpisodeInfo& x = a.episodes[i];
    const EpisodeInfo& y = b.episodes[i];
    EXPECT_EQ(x.start, y.start);
    EXPECT_EQ(x.length, y.length);
    EXPECT_EQ(x.ret, y.ret);  // float64 on disk: bit-exact
    EXPECT_EQ(x.level, y.level);
    EXPECT_EQ(x.split, y.split);
    EXPECT_EQ(x.seed, y.seed);
    EXPECT_EQ(x.policy, y.policy);
  }
}

// A fresh folder per test under ::testing::TempDir(), removed afterwards.
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* info =
        ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = absl::StrCat("vte_data_", info->test_suite_name(), "_",
                                    info->name(), "_", ::getpid());
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    dir_ = (std::filesystem::path(::testing::TempDir()) / name).string();
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
    ASSERT_TRUE(MakeDirectories(dir_).ok());
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::string Path(const std::string& name) const { return dir_ + "/" + name; }
  // Names of the files in the folder, sorted.
  std::vector<std::string> Files() const {
    std::vector<std::string> names;
    for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
      names.push_back(entry.path().filename().string());
    }
    std::sort(names.begin(), names.end());
    return names;
  }

  std::string dir_;
};

}  // namespace vte::data_testing

#endif  // VTE_TESTS_DATA_DATASET_FIXTURE_H_
