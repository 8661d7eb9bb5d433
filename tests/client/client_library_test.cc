// The library behind the vte-client commands (vte/client/): dataset
// selection and call planning, demonstrations, rollout series, dataset
// inference to CSV, search requests and benchmarks, against a real server
// process (vte-server-test over the serving tests' test bundles).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "tests/client/demo_dataset.h"
#include "tests/serving/end_to_end_fixture.h"
#include "vte/client/benchmark.h"
#include "vte/client/dataset_csv.h"
#include "vte/client/dataset_trajectories.h"
#include "vte/client/demonstration.h"
#include "vte/client/rollout_report.h"
#include "vte/client/rollout_series.h"
#include "vte/client/trajectory_search.h"
#include "vte/env/tasks.h"
#include "vte/util/csv_writer.h"

namespace vte::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using ::testing::StartsWith;
using Code = absl::StatusCode;

std::vector<std::string> FilesIn(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir))
    names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

class ClientLibraryTest : public EndToEndTest {
 protected:
  // MakeDemoDataset(env_id, episodes, max_steps) as <dir>/<name>.h5.
  std::string WriteDemo(const std::string& name, const std::string& env_id,
                        int episodes, int max_steps) {
    const std::string path = absl::StrCat(dir_, "/", name, ".h5");
    EXPECT_THAT(
        WriteDataset(path, MakeDemoDataset(env_id, episodes, max_steps)),
        IsOk());
    return path;
  }

  // A fresh empty folder <dir>/<name>.
  std::string OutDir(const std::string& name) {
    const std::string out = absl::StrCat(dir_, "/", name);
    fs::create_directories(out);
    return out;
  }
};

TEST(ClientDatasetTrajectoriesTest, SelectEpisodesBySplitAndShard) {
  const TrajectoryDataset ds = MakeDemoDataset("HalfCheetah-v4", 9, 30);
  EXPECT_THAT(client::SelectEpisodes(ds, "heldout", 0, 1),
              IsOkAndHolds(std::vector<int>{3, 7}));
  EXPECT_THAT(client::SelectEpisodes(ds, "train", 1, 2),
              IsOkAndHolds(std::vector<int>{1, 5}));
  EXPECT_THAT(client::SelectEpisodes(ds, "all", 2, 3),
              IsOkAndHolds(std::vector<int>{2, 5, 8}));
  EXPECT_THAT(client::SelectEpisodes(ds, "test", 0, 1).status(),
              StatusIs(Code::kInvalidArgument,
                       "--split: 'test', expected all, train or heldout"));
  EXPECT_THAT(client::SelectEpisodes(ds, "all", 2, 2).status(),
              StatusIs(Code::kInvalidArgument,
                       "--shard_index 2 / --shard_count 2: need 0 <= index < "
                       "count"));
  EXPECT_THAT(client::SelectEpisodes(ds, "all", 0, 0).status(),
              StatusIs(Code::kInvalidArgument, "--shard_count 0"));
}

TEST(ClientDatasetTrajectoriesTest, PlanCallsKeepsWithinTheBatchAndTheLimits) {
  // lengths 30, 27, 24, 21, 18, 15 (HalfCheetah never terminates)
  const TrajectoryDataset ds = MakeDemoDataset("HalfCheetah-v4", 6, 30);
  const std::vector<int> all = {0, 1, 2, 3, 4, 5};
  v1::ServingLimits none;
  EXPECT_THAT(client::PlanCalls(ds, all, 4, none),
              ElementsAre(ElementsAre(0, 1, 2, 3), ElementsAre(4, 5)));
  EXPECT_EQ(client::PlanCalls(ds, all, 0, none).size(), 6u);
  v1::ServingLimits limits;
  limits.set_max_trajectories_per_call(2);
  EXPECT_THAT(
      client::PlanCalls(ds, all, 64, limits),
      ElementsAre(ElementsAre(0, 1), ElementsAre(2, 3), ElementsAre(4, 5)));
  // 50 steps per call: 30 | 27 | 24 21 | 18 15; one episode over the limit
  // still gets its own call
  limits.Clear();
  limits.set_max_total_steps_per_call(50);
  EXPECT_THAT(client::PlanCalls(ds, all, 64, limits),
              ElementsAre(ElementsAre(0), ElementsAre(1), ElementsAre(2, 3),
                          ElementsAre(4, 5)));
  limits.set_max_total_steps_per_call(20);
  EXPECT_EQ(client::PlanCalls(ds, all, 64, limits).size(), 6u);

  v1::Trajectory t;
  client::FillTrajectory(ds, 2, &t);
  EXPECT_EQ(t.steps(), 24);
  EXPECT_EQ(t.observations_size(), 24 * ds.attrs.obs_dim);
  EXPECT_EQ(t.actions_size(), 24 * ds.attrs.act_dim);
  EXPECT_EQ(t.actions(0), ds.EpisodeActions(2)[0]);
}

TEST(ClientTrajectorySearchTest, RequestsFromAnEpisodeOrAnEmbedding) {
  const client::SearchQuery query{"hopper", 2, 5};
  auto by_embedding = client::SearchByEmbedding(query, "0.5,-1,2e-1");
  ASSERT_THAT(by_embedding, IsOk());
  EXPECT_EQ(by_embedding->model_spec().name(), "hopper");
  EXPECT_EQ(by_embedding->model_spec().version(), 2);
  EXPECT_EQ(by_embedding->k(), 5);
  EXPECT_EQ(by_embedding->embeddings().count(), 1);
  EXPECT_THAT(by_embedding->embeddings().values(),
              ElementsAre(0.5f, -1.0f, 0.2f));
  EXPECT_THAT(
      client::SearchByEmbedding(query, "0.1,x").status(),
      StatusIs(Code::kInvalidArgument, "--embedding: 'x' is not a number"));
  EXPECT_THAT(client::SearchByEmbedding(query, "1,,2").status(),
              StatusIs(Code::kInvalidArgument, "--embedding: '' is not"));

  const TrajectoryDataset ds = MakeDemoDataset("Hopper-v4", 2, 10);
  const v1::SearchRequest by_trajectory =
      client::SearchByTrajectory(query, ds, 1);
  ASSERT_EQ(by_trajectory.trajectories().trajectories_size(), 1);
  EXPECT_EQ(by_trajectory.trajectories().trajectories(0).steps(),
            ds.episodes[1].length);
  EXPECT_EQ(by_trajectory.k(), 5);

  v1::SearchResponse answer;
  answer.mutable_model_spec()->set_version(2);
  answer.set_index_kind("exact");
  answer.set_index_size(40);
  EXPECT_EQ(client::FormatSearchResults("hopper", answer),
            "model hopper version 2, exact index of 40 trajectories\n"
            "rank  trajectory   distance  level        return  split\n");
  v1::Neighbor* n = answer.add_results()->add_neighbors();
  n->set_trajectory_id(7);
  n->set_distance(0.25f);
  n->set_episode_return(12.5f);
  n->set_split(1);
  EXPECT_THAT(client::FormatSearchResults("hopper", answer),
              HasSubstr("\n   1           7     0.2500  -              12.5  "
                        "held-out\n"));
}

TEST_F(ClientLibraryTest, ReadDemonstrationChecksTheFileAndTheEpisode) {
  const std::string path = WriteDemo("demo", "HalfCheetah-v4", 3, 30);
  EXPECT_THAT(client::ReadDemonstration(dir_ + "/missing.h5", 0).status(),
              StatusIs(Code::kNotFound, "missing.h5"));
  EXPECT_THAT(client::ReadDemonstration(path, 3).status(),
              StatusIs(Code::kInvalidArgument,
                       absl::StrCat("--demo: ", path,
                                    " has 3 episodes, no episode 3")));
  auto demo = client::ReadDemonstration(path, 1);
  ASSERT_THAT(demo, IsOk());
  EXPECT_EQ(demo->path, path);
  EXPECT_EQ(demo->episode, 1);
  EXPECT_EQ(demo->info().length, 27);
  EXPECT_EQ(demo->level_name(), "medium");
  demo->dataset.episodes[1].level = -1;
  EXPECT_EQ(demo->level_name(), "unknown");
}

TEST_F(ClientLibraryTest, EmbedDemonstrationPinsTheVersionAndChecksDims) {
  WriteRepository({SpecFor("hopper", 2), SpecFor("walker2d", 1)});
  StartServer();
  auto demo =
      client::ReadDemonstration(WriteDemo("demo", "Hopper-v4", 2, 30), 1);
  ASSERT_THAT(demo, IsOk());

  auto embedded = client::EmbedDemonstration(*client_, "hopper", *demo);
  ASSERT_THAT(embedded, IsOk());
  EXPECT_EQ(embedded->model, "hopper");
  EXPECT_EQ(embedded->version, 2);
  EXPECT_EQ(embedded->metadata.env_id(), "Hopper-v4");
  std::unique_ptr<Bundle> local = InProcess("hopper", 2);
  ASSERT_NE(local, nullptr);
  const TrajectoryDataset& ds = demo->dataset;
  TrajectoryInput t{ds.EpisodeObservations(1), ds.EpisodeActions(1),
                    ds.episodes[1].length, ds.EpisodeRewards(1)};
  std::vector<float> mu, logvar;
  ASSERT_THAT(local->Embed({&t, 1}, &mu, &logvar), IsOk());
  EXPECT_THAT(embedded->embedding, FloatsNear(mu));
  EXPECT_THAT(client::FormatDemonstration("d.h5:1", *demo, *embedded),
              StartsWith("demo d.h5:1: level medium, return "));

  EXPECT_THAT(client::EmbedDemonstration(*client_, "walker2d", *demo).status(),
              StatusIs(Code::kInvalidArgument,
                       absl::StrCat("model walker2d takes obs_dim 17 / act_dim "
                                    "6, ",
                                    demo->path, " has 11 / 3")));
  EXPECT_THAT(client::EmbedDemonstration(*client_, "ant", *demo).status(),
              StatusIs(Code::kNotFound, "'ant' is not served"));
}

TEST_F(ClientLibraryTest, RunRolloutSeriesRunsConsecutiveSeedsAndRecords) {
  WriteRepository({SpecFor("hopper", 1)});
  StartServer();
  auto demo =
      client::ReadDemonstration(WriteDemo("demo", "Hopper-v4", 2, 30), 0);
  ASSERT_THAT(demo, IsOk());
  auto embedded = client::EmbedDemonstration(*client_, "hopper", *demo);
  ASSERT_THAT(embedded, IsOk());
  auto env = MakeEnv("Hopper-v4");
  ASSERT_THAT(env, IsOk());

  client::RolloutSeriesOptions options;
  options.episodes = 3;
  options.first_seed = 5;
  options.max_steps = 15;
  options.record = true;
  options.creator = "test creator";
  options.demo_label = "demo.h5:0";
  std::vector<int> indices;
  std::vector<uint64_t> seeds;
  std::vector<double> returns;
  auto series =
      client::RunRolloutSeries(*client_, **env, *demo, *embedded, options,
                               [&](int i, const client::RolloutEpisode& ep) {
                                 indices.push_back(i);
                                 seeds.push_back(ep.seed);
                                 returns.push_back(ep.ret);
                               });
  ASSERT_THAT(series, IsOk());
  EXPECT_THAT(indices, ElementsAre(0, 1, 2));
  EXPECT_THAT(seeds, ElementsAre(5u, 6u, 7u));
  EXPECT_EQ(series->episodes, 3);
  EXPECT_EQ(series->demo_return, demo->info().ret);
  const double sum = returns[0] + returns[1] + returns[2];
  EXPECT_NEAR(series->mean_return(), sum / 3, 1e-9);
  double rel = 0.0;
  for (double r : returns) {
    rel += std::abs(r - demo->info().ret) / std::abs(demo->info().ret);
  }
  EXPECT_NEAR(series->relative_error_percent(), 100.0 * rel / 3, 1e-9);
  EXPECT_GE(series->std_return(), 0.0);
  EXPECT_THAT(client::FormatRolloutSummary(*series),
              HasSubstr(" over 3 episodes; demo return "));

  const TrajectoryDataset& rollouts = series->rollouts;
  ASSERT_EQ(rollouts.num_episodes(), 3);
  EXPECT_THAT(rollouts.Validate(), IsOk());
  EXPECT_EQ(rollouts.attrs.env_id, "Hopper-v4");
  EXPECT_EQ(rollouts.attrs.creator, "test creator");
  EXPECT_EQ(rollouts.attrs.created, "");
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(rollouts.episodes[i].seed, 5 + i);
    EXPECT_EQ(rollouts.episodes[i].level, -1);
    EXPECT_LE(rollouts.episodes[i].length, 15);
    EXPECT_EQ(rollouts.episodes[i].policy,
              "vte-server hopper v1 demo=demo.h5:0");
    EXPECT_NEAR(rollouts.episodes[i].ret, returns[i], 1e-6);
  }

  // the deterministic policy replays; without `record` nothing is kept
  options.record = false;
  auto again = client::RunRolloutSeries(*client_, **env, *demo, *embedded,
                                        options, nullptr);
  ASSERT_THAT(again, IsOk());
  EXPECT_EQ(again->sum_return, series->sum_return);
  EXPECT_EQ(again->rollouts.num_episodes(), 0);

  // no episodes: a NaN mean, as vte-client always printed it
  options.episodes = 0;
  auto none = client::RunRolloutSeries(*client_, **env, *demo, *embedded,
                                       options, nullptr);
  ASSERT_THAT(none, IsOk());
  EXPECT_TRUE(std::isnan(none->mean_return()));
  EXPECT_EQ(none->std_return(), 0.0);

  // a version the server does not have: the first Act fails
  client::DemonstrationEmbedding gone = *embedded;
  gone.version = 9;
  options.episodes = 2;
  int called = 0;
  EXPECT_THAT(client::RunRolloutSeries(
                  *client_, **env, *demo, gone, options,
                  [&](int, const client::RolloutEpisode&) { ++called; })
                  .status(),
              StatusIs(Code::kNotFound, "no available version 9"));
  EXPECT_EQ(called, 0);
}

TEST_F(ClientLibraryTest, WriteDatasetCsvWritesEveryEpisodeWithOneVersion) {
  WriteRepository({SpecFor("hopper", 3)});
  StartServer();
  auto ds = ReadDataset(WriteDemo("data", "Hopper-v4", 7, 30));
  ASSERT_THAT(ds, IsOk());
  std::unique_ptr<Bundle> local = InProcess("hopper", 3);
  ASSERT_NE(local, nullptr);
  std::vector<TrajectoryInput> views;
  for (int e = 0; e < ds->num_episodes(); ++e) {
    views.push_back({ds->EpisodeObservations(e), ds->EpisodeActions(e),
                     ds->episodes[e].length, ds->EpisodeRewards(e)});
  }
  std::vector<float> mu, logvar, probs, predicted;
  ASSERT_THAT(local->Embed(views, &mu, &logvar), IsOk());
  ASSERT_THAT(local->Classify(mu, &probs), IsOk());
  ASSERT_THAT(local->PredictReturn(mu, &predicted), IsOk());

  const std::string out = OutDir("out");
  const std::vector<int> episodes = {0, 2, 3, 4, 5, 6};
  for (const auto output : {client::EpisodeOutput::kEmbedding,
                            client::EpisodeOutput::kClassification,
                            client::EpisodeOutput::kReturn}) {
    const int kind = static_cast<int>(output);
    SCOPED_TRACE(kind);
    const std::string path = absl::StrCat(out, "/", kind, ".csv");
    client::DatasetCsvOptions options;
    options.model = "hopper";
    options.output = output;
    options.batch = 4;
    std::vector<int64_t> progress;
    auto summary = client::WriteDatasetCsv(
        *client_, *ds, episodes, options, path,
        [&](int64_t done) { progress.push_back(done); });
    ASSERT_THAT(summary, IsOk());
    EXPECT_EQ(summary->episodes, 6);
    EXPECT_EQ(summary->calls, 2);
    EXPECT_THAT(progress, ElementsAre(4, 6));

    auto table = CsvWriter::Read(path);
    ASSERT_THAT(table, IsOk());
    const std::vector<std::string> head = {"episode", "level", "return",
                                           "length"};
    EXPECT_TRUE(std::equal(head.begin(), head.end(), table->columns.begin()));
    EXPECT_EQ(table->columns.back(), "model_version");
    ASSERT_EQ(table->rows.size(), episodes.size());
    for (size_t r = 0; r < episodes.size(); ++r) {
      const std::vector<double>& row = table->rows[r];
      const int e = episodes[r];
      ASSERT_EQ(row.size(), table->columns.size());
      EXPECT_EQ(row[0], e);
      EXPECT_EQ(row[1], ds->episodes[e].level);
      EXPECT_NEAR(row[2], ds->episodes[e].ret, 1e-6);
      EXPECT_EQ(row[3], ds->episodes[e].length);
      EXPECT_EQ(row.back(), 3);
      std::vector<float> got(row.begin() + 4, row.end() - 1), expected;
      if (output == client::EpisodeOutput::kEmbedding) {
        EXPECT_EQ(table->columns[4], "mean_0");
        EXPECT_EQ(table->columns[8], "log_variance_0");
        expected.assign(mu.begin() + 4 * e, mu.begin() + 4 * e + 4);
        expected.insert(expected.end(), logvar.begin() + 4 * e,
                        logvar.begin() + 4 * e + 4);
      } else if (output == client::EpisodeOutput::kClassification) {
        EXPECT_EQ(table->columns[4], "predicted_level");
        EXPECT_EQ(table->columns[5], "p_low");
        expected.assign(probs.begin() + 3 * e, probs.begin() + 3 * e + 3);
        const float best = static_cast<float>(
            std::max_element(expected.begin(), expected.end()) -
            expected.begin());
        expected.insert(expected.begin(), best);
      } else {
        EXPECT_EQ(table->columns[4], "predicted_return");
        expected = {predicted[e]};
      }
      EXPECT_THAT(got, FloatsNear(expected));
    }
  }
  // written in place: no temporary file stays
  EXPECT_THAT(FilesIn(out), ElementsAre("0.csv", "1.csv", "2.csv"));
}

TEST_F(ClientLibraryTest, WriteDatasetCsvLeavesNoFileWhenItFails) {
  WriteRepository({SpecFor("halfcheetah", 1)});
  StartServer(
      "poll_interval_seconds: 0\n"
      "limits { max_steps_per_trajectory: 28 }\n");
  // lengths 30, 27, 24: episode 0 is over the server's limit
  auto ds = ReadDataset(WriteDemo("data", "HalfCheetah-v4", 3, 30));
  ASSERT_THAT(ds, IsOk());
  const std::string out = OutDir("out");
  const std::string path = out + "/outputs.csv";
  client::DatasetCsvOptions options;
  options.model = "halfcheetah";
  options.batch = 1;
  std::vector<int64_t> progress;
  EXPECT_THAT(
      client::WriteDatasetCsv(*client_, *ds, {1, 2, 0}, options, path,
                              [&](int64_t done) { progress.push_back(done); })
          .status(),
      StatusIs(Code::kResourceExhausted, "max_steps_per_trajectory"));
  EXPECT_THAT(progress, ElementsAre(1, 2));
  EXPECT_THAT(FilesIn(out), IsEmpty());

  options.model = "ant";
  EXPECT_THAT(
      client::WriteDatasetCsv(*client_, *ds, {1}, options, path, nullptr)
          .status(),
      StatusIs(Code::kNotFound, "'ant' is not served"));
  EXPECT_THAT(FilesIn(out), IsEmpty());

  options.model = "halfcheetah";
  EXPECT_THAT(client::WriteDatasetCsv(*client_, *ds, {1}, options,
                                      out + "/missing/outputs.csv", nullptr)
                  .status(),
              StatusIs(Code::kUnavailable, "cannot open"));
  EXPECT_THAT(FilesIn(out), IsEmpty());
}

TEST_F(ClientLibraryTest, RunBenchmarkLoadsTheServerAndAppendsCsvRows) {
  TestBundleSpec no_policy = SpecFor("walker2d", 1);
  no_policy.with_policy = false;
  WriteRepository({SpecFor("hopper", 1), no_policy});
  StartServer();
  client::BenchmarkOptions act;
  act.model = "hopper";
  act.load.concurrency = 2;
  act.load.duration = absl::Milliseconds(300);
  act.load.warmup = absl::ZeroDuration();
  auto act_report = client::RunBenchmark(*client_, act);
  ASSERT_THAT(act_report, IsOk());
  EXPECT_GT(act_report->calls, 0);
  EXPECT_EQ(act_report->errors, 0) << act_report->first_error;
  EXPECT_THAT(client::FormatBenchmark(act, *act_report),
              StartsWith("act hopper concurrency 2 states 1: calls "));

  client::BenchmarkOptions embed = act;
  embed.rpc = client::BenchmarkRpc::kEmbed;
  embed.steps = 20;
  embed.trajectories = 2;
  auto embed_report = client::RunBenchmark(*client_, embed);
  ASSERT_THAT(embed_report, IsOk());
  EXPECT_GT(embed_report->calls, 0);
  EXPECT_EQ(embed_report->errors, 0) << embed_report->first_error;
  EXPECT_THAT(client::FormatBenchmark(embed, *embed_report),
              StartsWith("embed hopper concurrency 2 trajectories 2 x steps "
                         "20: calls "));

  // calls that fail are counted, not returned
  client::BenchmarkOptions refused = act;
  refused.model = "walker2d";
  auto refused_report = client::RunBenchmark(*client_, refused);
  ASSERT_THAT(refused_report, IsOk());
  EXPECT_GT(refused_report->errors, 0);
  EXPECT_EQ(refused_report->errors, refused_report->calls);
  EXPECT_EQ(refused_report->errors_by_code.count("FAILED_PRECONDITION"), 1u);

  refused.model = "ant";
  EXPECT_THAT(client::RunBenchmark(*client_, refused).status(),
              StatusIs(Code::kNotFound, "'ant' is not served"));

  const std::string csv = dir_ + "/bench.csv";
  EXPECT_THAT(client::AppendBenchmarkCsv(csv, act, *act_report), IsOk());
  EXPECT_THAT(client::AppendBenchmarkCsv(csv, embed, *embed_report), IsOk());
  auto text = ReadFile(csv);
  ASSERT_THAT(text, IsOk());
  std::vector<std::string> lines =
      absl::StrSplit(*text, '\n', absl::SkipEmpty());
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0],
            "rpc,concurrency,rows,calls_per_second,p50_ms,p90_ms,p99_ms,"
            "p999_ms,errors");
  EXPECT_THAT(lines[1], StartsWith("act,2,1,"));
  EXPECT_THAT(lines[2], StartsWith("embed,2,20,"));
  EXPECT_THAT(
      client::AppendBenchmarkCsv(dir_ + "/missing/bench.csv", act, *act_report),
      StatusIs(Code::kUnavailable, "missing/bench.csv"));
}

}  // namespace
}  // namespace vte::testing
