// A small dataset of random-action MuJoCo episodes for the client tests:
// episode e resets with seed 100 + e, has at most max_steps - 3e steps (so
// lengths differ), level e % 3 of {low, medium, expert}, and is held out
// when e % 4 == 3.
#ifndef VTE_TESTS_CLIENT_DEMO_DATASET_H_
#define VTE_TESTS_CLIENT_DEMO_DATASET_H_

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "tests/test_util/status_matchers.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/env/tasks.h"
#include "vte/util/random.h"

namespace vte::testing {

inline TrajectoryDataset MakeDemoDataset(const std::string& env_id,
                                         int episodes, int max_steps) {
  auto env = MakeEnv(env_id);
  EXPECT_THAT(env, IsOk());
  const EnvSpec& spec = (*env)->spec();
  TrajectoryDataset ds;
  ds.attrs.env_id = spec.id;
  ds.attrs.obs_dim = spec.obs_dim;
  ds.attrs.act_dim = spec.act_dim;
  ds.attrs.level_names = {"low", "medium", "expert"};
  ds.attrs.creator = "client tests";
  Rng rng(17);
  for (int e = 0; e < episodes; ++e) {
    (*env)->Reset(100 + e);
    std::vector<float> obs, next, act, rew;
    std::vector<uint8_t> term, timeout;
    std::vector<double> a(spec.act_dim);
    const int len = max_steps - 3 * e;
    for (int t = 0; t < len; ++t) {
      for (double x : (*env)->observation())
        obs.push_back(static_cast<float>(x));
      for (double& x : a) x = rng.Uniform(-1.0, 1.0);
      for (double x : a) act.push_back(static_cast<float>(x));
      auto r = (*env)->Step(a);
      EXPECT_THAT(r, IsOk());
      for (double x : (*env)->observation())
        next.push_back(static_cast<float>(x));
      rew.push_back(static_cast<float>(r->reward));
      const bool end = r->terminated || t + 1 == len;
      term.push_back(r->terminated ? 1 : 0);
      timeout.push_back(end && !r->terminated ? 1 : 0);
      if (end) break;
    }
    EpisodeInfo info;
    info.length = static_cast<int64_t>(rew.size());
    info.ret = std::numeric_limits<double>::quiet_NaN();
    info.level = e % 3;
    info.split = e % 4 == 3 ? 1 : 0;
    info.seed = 100 + e;
    EXPECT_THAT(ds.AppendEpisode(obs, next, act, rew, term, timeout, info),
                IsOk());
  }
  return ds;
}

}  // namespace vte::testing

#endif  // VTE_TESTS_CLIENT_DEMO_DATASET_H_
