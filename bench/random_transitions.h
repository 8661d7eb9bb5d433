// The off-policy benchmarks' replay data: transitions of standard-normal
// observations and rewards and uniform actions in [-1, 1], 1 % terminal,
// drawn from `rng` in a fixed order, so a benchmark's buffer is the same in
// every run and on every rank.
#ifndef VTE_BENCH_RANDOM_TRANSITIONS_H_
#define VTE_BENCH_RANDOM_TRANSITIONS_H_

#include <vector>

#include "vte/train/replay_buffer.h"
#include "vte/util/random.h"

namespace vte::bench {

// Adds `count` transitions of `obs` / `act` dimensions to `buffer`.
inline void AddRandomTransitions(ReplayBuffer& buffer, int obs, int act,
                                 int count, Rng& rng) {
  std::vector<float> o(obs), a(act), n(obs);
  for (int i = 0; i < count; ++i) {
    for (auto& x : o) x = static_cast<float>(rng.Normal());
    for (auto& x : a) x = static_cast<float>(rng.Uniform(-1, 1));
    for (auto& x : n) x = static_cast<float>(rng.Normal());
    buffer.Add(o, a, static_cast<float>(rng.Normal()), n, rng.Uniform() < 0.01);
  }
}

}  // namespace vte::bench

#endif  // VTE_BENCH_RANDOM_TRANSITIONS_H_
