// A small real Hopper-v4 dataset of scripted "levels" for the imitation
// tests: level l applies the constant torque torques[l] on every joint plus
// N(0, 0.1) noise, for at most `max_steps` steps (the hopper often falls
// first, so lengths vary). The first `held_out` episodes of each level are
// demonstrations (split 1).
#ifndef VTE_TESTS_RL_SCRIPTED_DATASET_H_
#define VTE_TESTS_RL_SCRIPTED_DATASET_H_

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "vte/data/trajectory_dataset.h"
#include "vte/env/tasks.h"
#include "vte/util/random.h"

namespace vte::testing {

inline TrajectoryDataset ScriptedHopperDataset(
    const std::vector<double>& torques, const std::vector<std::string>& names,
    int per_level, int held_out, int max_steps, uint64_t seed = 11) {
  auto env = MakeEnv("Hopper-v4");
  EXPECT_TRUE(env.ok()) << env.status();
  const EnvSpec spec = (*env)->spec();
  TrajectoryDataset ds;
  ds.attrs.env_id = spec.id;
  ds.attrs.obs_dim = spec.obs_dim;
  ds.attrs.act_dim = spec.act_dim;
  ds.attrs.level_names = names;
  Rng rng(seed);
  for (int i = 0; i < per_level; ++i) {
    for (size_t level = 0; level < torques.size(); ++level) {
      const int64_t episode_seed =
          static_cast<int64_t>(seed * 1000 + i * torques.size() + level);
      (*env)->Reset(episode_seed);
      std::vector<float> obs, next, act, rew;
      std::vector<uint8_t> term, timeout;
      std::vector<double> a(spec.act_dim);
      for (int t = 0; t < max_steps; ++t) {
        for (double v : (*env)->observation())
          obs.push_back(static_cast<float>(v));
        for (double& v : a)
          v = std::clamp(torques[level] + 0.1 * rng.Normal(), -1.0, 1.0);
        auto r = (*env)->Step(a);
        EXPECT_TRUE(r.ok()) << r.status();
        for (double v : (*env)->observation())
          next.push_back(static_cast<float>(v));
        for (double v : a) act.push_back(static_cast<float>(v));
        rew.push_back(static_cast<float>(r->reward));
        term.push_back(r->terminated ? 1 : 0);
        timeout.push_back(!r->terminated && t + 1 == max_steps ? 1 : 0);
        if (r->terminated) break;
      }
      EpisodeInfo meta;
      meta.length = static_cast<int64_t>(rew.size());
      meta.ret = std::numeric_limits<double>::quiet_NaN();
      meta.level = static_cast<int32_t>(level);
      meta.split = i < held_out ? 1 : 0;
      meta.seed = episode_seed;
      meta.policy = names[level];
      const absl::Status s =
          ds.AppendEpisode(obs, next, act, rew, term, timeout, meta);
      EXPECT_TRUE(s.ok()) << s;
    }
  }
  return ds;
}

}  // namespace vte::testing

#endif  // VTE_TESTS_RL_SCRIPTED_DATASET_H_
