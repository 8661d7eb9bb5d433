#include "vte/train/monitor_set.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

namespace vte {
namespace {

std::vector<int> Range(int from, int to) {
  std::vector<int> v;
  for (int i = from; i < to; ++i) v.push_back(i);
  return v;
}

TEST(MonitorSetTest, HeldOutEpisodesAreTheMonitorSet) {
  EXPECT_EQ(MonitorEpisodes(Range(0, 20), {20, 23}, 5),
            (std::vector<int>{20, 23}));
}

TEST(MonitorSetTest, WithoutHeldOutASeededSortedTenthOfTraining) {
  const std::vector<int> train = Range(100, 140);
  const std::vector<int> a = MonitorEpisodes(train, {}, 5);
  ASSERT_EQ(a.size(), 4u);
  EXPECT_TRUE(std::is_sorted(a.begin(), a.end()));
  for (int e : a) EXPECT_TRUE(e >= 100 && e < 140) << e;
  EXPECT_EQ(MonitorEpisodes(train, {}, 5), a);  // seeded
  EXPECT_NE(MonitorEpisodes(train, {}, 6), a);
  // at least one episode
  EXPECT_EQ(MonitorEpisodes({7, 8, 9}, {}, 5).size(), 1u);
}

TEST(MonitorSetTest, TheDrawSeedDiffersFromTheSeed) {
  EXPECT_NE(MonitorDrawSeed(5), 5u);
  EXPECT_EQ(MonitorDrawSeed(5), MonitorDrawSeed(5));
}

}  // namespace
}  // namespace vte
