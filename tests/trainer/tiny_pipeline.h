// A small synthetic three-level Hopper-shaped dataset and a tiny pipeline
// config that trains a real bundle on it in seconds (the trainer and
// serving tests that need a trained model).
#ifndef VTE_TESTS_TRAINER_TINY_PIPELINE_H_
#define VTE_TESTS_TRAINER_TINY_PIPELINE_H_

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "vte/data/trajectory_dataset.h"
#include "vte/util/file_util.h"

namespace vte::testing {

inline constexpr int kObs = 11, kAct = 3;

// Three levels that act differently (mean action -0.5, 0, 0.5 with level-
// dependent wobble) and earn different returns; 24 training episodes and 4
// held-out demonstrations per level, 24-40 steps each.
inline TrajectoryDataset TinyLevelsDataset() {
  TrajectoryDataset ds;
  ds.attrs.env_id = "Hopper-v4";
  ds.attrs.obs_dim = kObs;
  ds.attrs.act_dim = kAct;
  ds.attrs.level_names = {"low", "medium", "expert"};
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 0.1f);
  for (int split = 0; split < 2; ++split) {
    for (int level = 0; level < 3; ++level) {
      for (int k = 0; k < (split == 0 ? 24 : 4); ++k) {
        const int len = 24 + static_cast<int>(rng() % 17);
        std::vector<float> obs(len * kObs), next(len * kObs), act(len * kAct),
            rew(len);
        std::vector<uint8_t> term(len, 0), timeout(len, 0);
        std::vector<float> x(kObs);
        for (float& v : x) v = noise(rng);
        for (int t = 0; t < len; ++t) {
          for (int j = 0; j < kAct; ++j) {
            act[t * kAct + j] =
                0.5f * (level - 1) +
                0.3f * static_cast<float>(std::sin(0.5 * t * (level + 1) + j)) +
                noise(rng);
          }
          for (int i = 0; i < kObs; ++i) {
            obs[t * kObs + i] = x[i];
            x[i] = 0.9f * x[i] + act[t * kAct + i % kAct] + noise(rng);
            next[t * kObs + i] = x[i];
          }
          rew[t] = 1.0f + level + noise(rng);
        }
        timeout[len - 1] = 1;
        EpisodeInfo meta;
        meta.length = len;
        meta.ret = std::nan("");
        meta.level = level;
        meta.split = static_cast<uint8_t>(split);
        meta.seed = static_cast<int64_t>(ds.episodes.size());
        meta.policy = "synthetic";
        const auto s =
            ds.AppendEpisode(obs, next, act, rew, term, timeout, meta);
        EXPECT_TRUE(s.ok()) << s;
      }
    }
  }
  return ds;
}

// A pipeline config that trains LOVE, VTE and the heads on it in seconds
// (tests/testdata/tiny_pipeline.pbtxt, also used by the script tests).
inline std::string TinyPipelineConfig() {
  std::ifstream in(std::string(VTE_SOURCE_DIR) +
                   "/tests/testdata/tiny_pipeline.pbtxt");
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_FALSE(text.str().empty()) << "tests/testdata/tiny_pipeline.pbtxt";
  return text.str();
}

// A fresh folder `dir` holding levels.h5 (TinyLevelsDataset) and
// pipeline.pbtxt (TinyPipelineConfig): what a trainer test runs on.
inline void MakeTinyPipelineFolder(const std::string& dir) {
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(WriteDataset(dir + "/levels.h5", TinyLevelsDataset()).ok());
  ASSERT_TRUE(
      WriteFileAtomically(dir + "/pipeline.pbtxt", TinyPipelineConfig()).ok());
}

}  // namespace vte::testing

#endif  // VTE_TESTS_TRAINER_TINY_PIPELINE_H_
