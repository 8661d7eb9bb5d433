#include "vte/train/monitor_set.h"

#include <algorithm>

#include "vte/util/random.h"

namespace vte {
namespace {

constexpr uint64_t kMonitorSeedSalt = 0x4D4F'4E49'544F'52ULL;  // "MONITOR"

}  // namespace

std::vector<int> MonitorEpisodes(const std::vector<int>& train,
                                 const std::vector<int>& held_out,
                                 uint64_t seed) {
  if (!held_out.empty()) return held_out;
  std::vector<int> pool = train;
  Rng pick(seed ^ kMonitorSeedSalt);
  Shuffle(pool, pick);
  pool.resize(std::max<size_t>(1, pool.size() / 10));
  std::sort(pool.begin(), pool.end());
  return pool;
}

uint64_t MonitorDrawSeed(uint64_t seed) {
  return seed ^ (kMonitorSeedSalt + 1);
}

}  // namespace vte
