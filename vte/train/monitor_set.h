// The early-stopping monitor set of an offline run (VTE, GCPC): episodes the
// encoder does not train on, or, in a dataset without any, a seeded tenth of
// the training episodes, so that the stopping signal is read on a fixed set.
// Pure functions; no errors.
#ifndef VTE_TRAIN_MONITOR_SET_H_
#define VTE_TRAIN_MONITOR_SET_H_

#include <cstdint>
#include <vector>

namespace vte {

// `held_out` if not empty; otherwise max(1, |train| / 10) of `train` drawn
// with `seed`, in ascending order. `train` must not be empty.
std::vector<int> MonitorEpisodes(const std::vector<int>& train,
                                 const std::vector<int>& held_out,
                                 uint64_t seed);

// The seed of the monitor set's fixed draws (its decoder transitions, its
// masks), so that the monitor loss is comparable across epochs.
uint64_t MonitorDrawSeed(uint64_t seed);

}  // namespace vte

#endif  // VTE_TRAIN_MONITOR_SET_H_
