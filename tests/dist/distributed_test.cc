// Data-parallel training on c10d + Gloo, with real processes: each test
// starts the ranks of a run as child processes of tests/dist/dist_worker on
// a free local port and reads what each rank reports.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/time/time.h"
#include "tests/test_util/free_port.h"
#include "vte/dist/data_parallel.h"
#include "vte/dist/distributed_options.h"
#include "vte/util/child_process.h"

namespace vte {
namespace {

struct RankResult {
  int exit_code = -1;
  std::string line;  // "ok ..." or "error ..."
};

// Runs `world` ranks of `scenario` (extra flags per rank from `extra`) and
// waits for all of them.
std::vector<RankResult> RunRanks(
    const std::string& scenario, int world,
    const std::function<std::vector<std::string>(int)>& extra = nullptr) {
  const std::string dir = ::testing::TempDir() + "/distributed_test_" +
                          scenario + "_" + std::to_string(::getpid());
  const int port = testing::FreePort();
  std::vector<std::unique_ptr<ChildProcess>> ranks;
  for (int r = 0; r < world; ++r) {
    std::vector<std::string> argv = {DIST_WORKER,
                                     "--scenario",
                                     scenario,
                                     "--rank",
                                     absl::StrCat(r),
                                     "--world_size",
                                     absl::StrCat(world),
                                     "--master_port",
                                     absl::StrCat(port),
                                     "--out",
                                     absl::StrCat(dir, ".", r)};
    if (extra) {
      for (auto& a : extra(r)) argv.push_back(a);
    }
    auto child = ChildProcess::Spawn(argv, {absl::StrCat(dir, ".", r, ".log"),
                                            absl::StrCat(dir, ".", r, ".log")});
    EXPECT_TRUE(child.ok()) << child.status();
    ranks.push_back(std::move(*child));
  }
  std::vector<RankResult> out(world);
  for (int r = 0; r < world; ++r) {
    auto code = ranks[r]->Wait(absl::Seconds(120));
    EXPECT_TRUE(code.ok()) << "rank " << r << ": " << code.status();
    out[r].exit_code = code.ok() ? *code : -1;
    std::ifstream in(absl::StrCat(dir, ".", r));
    std::getline(in, out[r].line);
  }
  return out;
}

std::vector<double> Numbers(const std::string& line) {
  std::vector<double> v;
  std::vector<std::string> parts = absl::StrSplit(line, ' ');
  for (size_t i = 1; i < parts.size(); ++i) v.push_back(std::stod(parts[i]));
  return v;
}

TEST(DistributedOptionsTest, EnvironmentThenFlags) {
  std::map<std::string, std::string> env = {{"RANK", "1"},
                                            {"WORLD_SIZE", "4"},
                                            {"MASTER_ADDR", "trainer-0.vte"},
                                            {"MASTER_PORT", "29400"},
                                            {"LOCAL_RANK", "0"}};
  auto lookup = [&](const char* n) -> const char* {
    auto it = env.find(n);
    return it == env.end() ? nullptr : it->second.c_str();
  };
  auto o = ResolveDistributedOptions({}, lookup);
  ASSERT_TRUE(o.ok()) << o.status();
  EXPECT_EQ(o->rank, 1);
  EXPECT_EQ(o->world_size, 4);
  EXPECT_EQ(o->local_rank, 0);
  EXPECT_EQ(o->master_addr, "trainer-0.vte");
  EXPECT_EQ(o->master_port, 29400);
  DistributedFlags f;
  f.rank = 3;
  f.master_addr = "10.0.0.2";
  o = ResolveDistributedOptions(f, lookup);
  ASSERT_TRUE(o.ok()) << o.status();
  EXPECT_EQ(o->rank, 3);
  EXPECT_EQ(o->master_addr, "10.0.0.2");

  env["WORLD_SIZE"] = "two";
  auto bad = ResolveDistributedOptions({}, lookup);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("WORLD_SIZE=two"), std::string::npos);
  env["WORLD_SIZE"] = "2";
  f.rank = 2;
  bad = ResolveDistributedOptions(f, lookup);
  EXPECT_NE(bad.status().message().find("--rank: rank 2 is outside [0, 2)"),
            std::string::npos)
      << bad.status();
  // nothing set: one process
  auto single = ResolveDistributedOptions(
      {}, [](const char*) { return static_cast<const char*>(nullptr); });
  ASSERT_TRUE(single.ok());
  EXPECT_FALSE(single->distributed());
}

TEST(DistributedShardTest, ContiguousNearlyEqualShardsAndTheirLossScale) {
  EXPECT_EQ(ShardOf(7, 0, 2).begin, 0);
  EXPECT_EQ(ShardOf(7, 0, 2).end, 4);
  EXPECT_EQ(ShardOf(7, 1, 2).begin, 4);
  EXPECT_EQ(ShardOf(7, 1, 2).end, 7);
  EXPECT_EQ(ShardOf(5, 2, 3).size(), 1);
  EXPECT_DOUBLE_EQ(LossScale(4, 7, 2), 8.0 / 7.0);
  EXPECT_DOUBLE_EQ(LossScale(5, 5, 1), 1.0);
}

TEST(DistributedTest, AllReduceSumsOverTwoRanks) {
  const auto r = RunRanks("allreduce", 2);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(r[k].exit_code, 0) << r[k].line;
    EXPECT_EQ(r[k].line, "ok 3 3 3 3");
  }
}

TEST(DistributedTest, ARankWithAnotherDigestIsRefusedAtRendezvous) {
  const auto r = RunRanks("digest", 2, [](int rank) {
    return std::vector<std::string>{"--digest", rank == 1 ? "99" : "1"};
  });
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(r[k].exit_code, 1) << r[k].line;
    EXPECT_NE(r[k].line.find("refused at rendezvous: rank 1 has digest "
                             "0000000000000063"),
              std::string::npos)
        << r[k].line;
  }
}

TEST(DistributedTest, ADeadRankIsNamedByTheOthers) {
  for (int die : {1, 0}) {
    SCOPED_TRACE(die);
    const auto r = RunRanks("die", 2, [die](int) {
      return std::vector<std::string>{"--die_rank", absl::StrCat(die),
                                      "--timeout", "10"};
    });
    const int survivor = 1 - die;
    EXPECT_EQ(r[die].exit_code, 3);
    EXPECT_EQ(r[survivor].exit_code, 1) << r[survivor].line;
    EXPECT_NE(r[survivor].line.find(absl::StrCat("rank ", die, " stopped")),
              std::string::npos)
        << r[survivor].line;
  }
}

// The same global batch and seed: 2 ranks (uneven shards of 7 rows, their
// own initial weights broadcast from rank 0) end where 1 rank does.
TEST(DistributedTest, TwoRanksTrainLikeOne) {
  const auto one = RunRanks("ddp", 1);
  const auto two = RunRanks("ddp", 2);
  ASSERT_EQ(one[0].exit_code, 0) << one[0].line;
  ASSERT_EQ(two[0].exit_code, 0) << two[0].line;
  ASSERT_EQ(two[1].exit_code, 0) << two[1].line;
  const auto w1 = Numbers(one[0].line), w20 = Numbers(two[0].line),
             w21 = Numbers(two[1].line);
  ASSERT_EQ(w1.size(), 6u * 16 + 16 + 16 + 1);
  ASSERT_EQ(w20.size(), w1.size());
  double worst = 0;
  for (size_t i = 0; i < w1.size(); ++i) {
    EXPECT_EQ(w20[i], w21[i]) << i;  // the ranks agree exactly
    worst = std::max(worst, std::abs(w20[i] - w1[i]));
  }
  // float32 sums in another order, through 5 Adam steps of lr 1e-2
  EXPECT_LT(worst, 1e-5);
}

}  // namespace
}  // namespace vte
