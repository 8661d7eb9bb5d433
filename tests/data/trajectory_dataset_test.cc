// The trajectory dataset: in-memory building and checks, the HDF5 round trip,
// the reader's refusal of broken files, and the crash-safety of the writers.
#include "vte/data/trajectory_dataset.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "tests/data/dataset_fixture.h"
#include "vte/data/hdf5_io.h"
#include "vte/util/file_util.h"

namespace vte {
namespace {

using data_testing::ExpectSameDataset;
using data_testing::MakeDataset;
using data_testing::TestAttributes;
using ::testing::AnyOf;
using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();

// One episode of `len` steps with every value `v`.
struct Episode {
  std::vector<float> obs, next, act, rew;
  std::vector<uint8_t> term, timeout;
  Episode(int len, int obs_dim, int act_dim, float v)
      : obs(len * obs_dim, v),
        next(len * obs_dim, v),
        act(len * act_dim, v),
        rew(len, v),
        term(len, 0),
        timeout(len, 0) {}
  absl::Status AppendTo(TrajectoryDataset& ds, EpisodeInfo meta) const {
    return ds.AppendEpisode(obs, next, act, rew, term, timeout,
                            std::move(meta));
  }
};

EpisodeInfo Meta(int64_t length, double ret = kUnset, int level = 0) {
  EpisodeInfo m;
  m.length = length;
  m.ret = ret;
  m.level = level;
  return m;
}

// ---- In memory --------------------------------------------------------------

TEST(TrajectoryDatasetTest, AppendEpisodeFillsStartAndComputesReturn) {
  TrajectoryDataset ds;
  ds.attrs = TestAttributes(3, 2);
  VTE_ASSERT_OK(Episode(4, 3, 2, 0.5f).AppendTo(ds, Meta(4)));
  VTE_ASSERT_OK(Episode(2, 3, 2, 1.5f).AppendTo(ds, Meta(2, 3.0)));
  EXPECT_EQ(ds.num_steps(), 6);
  EXPECT_EQ(ds.num_episodes(), 2);
  EXPECT_EQ(ds.episodes[0].start, 0);
  EXPECT_EQ(ds.episodes[1].start, 4);
  EXPECT_DOUBLE_EQ(ds.episodes[0].ret, 2.0);
  EXPECT_EQ(ds.observations.size(), 18u);
  EXPECT_EQ(ds.actions.size(), 12u);
  EXPECT_TRUE(ds.Validate().ok());
}

TEST(TrajectoryDatasetTest, AppendEpisodeRefusesBadInputAndAppendsNothing) {
  TrajectoryDataset ds;
  ds.attrs = TestAttributes(3, 2);
  const Episode ok(4, 3, 2, 0.5f);
  struct Case {
    std::function<absl::Status()> append;
    const char* expect;
  } cases[] = {
      {[&] { return ok.AppendTo(ds, Meta(5)); },
       "obs has 12 values, expected 15"},
      {[&] { return ok.AppendTo(ds, Meta(0)); }, "length = 0"},
      {[&] {
         Episode e = ok;
         e.act.pop_back();
         return e.AppendTo(ds, Meta(4));
       },
       "actions has 7 values"},
      {[&] {
         Episode e = ok;
         e.obs[7] = kNaN;
         return e.AppendTo(ds, Meta(4));
       },
       "obs at step 2, component 1 is NaN"},
      {[&] {
         Episode e = ok;
         e.rew[3] = std::numeric_limits<float>::infinity();
         return e.AppendTo(ds, Meta(4));
       },
       "rewards at step 3 is +inf"},
      {[&] {
         Episode e = ok;
         e.term[1] = 7;
         return e.AppendTo(ds, Meta(4));
       },
       "terminals at step 1 = 7"},
      {[&] { return ok.AppendTo(ds, Meta(4, kUnset, 3)); }, "level = 3"},
      {[&] { return ok.AppendTo(ds, Meta(4, kUnset, -2)); }, "level = -2"},
      {[&] {
         EpisodeInfo m = Meta(4);
         m.split = 2;
         return ok.AppendTo(ds, m);
       },
       "split = 2"},
      {[&] { return ok.AppendTo(ds, Meta(4, 0.0)); },
       "does not match the sum of rewards 2"},
  };
  for (const Case& c : cases) {
    const absl::Status s = c.append();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
    EXPECT_THAT(s.message(), HasSubstr(c.expect));
  }
  EXPECT_EQ(ds.num_steps(), 0);
  EXPECT_TRUE(ds.observations.empty());
  EXPECT_EQ(ds.num_episodes(), 0);

  TrajectoryDataset no_dims;
  EXPECT_EQ(ok.AppendTo(no_dims, Meta(4)).code(),
            absl::StatusCode::kFailedPrecondition);
}

TEST(TrajectoryDatasetTest, EpisodeViewsSelectTheEpisodesRows) {
  TrajectoryDataset ds;
  ds.attrs = TestAttributes(3, 2);
  VTE_ASSERT_OK(Episode(4, 3, 2, 0.5f).AppendTo(ds, Meta(4)));
  VTE_ASSERT_OK(Episode(2, 3, 2, 1.5f).AppendTo(ds, Meta(2)));
  const auto obs = ds.EpisodeObservations(1);
  ASSERT_EQ(obs.size(), 6u);
  EXPECT_EQ(obs.data(), ds.observations.data() + 12);
  EXPECT_EQ(ds.EpisodeActions(1).size(), 4u);
  EXPECT_EQ(ds.EpisodeActions(1).data(), ds.actions.data() + 8);
  EXPECT_THAT(ds.EpisodeRewards(0),
              ::testing::ElementsAre(0.5f, 0.5f, 0.5f, 0.5f));
  EXPECT_TRUE(ds.EpisodeObservations(2).empty());
  EXPECT_TRUE(ds.EpisodeRewards(-1).empty());
}

TEST(TrajectoryDatasetTest, MergeOffsetsEpisodesAndChecksCompatibility) {
  TrajectoryDataset a = MakeDataset(3, 10, 1);
  const TrajectoryDataset b = MakeDataset(2, 10, 2);
  const int64_t a_steps = a.num_steps();
  VTE_ASSERT_OK(a.Merge(b));
  ASSERT_EQ(a.num_episodes(), 5);
  EXPECT_EQ(a.episodes[3].start, a_steps);
  EXPECT_EQ(a.num_steps(), a_steps + b.num_steps());
  EXPECT_TRUE(a.Validate().ok()) << a.Validate();
  EXPECT_TRUE(std::equal(b.EpisodeObservations(1).begin(),
                         b.EpisodeObservations(1).end(),
                         a.EpisodeObservations(4).begin()));

  // Self-merge doubles.
  TrajectoryDataset c = b;
  VTE_ASSERT_OK(c.Merge(c));
  EXPECT_EQ(c.num_episodes(), 4);
  EXPECT_TRUE(c.Validate().ok());

  // An empty dataset adopts the attributes.
  TrajectoryDataset empty;
  VTE_ASSERT_OK(empty.Merge(b));
  EXPECT_EQ(empty.attrs.env_id, "Hopper-v4");
  EXPECT_EQ(empty.num_episodes(), 2);

  TrajectoryDataset other_env = MakeDataset(1, 5, 3);
  other_env.attrs.env_id = "Walker2d-v4";
  TrajectoryDataset d = b;
  EXPECT_THAT(d.Merge(other_env).message(), HasSubstr("env_id 'Walker2d-v4'"));
  TrajectoryDataset other_levels = MakeDataset(1, 5, 3);
  other_levels.attrs.level_names = {"flat", "hills", "ice"};
  EXPECT_THAT(d.Merge(other_levels).message(), HasSubstr("level_names"));
  EXPECT_THAT(d.Merge(MakeDataset(1, 5, 3, 4, 2)).message(),
              HasSubstr("obs_dim"));
  EXPECT_EQ(d.num_episodes(), 2);  // unchanged by the failures

  // Provenance lines accumulate.
  TrajectoryDataset later = MakeDataset(1, 5, 4);
  later.attrs.creator = "vte-trainer collect --more";
  later.attrs.git_commit = "fedcba";
  VTE_ASSERT_OK(d.Merge(later));
  EXPECT_EQ(d.attrs.creator,
            "vte-trainer collect --env=Hopper-v4 --episodes=6\nvte-trainer "
            "collect --more");
  EXPECT_EQ(d.attrs.git_commit, "0123456789abcdef\nfedcba");
  VTE_ASSERT_OK(d.Merge(later));
  EXPECT_EQ(d.attrs.git_commit, "0123456789abcdef\nfedcba");
}

TEST(TrajectoryDatasetTest, ValidateNamesTheFirstProblem) {
  const TrajectoryDataset good = MakeDataset(4, 10, 5);
  ASSERT_TRUE(good.Validate().ok());
  struct Case {
    std::function<void(TrajectoryDataset&)> breaks;
    const char* expect;
  } cases[] = {
      {[](TrajectoryDataset& d) { d.attrs.obs_dim = 0; }, "obs_dim = 0"},
      {[](TrajectoryDataset& d) { d.actions.pop_back(); }, "actions: "},
      {[](TrajectoryDataset& d) { d.episodes[0].start = 1; },
       "episodes/start[0] = 1"},
      {[](TrajectoryDataset& d) { d.episodes.pop_back(); },
       "episodes cover steps"},
      {[](TrajectoryDataset& d) { d.episodes[2].length = -1; },
       "episodes/length[2] = -1"},
      {[](TrajectoryDataset& d) { d.next_observations[3] = kNaN; },
       "next_observations[0][3] is NaN (episode 0, step 0)"},
      {[](TrajectoryDataset& d) { d.timeouts[0] = 2; }, "timeouts[0] = 2"},
      {[](TrajectoryDataset& d) { d.episodes[1].ret = kUnset; },
       "episodes/return[1] = nan"},
  };
  for (const Case& c : cases) {
    TrajectoryDataset d = good;
    c.breaks(d);
    const absl::Status s = d.Validate("my.h5");
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(s.message()), StartsWith("my.h5: "));
    EXPECT_THAT(s.message(), HasSubstr(c.expect));
  }
}

TEST(TrajectoryDatasetTest, SummaryCoversEveryLevelAndTheSplits) {
  TrajectoryDataset ds;
  ds.attrs = TestAttributes(3, 2);
  VTE_ASSERT_OK(Episode(4, 3, 2, 1.0f).AppendTo(ds, Meta(4, kUnset, 0)));
  VTE_ASSERT_OK(Episode(2, 3, 2, 1.0f).AppendTo(ds, Meta(2, kUnset, 0)));
  EpisodeInfo held = Meta(6, kUnset, 2);
  held.split = 1;
  VTE_ASSERT_OK(Episode(6, 3, 2, 0.5f).AppendTo(ds, held));
  VTE_ASSERT_OK(Episode(1, 3, 2, 1.0f).AppendTo(ds, Meta(1, kUnset, -1)));
  const std::string text = SummarizeDataset(ds);
  EXPECT_THAT(
      text, HasSubstr("Hopper-v4: obs_dim 3, act_dim 2, 4 episodes, 13 steps"));
  // flat: returns 4 and 2, lengths 4 and 2, both train.
  EXPECT_THAT(text,
              ::testing::ContainsRegex(
                  "flat +2 +6 +3.00 \\+- 1.00 +2.00 +4.00 +3.0 +2 +4 +2 +0"));
  EXPECT_THAT(text, ::testing::ContainsRegex("hills +0 +0 +-"));
  EXPECT_THAT(
      text, ::testing::ContainsRegex("stairs +1 +6 +3.00 \\+- 0.00 .* +0 +1"));
  EXPECT_THAT(text, ::testing::ContainsRegex("\\(unknown\\) +1 +1 "));
  EXPECT_THAT(text, ::testing::ContainsRegex("all +4 +13 .* +3 +1\n"));
}

// ---- Files ------------------------------------------------------------------

using DatasetFileTest = data_testing::TempDirTest;

TEST_F(DatasetFileTest, RoundTripPreservesEveryField) {
  const TrajectoryDataset ds = MakeDataset(7, 50, 11);
  const std::string path = Path("data.h5");
  VTE_ASSERT_OK(WriteDataset(path, ds));
  auto back = ReadDataset(path);
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectSameDataset(ds, *back);
  EXPECT_EQ(Files(), std::vector<std::string>{"data.h5"});  // no temporary left
}

TEST_F(DatasetFileTest, RoundTripOfAnEmptyDataset) {
  TrajectoryDataset ds;
  ds.attrs = TestAttributes(17, 6);
  ds.attrs.level_names.clear();
  const std::string path = Path("empty.h5");
  VTE_ASSERT_OK(WriteDataset(path, ds));
  auto back = ReadDataset(path);
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectSameDataset(ds, *back);
  EXPECT_EQ(back->num_steps(), 0);
}

TEST_F(DatasetFileTest, WriterFillsCreatedWhenEmpty) {
  TrajectoryDataset ds = MakeDataset(1, 5, 1);
  ds.attrs.created.clear();
  VTE_ASSERT_OK(WriteDataset(Path("d.h5"), ds));
  auto back = ReadDataset(Path("d.h5"));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_TRUE(std::regex_match(
      back->attrs.created, std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ)")))
      << back->attrs.created;
}

TEST_F(DatasetFileTest, MissingFileIsNotFound) {
  auto r = ReadDataset(Path("nope.h5"));
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(r.status().message(), HasSubstr("nope.h5"));
}

TEST_F(DatasetFileTest, NonHdf5FileIsRefused) {
  const std::string path = Path("data.h5");
  VTE_ASSERT_OK(WriteFileAtomically(path, "step,reward\n0,1.0\n"));
  auto r = ReadDataset(path);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(r.status().message(), HasSubstr("not an HDF5 file"));
}

TEST_F(DatasetFileTest, TruncatedFileIsDataLoss) {
  const std::string path = Path("data.h5");
  VTE_ASSERT_OK(WriteDataset(path, MakeDataset(20, 200, 3)));
  const auto size = std::filesystem::file_size(path);
  const std::string original = *ReadFile(path);
  for (uintmax_t keep : {size - 1, size * 9 / 10, size / 2, uintmax_t{4096},
                         uintmax_t{100}, uintmax_t{7}, uintmax_t{0}}) {
    SCOPED_TRACE(absl::StrCat("kept ", keep, " of ", size, " bytes"));
    ASSERT_TRUE(
        WriteFileAtomically(path, absl::string_view(original).substr(0, keep))
            .ok());
    auto r = ReadDataset(path);
    ASSERT_FALSE(r.ok());
    EXPECT_THAT(r.status().code(), AnyOf(absl::StatusCode::kDataLoss,
                                         absl::StatusCode::kInvalidArgument));
    EXPECT_THAT(std::string(r.status().message()), StartsWith(path + ": "));
    if (keep >= 4096) {
      EXPECT_EQ(r.status().code(), absl::StatusCode::kDataLoss);
      EXPECT_THAT(r.status().message(), HasSubstr("truncated"));
    }
  }
}

TEST_F(DatasetFileTest, CorruptedBytesAreDetected) {
  const std::string path = Path("data.h5");
  VTE_ASSERT_OK(WriteDataset(path, MakeDataset(20, 200, 3)));
  const std::string original = *ReadFile(path);
  VTE_ASSERT_OK(WriteFileAtomically(Path("copy.h5"), original));
  // The middle of the file is compressed step data: the checksums catch it.
  std::string bad = original;
  for (size_t i = 0; i < 16; ++i) bad[bad.size() / 2 + i] ^= 0x5a;
  VTE_ASSERT_OK(WriteFileAtomically(path, bad));
  auto r = ReadDataset(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kDataLoss) << r.status();
  EXPECT_THAT(std::string(r.status().message()), StartsWith(path + ": "));
  EXPECT_THAT(r.status().message(), HasSubstr("corrupted"));

  // Anywhere else: an error, or the same numbers (the byte was unused space,
  // e.g. empty B-tree slots, or a string in HDF5's unchecksummed global heap):
  // never a crash, never silently different step data.
  const auto numbers_only = [](TrajectoryDataset d) {
    d.attrs.env_id = d.attrs.creator = d.attrs.git_commit = d.attrs.created =
        "";
    d.attrs.level_names.clear();
    for (EpisodeInfo& e : d.episodes) e.policy.clear();
    return d;
  };
  const TrajectoryDataset expected =
      numbers_only(*ReadDataset(Path("copy.h5")));
  int detected = 0;
  constexpr int kProbes = 150;
  for (int k = 0; k < kProbes; ++k) {
    bad = original;
    const size_t at = original.size() * k / kProbes;
    for (size_t i = at; i < std::min(at + 8, bad.size()); ++i) bad[i] ^= 0xa5;
    VTE_ASSERT_OK(WriteFileAtomically(path, bad));
    auto probe = ReadDataset(path);
    if (!probe.ok()) {
      ++detected;
      EXPECT_THAT(probe.status().code(),
                  AnyOf(absl::StatusCode::kDataLoss,
                        absl::StatusCode::kInvalidArgument))
          << probe.status();
    } else {
      SCOPED_TRACE(absl::StrCat("undetected corruption at byte ", at, " of ",
                                bad.size()));
      ExpectSameDataset(expected, numbers_only(*std::move(probe)));
    }
  }
  std::printf("corruption probes detected: %d of %d\n", detected, kProbes);
  EXPECT_GT(detected, kProbes / 2);
}

// ---- Broken files: each names the field -------------------------------------

struct BreakCase {
  std::string name;
  std::function<void(hid_t file, const TrajectoryDataset& ds)> edit;
  std::vector<std::string> expect;  // substrings of the message
};
void PrintTo(const BreakCase& c, std::ostream* os) { *os << c.name; }

template <typename T>
std::vector<T> ReadBack(hid_t file, const char* name) {
  std::vector<hsize_t> dims;
  std::vector<T> v;
  const absl::Status s = hdf5::ReadArray(file, name, 1, &dims, &v);
  EXPECT_TRUE(s.ok()) << s;
  return v;
}

void Put(const absl::Status& s) { ASSERT_TRUE(s.ok()) << s; }

template <typename T>
void Replace(hid_t file, const char* name, const std::vector<T>& v,
             std::vector<hsize_t> dims = {}) {
  if (dims.empty()) dims = {v.size()};
  Put(hdf5::WriteArray(file, name, v, dims));
}

hsize_t Steps(const TrajectoryDataset& ds) {
  return static_cast<hsize_t>(ds.num_steps());
}

std::vector<BreakCase> BreakCases() {
  using DS = TrajectoryDataset;
  return {
      {"MissingFormat",
       [](hid_t f, const DS&) { Put(hdf5::DeleteAttribute(f, "format")); },
       {"not a vte-trajectories file", "'format' is missing"}},
      {"WrongFormat",
       [](hid_t f, const DS&) {
         Put(hdf5::WriteStringAttribute(f, "format", "d4rl"));
       },
       {"attribute 'format' is 'd4rl', expected 'vte-trajectories'"}},
      {"FormatVersion2",
       [](hid_t f, const DS&) {
         Put(hdf5::WriteIntAttribute(f, "format_version", 2));
       },
       {"format_version 2 is not supported",
        "reads vte-trajectories format_version 1"}},
      {"FormatVersionAsString",
       [](hid_t f, const DS&) {
         Put(hdf5::WriteStringAttribute(f, "format_version", "1"));
       },
       {"attribute 'format_version' is variable-length string, expected an "
        "integer"}},
      {"MissingEnvId",
       [](hid_t f, const DS&) { Put(hdf5::DeleteAttribute(f, "env_id")); },
       {"attribute 'env_id' is missing"}},
      {"ZeroObsDim",
       [](hid_t f, const DS&) {
         Put(hdf5::WriteIntAttribute(f, "obs_dim", 0));
       },
       {"attribute 'obs_dim' = 0"}},
      {"ObservationsFloat64",
       [](hid_t f, const DS& ds) {
         std::vector<double> v(ds.observations.begin(), ds.observations.end());
         Replace(f, "observations", v,
                 {Steps(ds), static_cast<hsize_t>(ds.attrs.obs_dim)});
       },
       {"observations: stored as float64, expected float32"}},
      {"TerminalsFloat32",
       [](hid_t f, const DS& ds) {
         Replace(f, "terminals",
                 std::vector<float>(ds.terminals.begin(), ds.terminals.end()));
       },
       {"terminals: stored as float32, expected uint8"}},
      {"SeedInt32",
       [](hid_t f, const DS& ds) {
         std::vector<int32_t> v(ds.episodes.size(), 1);
         Replace(f, "episodes/seed", v);
       },
       {"episodes/seed: stored as int32, expected int64"}},
      {"ObservationsWrongWidth",
       [](hid_t f, const DS& ds) {
         std::vector<float> v(Steps(ds) * (ds.attrs.obs_dim + 1), 0.0f);
         Replace(f, "observations", v,
                 {Steps(ds), static_cast<hsize_t>(ds.attrs.obs_dim + 1)});
       },
       {"observations: shape (", ", 6) but obs_dim = 5"}},
      {"ActionsOneStepShort",
       [](hid_t f, const DS& ds) {
         std::vector<float> v((Steps(ds) - 1) * ds.attrs.act_dim, 0.0f);
         Replace(f, "actions", v,
                 {Steps(ds) - 1, static_cast<hsize_t>(ds.attrs.act_dim)});
       },
       {"actions: ", " steps but observations has "}},
      {"RewardsTwoDimensional",
       [](hid_t f, const DS& ds) {
         Replace(f, "rewards", ds.rewards, {Steps(ds), 1});
       },
       {"rewards: expected 1 dimension, found 2"}},
      {"MissingTimeouts",
       [](hid_t f, const DS&) { Put(hdf5::DeleteLink(f, "timeouts")); },
       {"timeouts: dataset is missing"}},
      {"MissingEpisodes",
       [](hid_t f, const DS&) { Put(hdf5::DeleteLink(f, "episodes")); },
       {"group 'episodes' is missing"}},
      {"EpisodeGap",
       [](hid_t f, const DS&) {
         auto start = ReadBack<int64_t>(f, "episodes/start");
         start[2] += 1;
         Replace(f, "episodes/start", start);
       },
       {"episodes/start[2] = ", "outside any episode"}},
      {"EpisodeOverlap",
       [](hid_t f, const DS&) {
         auto start = ReadBack<int64_t>(f, "episodes/start");
         start[2] -= 1;
         Replace(f, "episodes/start", start);
       },
       {"episodes/start[2] = ", "overlaps episode 1"}},
      {"EpisodeUnsorted",
       [](hid_t f, const DS&) {
         auto start = ReadBack<int64_t>(f, "episodes/start");
         auto length = ReadBack<int64_t>(f, "episodes/length");
         std::swap(start[1], start[2]);
         std::swap(length[1], length[2]);
         Replace(f, "episodes/start", start);
         Replace(f, "episodes/length", length);
       },
       {"episodes/start[1] = "}},
      {"EpisodeZeroLength",
       [](hid_t f, const DS&) {
         auto length = ReadBack<int64_t>(f, "episodes/length");
         length[1] = 0;
         Replace(f, "episodes/length", length);
       },
       {"episodes/length[1] = 0, must be positive"}},
      {"EpisodesDoNotCoverAllSteps",
       [](hid_t f, const DS&) {  // drop the last episode from the table
         auto start = ReadBack<int64_t>(f, "episodes/start");
         auto length = ReadBack<int64_t>(f, "episodes/length");
         auto ret = ReadBack<double>(f, "episodes/return");
         auto level = ReadBack<int32_t>(f, "episodes/level");
         auto split = ReadBack<uint8_t>(f, "episodes/split");
         auto seed = ReadBack<int64_t>(f, "episodes/seed");
         auto policy = hdf5::ReadStringArray(f, "episodes/policy");
         ASSERT_TRUE(policy.ok());
         start.pop_back();
         length.pop_back();
         ret.pop_back();
         level.pop_back();
         split.pop_back();
         seed.pop_back();
         policy->pop_back();
         Replace(f, "episodes/start", start);
         Replace(f, "episodes/length", length);
         Replace(f, "episodes/return", ret);
         Replace(f, "episodes/level", level);
         Replace(f, "episodes/split", split);
         Replace(f, "episodes/seed", seed);
         Put(hdf5::WriteStringArray(f, "episodes/policy", *policy));
       },
       {"episodes cover steps [0, ", ") but the step arrays have "}},
      {"EpisodeColumnsDisagree",
       [](hid_t f, const DS& ds) {
         Replace(f, "episodes/level",
                 std::vector<int32_t>(ds.episodes.size() - 1, 0));
       },
       {"episodes/level: 5 entries but episodes/start has 6"}},
      {"NaNObservation",
       [](hid_t f, const DS& ds) {
         std::vector<float> v = ds.observations;
         v[7 * ds.attrs.obs_dim + 2] = kNaN;
         Replace(f, "observations", v,
                 {Steps(ds), static_cast<hsize_t>(ds.attrs.obs_dim)});
       },
       {"observations[7][2] is NaN"}},
      {"InfAction",
       [](hid_t f, const DS& ds) {
         std::vector<float> v = ds.actions;
         v[3 * ds.attrs.act_dim + 1] = -std::numeric_limits<float>::infinity();
         Replace(f, "actions", v,
                 {Steps(ds), static_cast<hsize_t>(ds.attrs.act_dim)});
       },
       {"actions[3][1] is -inf"}},
      {"NaNReward",
       [](hid_t f, const DS& ds) {
         std::vector<float> v = ds.rewards;
         v[5] = kNaN;
         Replace(f, "rewards", v);
       },
       {"rewards[5] is NaN"}},
      {"TerminalTwo",
       [](hid_t f, const DS& ds) {
         std::vector<uint8_t> v = ds.terminals;
         v[4] = 2;
         Replace(f, "terminals", v);
       },
       {"terminals[4] = 2, must be 0 or 1"}},
      {"LevelOutOfRange",
       [](hid_t f, const DS&) {
         auto level = ReadBack<int32_t>(f, "episodes/level");
         level[0] = 3;
         Replace(f, "episodes/level", level);
       },
       {"episodes/level[0] = 3, must be in [-1, 3)"}},
      {"SplitTwo",
       [](hid_t f, const DS&) {
         auto split = ReadBack<uint8_t>(f, "episodes/split");
         split[4] = 2;
         Replace(f, "episodes/split", split);
       },
       {"episodes/split[4] = 2, must be 0 (train) or 1 (held-out)"}},
      {"ReturnDoesNotMatchRewards",
       [](hid_t f, const DS&) {
         auto ret = ReadBack<double>(f, "episodes/return");
         ret[3] += 1.0;
         Replace(f, "episodes/return", ret);
       },
       {"episodes/return[3] = ", "does not match the sum of its rewards"}},
      {"PolicyNotStrings",
       [](hid_t f, const DS& ds) {
         Replace(f, "episodes/policy",
                 std::vector<int64_t>(ds.episodes.size(), 0));
       },
       {"episodes/policy: stored as int64, expected strings"}},
  };
}

class BrokenFileTest : public data_testing::TempDirTest,
                       public ::testing::WithParamInterface<BreakCase> {};

TEST_P(BrokenFileTest, ReaderNamesTheField) {
  const TrajectoryDataset ds = MakeDataset(6, 30, 9);
  const std::string path = Path("data.h5");
  VTE_ASSERT_OK(WriteDataset(path, ds));
  {
    hdf5::QuietErrors();
    auto file = hdf5::OpenFile(path, /*writable=*/true);
    ASSERT_TRUE(file.ok()) << file.status();
    GetParam().edit(file->get(), ds);
    VTE_ASSERT_OK(file->Close());
  }
  auto r = ReadDataset(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument)
      << r.status();
  EXPECT_THAT(std::string(r.status().message()), StartsWith(path + ": "));
  for (const std::string& part : GetParam().expect) {
    EXPECT_THAT(r.status().message(), HasSubstr(part));
  }
}

INSTANTIATE_TEST_SUITE_P(AllFields, BrokenFileTest,
                         ::testing::ValuesIn(BreakCases()),
                         [](const ::testing::TestParamInfo<BreakCase>& info) {
                           return info.param.name;
                         });

// ---- Crash safety
// -------------------------------------------------------------

// Runs `body` in a child process and returns its exit code (or -signal).
int RunInChild(const std::function<int()>& body) {
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(body());
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

// Fails the write midway: the child may not grow any file beyond 64 KiB.
int WriteWithFileSizeLimit(const std::string& path, const TrajectoryDataset& ds,
                           const std::string& message_path) {
  ::signal(SIGXFSZ, SIG_IGN);
  const struct rlimit limit = {64 << 10, 64 << 10};
  ::setrlimit(RLIMIT_FSIZE, &limit);
  const absl::Status s = WriteDataset(path, ds);
  std::ofstream(message_path) << s.message();
  return s.ok() ? 1 : 0;
}

TEST_F(DatasetFileTest, FailedWriteKeepsThePreviousFileAndRemovesItsTemporary) {
  const std::string path = Path("data.h5");
  const TrajectoryDataset before = MakeDataset(3, 20, 1);
  VTE_ASSERT_OK(WriteDataset(path, before));
  ASSERT_LT(std::filesystem::file_size(path), 64u << 10);
  const TrajectoryDataset big = MakeDataset(100, 400, 2);  // ~ 1 MB
  const std::string msg_path = Path("message.txt");
  EXPECT_EQ(
      RunInChild([&] { return WriteWithFileSizeLimit(path, big, msg_path); }),
      0);
  const std::string message = *ReadFile(msg_path);
  EXPECT_THAT(message, HasSubstr("writing " + path));
  EXPECT_THAT(message, HasSubstr("File too large"));
  std::printf("failed write: %s\n", message.c_str());
  EXPECT_EQ(Files(), (std::vector<std::string>{"data.h5", "message.txt"}));
  auto back = ReadDataset(path);
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectSameDataset(before, *back);
}

TEST_F(DatasetFileTest, FailedWriteLeavesNoFileWhenThereWasNone) {
  const std::string path = Path("data.h5");
  const TrajectoryDataset big = MakeDataset(100, 400, 2);
  const std::string msg_path = Path("message.txt");
  EXPECT_EQ(
      RunInChild([&] { return WriteWithFileSizeLimit(path, big, msg_path); }),
      0);
  EXPECT_EQ(Files(), std::vector<std::string>{"message.txt"});
}

TEST_F(DatasetFileTest, InvalidDatasetIsNotWritten) {
  const std::string path = Path("data.h5");
  const TrajectoryDataset before = MakeDataset(3, 20, 1);
  VTE_ASSERT_OK(WriteDataset(path, before));
  TrajectoryDataset bad = MakeDataset(3, 20, 2);
  bad.observations[0] = kNaN;
  const absl::Status s = WriteDataset(path, bad);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(),
              HasSubstr("not writing " + path + ": observations[0][0] is NaN"));
  EXPECT_EQ(Files(), std::vector<std::string>{"data.h5"});
  auto back = ReadDataset(path);
  ASSERT_TRUE(back.ok());
  ExpectSameDataset(before, *back);
}

// Starts a writer of a large dataset in a child, SIGKILLs it once its
// temporary file exists, and returns whether the kill landed before the rename.
bool KillWriterMidway(const std::string& dir, const std::string& path,
                      const TrajectoryDataset& ds) {
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(WriteDataset(path, ds).ok() ? 0 : 1);
  const std::string tmp_prefix =
      std::filesystem::path(path).filename().string() + ".tmp.";
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(60);
  bool seen = false;
  while (!seen && std::chrono::steady_clock::now() < deadline) {
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      if (absl::StartsWith(entry.path().filename().string(), tmp_prefix))
        seen = true;
    }
    if (!seen) std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(30));  // mid-write
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  EXPECT_TRUE(seen) << "the writer's temporary file never appeared";
  return WIFSIGNALED(status);
}

TEST_F(DatasetFileTest, KilledWriterNeverLeavesAPartialFile) {
  const std::string path = Path("data.h5");
  const TrajectoryDataset before = MakeDataset(3, 20, 1);
  VTE_ASSERT_OK(WriteDataset(path, before));
  const TrajectoryDataset big = MakeDataset(400, 1000, 2, 17, 6);  // ~ 30 MB
  const bool killed = KillWriterMidway(dir_, path, big);
  EXPECT_TRUE(killed) << "the writer finished before the kill";
  auto back = ReadDataset(path);
  ASSERT_TRUE(back.ok()) << back.status();
  if (killed) ExpectSameDataset(before, *back);

  // With no previous file: nothing under the final name.
  const std::string fresh = Path("fresh.h5");
  if (KillWriterMidway(dir_, fresh, big)) {
    EXPECT_FALSE(FileExists(fresh));
  }
}

// ---- AppendToDataset
// ----------------------------------------------------------

TEST_F(DatasetFileTest, AppendToDatasetKeepsTheExistingEpisodes) {
  const std::string path = Path("data.h5");
  const TrajectoryDataset a = MakeDataset(4, 30, 1);
  const TrajectoryDataset b = MakeDataset(3, 30, 2);
  VTE_ASSERT_OK(AppendToDataset(path, a));  // creates the file
  {
    auto back = ReadDataset(path);
    ASSERT_TRUE(back.ok()) << back.status();
    ExpectSameDataset(a, *back);
  }
  VTE_ASSERT_OK(AppendToDataset(path, b));
  TrajectoryDataset expected = a;
  VTE_ASSERT_OK(expected.Merge(b));
  auto both = ReadDataset(path);
  ASSERT_TRUE(both.ok()) << both.status();
  ExpectSameDataset(expected, *both);
  EXPECT_EQ(both->episodes[4].start, a.num_steps());

  // A mismatched append fails and leaves the file as it was.
  TrajectoryDataset walker = MakeDataset(1, 5, 3);
  walker.attrs.env_id = "Walker2d-v4";
  const std::string bytes = *ReadFile(path);
  const absl::Status s = AppendToDataset(path, walker);
  EXPECT_THAT(s.message(), HasSubstr(path));
  EXPECT_THAT(s.message(), HasSubstr("env_id"));
  EXPECT_EQ(*ReadFile(path), bytes);

  // An unreadable file is not replaced.
  std::string damaged = bytes.substr(0, bytes.size() / 2);
  VTE_ASSERT_OK(WriteFileAtomically(path, damaged));
  const absl::Status t = AppendToDataset(path, b);
  EXPECT_EQ(t.code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(t.message(), HasSubstr("not appending to " + path));
  EXPECT_EQ(*ReadFile(path), damaged);
  EXPECT_EQ(Files(), std::vector<std::string>{"data.h5"});
}

// Measures one write and one read of a D4RL-sized dataset (900 episodes of
// 1000 steps, obs_dim 17); run with --gtest_also_run_disabled_tests.
TEST_F(DatasetFileTest, DISABLED_Timing900EpisodesOf1000Steps) {
  TrajectoryDataset ds;
  ds.attrs = TestAttributes(17, 6);
  {
    std::mt19937 rng(1);
    std::normal_distribution<float> normal(0.0f, 1.0f);
    const int len = 1000;
    Episode e(len, 17, 6, 0.0f);
    for (int i = 0; i < 900; ++i) {
      for (float& v : e.obs) v = normal(rng);
      e.next = e.obs;
      std::rotate(e.next.begin(), e.next.begin() + 17, e.next.end());
      for (float& v : e.act) v = std::tanh(normal(rng));
      for (float& v : e.rew) v = 3.0f + 0.1f * normal(rng);
      e.timeout.back() = 1;
      EpisodeInfo m = Meta(len, kUnset, i % 3);
      m.split = i % 10 == 0;
      m.seed = i;
      m.policy = "runs/sac/hopper/ckpt_1000000.pt";
      VTE_ASSERT_OK(e.AppendTo(ds, m));
    }
  }
  const std::string path = Path("big.h5");
  const absl::Time t0 = absl::Now();
  VTE_ASSERT_OK(WriteDataset(path, ds));
  const absl::Time t1 = absl::Now();
  auto back = ReadDataset(path);
  const absl::Time t2 = absl::Now();
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->num_steps(), 900000);
  std::printf(
      "900 x 1000 steps, obs_dim 17, act_dim 6: write %.2f s, read+validate "
      "%.2f s, file %.1f MB (raw %.1f MB)\n",
      absl::ToDoubleSeconds(t1 - t0), absl::ToDoubleSeconds(t2 - t1),
      std::filesystem::file_size(path) / 1e6,
      900000.0 * (17 * 2 + 6 + 1) * 4 / 1e6 + 900000.0 * 2 / 1e6);
}

}  // namespace
}  // namespace vte
