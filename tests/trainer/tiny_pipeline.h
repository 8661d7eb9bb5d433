// A small synthetic three-level Hopper-shaped dataset and a tiny pipeline
// config that trains a real bundle on it in seconds (the trainer and
// serving tests that need a trained model).
#ifndef VTE_TESTS_TRAINER_TINY_PIPELINE_H_
#define VTE_TESTS_TRAINER_TINY_PIPELINE_H_

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "vte/data/trajectory_dataset.h"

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

// A pipeline config that trains LOVE, VTE and the heads on it in seconds.
inline constexpr char kTinyPipelineConfig[] = R"pb(
  env: "hopper"
  torch_threads: 1
  preprocessing { time_stride: 2 max_steps: 32 standardize_observations: true }
  love {
    hidden: 16
    num_skills: 4
    state_size: 4
    boundary_conv_layers: 2
    boundary_kernel: 3
    max_segments: 0
    max_segment_length: 8
    min_segment_length: 2
    kl_z_weight: 0.01
    kl_s_weight: 0.01
    kl_m_weight: 0.01
    vq_weight: 1.0
    infocost_init: 0.0
    infocost_lr: 1e-4
    infocost_max: 0.05
    elbo_budget: 0.5
    temperature_start: 1.0
    temperature_end: 0.1
    temperature_anneal_steps: 20
    skill_temperature: 0.1
    lr: 3e-3
    grad_clip: 10
    batch_size: 12
    epochs: 3
    eval_every: 6
    stop_clustering_error: 0.0
    log_every: 2
    checkpoint_every: 0
    heldout_fraction: 0.1
    seed: 1
  }
  vte {
    input: SKILL_LOGITS
    feature_width: 8
    model_width: 16
    layers: 1
    heads: 2
    ffn_width: 32
    dropout: 0.0
    activation: GELU
    embedding_dim: 4
    decoder_hidden: 16
    decoder_layers: 2
    bc_alpha: 0.5
    kld_alpha: 0.1
    lr: 3e-3
    batch_trajectories: 12
    transitions_per_trajectory: 8
    epochs: 4
    stop_mu_change: 0.0
    patience: 3
    keep_checkpoints: 2
    seed: 1
  }
  heads {
    hidden: [ 16 ]
    lr: 1e-2
    batch_size: 16
    epochs: 20
    test_trajectories: 9
    validation_fraction: 0.15
    seed: 1
  }
)pb";

}  // namespace vte::testing

#endif  // VTE_TESTS_TRAINER_TINY_PIPELINE_H_
