// vte-client as a process against vte-server: MuJoCo rollouts in all three
// environments, dataset embedding / classification / return prediction
// with shards, models, health and bench.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "absl/strings/str_split.h"
#include "tests/client/demo_dataset.h"
#include "tests/serving/end_to_end_fixture.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/util/csv_writer.h"

namespace vte::testing {
namespace {

using ::testing::HasSubstr;

class ClientEndToEndTest : public EndToEndTest {
 protected:
  // MakeDemoDataset(env_id, episodes, max_steps), written to
  // <dir>/<name>.h5.
  std::string WriteDemoDataset(const std::string& name,
                               const std::string& env_id, int episodes,
                               int max_steps) {
    const std::string path = absl::StrCat(dir_, "/", name, ".h5");
    EXPECT_THAT(
        WriteDataset(path, MakeDemoDataset(env_id, episodes, max_steps)),
        IsOk());
    return path;
  }
};

TEST_F(ClientEndToEndTest, RolloutAgainstTheServerWorksInAllThreeEnvironments) {
  WriteRepository({SpecFor("hopper", 1), SpecFor("walker2d", 2),
                   SpecFor("halfcheetah", 1)});
  StartServer();
  for (const auto& [model, env_id, version] :
       {std::make_tuple("hopper", "Hopper-v4", 1),
        std::make_tuple("walker2d", "Walker2d-v4", 2),
        std::make_tuple("halfcheetah", "HalfCheetah-v4", 1)}) {
    SCOPED_TRACE(model);
    const std::string demo =
        WriteDemoDataset(std::string("demo_") + model, env_id, 2, 40);
    const std::string out = absl::StrCat(dir_, "/rollouts_", model, ".h5");
    CommandResult r =
        RunCommand({ClientBinary(), "rollout", "--server", server_->address(),
                    "--model", model, "--demo", demo + ":1", "--episodes", "2",
                    "--max_steps", "60", "--seed", "5", "--out", out});
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    EXPECT_THAT(r.out, HasSubstr("demo " + demo + ":1: level medium"));
    EXPECT_THAT(r.out,
                HasSubstr(absl::StrCat("model ", model, " version ", version)));
    EXPECT_THAT(r.out, HasSubstr("episode 1/2 seed 5: return"));
    EXPECT_THAT(r.out, HasSubstr("episode 2/2 seed 6: return"));
    EXPECT_THAT(r.out, HasSubstr("relative error"));

    // the rollouts are a valid dataset, and every action is what the
    // model's policy answers for that state and the demo's embedding
    auto demo_ds = ReadDataset(demo);
    auto rollouts = ReadDataset(out);
    ASSERT_THAT(demo_ds, IsOk());
    ASSERT_THAT(rollouts, IsOk());
    ASSERT_EQ(rollouts->num_episodes(), 2);
    EXPECT_EQ(rollouts->attrs.env_id, env_id);
    EXPECT_EQ(rollouts->episodes[0].seed, 5);
    std::unique_ptr<Bundle> local = InProcess(model, version);
    ASSERT_NE(local, nullptr);
    TrajectoryInput t{demo_ds->EpisodeObservations(1),
                      demo_ds->EpisodeActions(1), demo_ds->episodes[1].length,
                      demo_ds->EpisodeRewards(1)};
    std::vector<float> mu, logvar, expected;
    ASSERT_THAT(local->Embed({&t, 1}, &mu, &logvar), IsOk());
    const int obs_dim = rollouts->attrs.obs_dim;
    for (int e = 0; e < 2; ++e) {
      auto obs = rollouts->EpisodeObservations(e);
      auto act = rollouts->EpisodeActions(e);
      const int64_t steps = rollouts->episodes[e].length;
      EXPECT_GT(steps, 0);
      EXPECT_LE(steps, 60);
      std::vector<float> embeddings;
      for (int64_t s = 0; s < steps; ++s)
        embeddings.insert(embeddings.end(), mu.begin(), mu.end());
      ASSERT_THAT(local->Act(obs, embeddings, true, 0, &expected), IsOk());
      EXPECT_THAT(std::vector<float>(act.begin(), act.end()),
                  FloatsNear(expected));
      EXPECT_EQ(obs.size(), static_cast<size_t>(steps * obs_dim));
    }
  }
}

TEST_F(ClientEndToEndTest,
       DatasetCommandsWriteCsvInShardsMatchingInProcessInference) {
  WriteRepository({SpecFor("hopper", 4)});
  StartServer();
  const std::string data = WriteDemoDataset("data", "Hopper-v4", 9, 30);
  auto ds = ReadDataset(data);
  ASSERT_THAT(ds, IsOk());
  std::unique_ptr<Bundle> local = InProcess("hopper", 4);
  ASSERT_NE(local, nullptr);
  std::vector<TrajectoryInput> views;
  for (int e = 0; e < ds->num_episodes(); ++e) {
    views.push_back({ds->EpisodeObservations(e), ds->EpisodeActions(e),
                     ds->episodes[e].length, ds->EpisodeRewards(e)});
  }
  std::vector<float> mu, logvar, probs, returns;
  ASSERT_THAT(local->Embed(views, &mu, &logvar), IsOk());
  ASSERT_THAT(local->Classify(mu, &probs), IsOk());
  ASSERT_THAT(local->PredictReturn(mu, &returns), IsOk());

  for (const std::string command : {"embed", "classify", "predict-return"}) {
    SCOPED_TRACE(command);
    std::vector<int> seen;
    for (int shard = 0; shard < 2; ++shard) {
      const std::string out =
          absl::StrCat(dir_, "/", command, "_", shard, ".csv");
      CommandResult r = RunCommand(
          {ClientBinary(), command, "--server", server_->address(), "--model",
           "hopper", "--dataset", data, "--out", out, "--batch", "2",
           "--shard_index", absl::StrCat(shard), "--shard_count", "2"});
      ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
      auto table = CsvWriter::Read(out);
      ASSERT_THAT(table, IsOk());
      const int first =
          table->Column(command == "embed"      ? "mean_0"
                        : command == "classify" ? "p_low"
                                                : "predicted_return");
      ASSERT_GE(first, 0);
      EXPECT_EQ(table->Column("model_version"),
                static_cast<int>(table->columns.size()) - 1);
      for (const auto& row : table->rows) {
        const int e = static_cast<int>(row[0]);
        seen.push_back(e);
        EXPECT_EQ(e % 2, shard);
        EXPECT_EQ(row[1], ds->episodes[e].level);
        EXPECT_NEAR(row[2], ds->episodes[e].ret, 1e-3);
        EXPECT_EQ(row.back(), 4);
        std::vector<float> expected;
        if (command == "embed") {
          expected.assign(mu.begin() + 4 * e, mu.begin() + 4 * e + 4);
          expected.insert(expected.end(), logvar.begin() + 4 * e,
                          logvar.begin() + 4 * e + 4);
        } else if (command == "classify") {
          expected.assign(probs.begin() + 3 * e, probs.begin() + 3 * e + 3);
          const int best = static_cast<int>(
              std::max_element(expected.begin(), expected.end()) -
              expected.begin());
          EXPECT_EQ(row[first - 1], best);
        } else {
          expected = {returns[e]};
        }
        std::vector<float> got(row.begin() + first,
                               row.begin() + first + expected.size());
        EXPECT_THAT(got, FloatsNear(expected));
      }
    }
    std::sort(seen.begin(), seen.end());
    EXPECT_THAT(seen, ::testing::ElementsAre(0, 1, 2, 3, 4, 5, 6, 7, 8));
  }

  // --split heldout: episodes 3 and 7
  const std::string heldout = dir_ + "/heldout.csv";
  CommandResult r =
      RunCommand({ClientBinary(), "predict-return", "--server",
                  server_->address(), "--model", "hopper", "--dataset", data,
                  "--out", heldout, "--split", "heldout"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto table = CsvWriter::Read(heldout);
  ASSERT_THAT(table, IsOk());
  ASSERT_EQ(table->rows.size(), 2u);
  EXPECT_EQ(table->rows[0][0], 3);
  EXPECT_EQ(table->rows[1][0], 7);
}

TEST_F(ClientEndToEndTest, ModelsHealthAndBenchCommands) {
  WriteRepository({SpecFor("hopper", 1), SpecFor("halfcheetah", 1)});
  StartServer();
  CommandResult models =
      RunCommand({ClientBinary(), "models", "--server", server_->address()});
  ASSERT_EQ(models.exit_code, 0) << models.err;
  EXPECT_THAT(models.out, HasSubstr("hopper (Hopper-v4): latest version 1"));
  EXPECT_THAT(models.out,
              HasSubstr("halfcheetah (HalfCheetah-v4): latest version 1"));
  EXPECT_THAT(models.out, HasSubstr("obs_dim 17  act_dim 6  embedding_dim 4"));
  EXPECT_THAT(models.out, HasSubstr("version 1: AVAILABLE"));

  CommandResult health =
      RunCommand({ClientBinary(), "health", "--server", server_->address(),
                  "--service", "vte.v1.VteService"});
  EXPECT_EQ(health.exit_code, 0) << health.err;
  EXPECT_THAT(health.out, HasSubstr("SERVING"));
  // dns:/// targets with round-robin balancing
  CommandResult dns =
      RunCommand({ClientBinary(), "health", "--server",
                  absl::StrCat("dns:///localhost:", server_->grpc_port())});
  EXPECT_EQ(dns.exit_code, 0) << dns.err;

  const std::string csv = dir_ + "/bench.csv";
  for (const std::string rpc : {"act", "embed"}) {
    CommandResult bench = RunCommand(
        {ClientBinary(), "bench", "--server", server_->address(), "--model",
         "hopper", "--rpc", rpc, "--concurrency", "4", "--duration", "1",
         "--warmup", "0.2", "--steps", "100", "--csv", csv});
    ASSERT_EQ(bench.exit_code, 0) << bench.out << bench.err;
    EXPECT_THAT(bench.out, HasSubstr("calls/s"));
    EXPECT_THAT(bench.out, HasSubstr("p99.9"));
    EXPECT_THAT(bench.out, HasSubstr("errors 0"));
  }
  auto text = ReadFile(csv);
  ASSERT_THAT(text, IsOk());
  std::vector<std::string> lines =
      absl::StrSplit(*text, '\n', absl::SkipEmpty());
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_THAT(lines[1], ::testing::StartsWith("act,4,1,"));
  EXPECT_THAT(lines[2], ::testing::StartsWith("embed,4,100,"));

  // a server that is not there: health fails, exit 1
  CommandResult down = RunCommand(
      {ClientBinary(), "health", "--server", "127.0.0.1:1", "--timeout", "1"});
  EXPECT_EQ(down.exit_code, 1);
}

}  // namespace
}  // namespace vte::testing
