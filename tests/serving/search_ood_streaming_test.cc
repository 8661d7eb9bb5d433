// Search, the out-of-distribution score and StreamEmbed end to end: a tiny
// bundle trained by the real vte-trainer pipeline (seconds), indexed with
// `vte-trainer index` and calibrated with `vte-trainer ood-eval
// --calibrate`, served by the real vte-server on a loopback port, called
// through the C++ client and the vte-client binary.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "tests/test_util/server_process.h"
#include "tests/test_util/status_matchers.h"
#include "tests/test_util/wait_until.h"
#include "tests/trainer/tiny_pipeline.h"
#include "vte/client/embed_stream.h"
#include "vte/client/vte_client.h"
#include "vte/env/tasks.h"
#include "vte/util/file_util.h"
#include "vte/util/random.h"

namespace vte::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr int kMaxStreams = 2;
constexpr double kIdleSeconds = 1.0;
constexpr int kMaxSearchK = 20;

CommandResult Trainer(const std::vector<std::string>& args) {
  std::vector<std::string> argv = {VTE_TRAINER_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  return RunCommand(argv, absl::Seconds(600));
}

// A Hopper-v4 episode of uniformly random actions: nothing like the
// synthetic training data.
v1::Trajectory RandomPolicyEpisode(uint64_t seed, int max_steps) {
  auto env = MakeEnv("Hopper-v4");
  EXPECT_TRUE(env.ok());
  Rng rng(seed);
  (*env)->Reset(seed);
  v1::Trajectory t;
  std::vector<double> a(kAct);
  for (int s = 0; s < max_steps; ++s) {
    for (double x : (*env)->observation())
      t.add_observations(static_cast<float>(x));
    for (double& x : a) {
      x = rng.Uniform(-1.0, 1.0);
      t.add_actions(static_cast<float>(x));
    }
    t.set_steps(t.steps() + 1);
    auto r = (*env)->Step(a);
    EXPECT_TRUE(r.ok());
    if (r->terminated || r->truncated) break;
  }
  return t;
}

class SearchOodStreamingTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ =
        (fs::temp_directory_path() / absl::StrCat("vte_search_ood_", getpid()))
            .string();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    dataset_ = dir_ + "/levels.h5";
    ASSERT_TRUE(WriteDataset(dataset_, TinyLevelsDataset()).ok());
    ASSERT_TRUE(
        WriteFileAtomically(dir_ + "/pipeline.pbtxt", TinyPipelineConfig())
            .ok());
    const std::string models = dir_ + "/models";
    CommandResult r = Trainer({"pipeline", "--env", "hopper", "--config",
                               dir_ + "/pipeline.pbtxt", "--dataset", dataset_,
                               "--runs", dir_ + "/runs", "--models", models});
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    // the same bundle without index or calibration, as "plain"
    fs::create_directories(models + "/plain");
    fs::copy(models + "/hopper/1", models + "/plain/1",
             fs::copy_options::recursive);
    auto manifest = ReadFile(models + "/plain/1/manifest.pbtxt");
    ASSERT_TRUE(manifest.ok());
    const size_t name = manifest->find("name: \"hopper\"");
    ASSERT_NE(name, std::string::npos);
    manifest->replace(name, 14, "name: \"plain\"");
    ASSERT_TRUE(
        WriteFileAtomically(models + "/plain/1/manifest.pbtxt", *manifest)
            .ok());
    r = Trainer(
        {"index", "--bundle", models + "/hopper/1", "--dataset", dataset_});
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    // index publishes hopper/2, the calibration of hopper/2 hopper/3
    r = Trainer({"ood-eval", "--bundle", models + "/hopper/2", "--dataset",
                 dataset_, "--out", dir_ + "/ood", "--episodes", "6",
                 "--calibrate"});
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    ood_output_ = r.out;
    ASSERT_TRUE(WriteFileAtomically(models + "/models.pbtxt",
                                    "models { name: \"hopper\" }\n"
                                    "models { name: \"plain\" }\n")
                    .ok());
    auto server = ServerProcess::StartProgram(
        VTE_SERVER_BINARY, dir_,
        absl::StrCat("model_repository: \"", models,
                     "\"\n"
                     "poll_interval_seconds: 0\n"
                     "worker_threads: 1\n"
                     "limits { max_search_k: ",
                     kMaxSearchK,
                     " max_steps_per_trajectory: 200 }\n"
                     "streaming { max_streams: ",
                     kMaxStreams, " idle_timeout_seconds: ", kIdleSeconds,
                     " }\n"));
    ASSERT_THAT(server, IsOk());
    server_ = server->release();
    client_ = new client::VteClient(client::MakeChannel(server_->address()),
                                    absl::Seconds(30));
    auto ds = ReadDataset(dataset_);
    ASSERT_TRUE(ds.ok());
    ds_ = new TrajectoryDataset(*std::move(ds));
  }
  static void TearDownTestSuite() {
    delete client_;
    delete server_;
    delete ds_;
    fs::remove_all(dir_);
  }

  void SetUp() override {
    ASSERT_NE(server_, nullptr) << "the suite's set-up failed";
  }

  static v1::Trajectory Episode(int e) {
    v1::Trajectory t;
    t.set_steps(ds_->episodes[e].length);
    auto o = ds_->EpisodeObservations(e);
    auto a = ds_->EpisodeActions(e);
    t.mutable_observations()->Add(o.begin(), o.end());
    t.mutable_actions()->Add(a.begin(), a.end());
    return t;
  }
  static v1::EmbedResponse Embed(const std::vector<v1::Trajectory>& ts,
                                 bool with_ood = false) {
    v1::EmbedRequest r;
    r.mutable_model_spec()->set_name("hopper");
    r.set_with_ood_score(with_ood);
    for (const auto& t : ts) *r.add_trajectories() = t;
    auto answer = client_->Embed(r);
    EXPECT_THAT(answer, IsOk());
    return answer.ok() ? *answer : v1::EmbedResponse();
  }
  // The value of `metric` (a full sample name with labels) on /metrics.
  static double Metric(const std::string& metric) {
    auto body = HttpGet(server_->metrics_port(), "/metrics");
    if (!body.ok()) return -1;
    const size_t at = body->find("\n" + metric + " ");
    if (at == std::string::npos) return -1;
    return std::stod(body->substr(at + metric.size() + 2));
  }
  static client::EmbedStream::Options StreamOptions(int k) {
    client::EmbedStream::Options o;
    o.model = "hopper";
    o.update_every = k;
    return o;
  }

  static inline std::string dir_, dataset_, ood_output_;
  static inline ServerProcess* server_ = nullptr;
  static inline client::VteClient* client_ = nullptr;
  static inline TrajectoryDataset* ds_ = nullptr;
};

TEST_F(SearchOodStreamingTest, SearchReturnsTheQueryTrajectoryFirst) {
  for (int e : {0, 17, 40, 71, 75, 83}) {  // training and held-out episodes
    v1::SearchRequest r;
    r.mutable_model_spec()->set_name("hopper");
    r.set_k(5);
    *r.mutable_trajectories()->add_trajectories() = Episode(e);
    auto answer = client_->Search(r);
    ASSERT_THAT(answer, IsOk());
    EXPECT_EQ(answer->index_kind(), "exact");
    EXPECT_EQ(answer->index_size(), ds_->num_episodes());
    ASSERT_EQ(answer->results_size(), 1);
    const auto& n = answer->results(0).neighbors();
    ASSERT_EQ(n.size(), 5);
    EXPECT_EQ(n[0].trajectory_id(), e);
    EXPECT_NEAR(n[0].distance(), 0.0, 1e-4);
    EXPECT_EQ(n[0].level(), ds_->episodes[e].level);
    EXPECT_EQ(n[0].level_name(),
              ds_->attrs.level_names[ds_->episodes[e].level]);
    EXPECT_EQ(n[0].split(), ds_->episodes[e].split);
    EXPECT_NEAR(n[0].episode_return(), ds_->episodes[e].ret, 1e-3);
    for (int i = 1; i < n.size(); ++i)
      EXPECT_GE(n[i].distance(), n[i - 1].distance());
  }
  // by embedding: the same neighbours
  const v1::EmbedResponse emb = Embed({Episode(17)});
  v1::SearchRequest r;
  r.mutable_model_spec()->set_name("hopper");
  r.set_k(3);
  r.mutable_embeddings()->set_count(1);
  *r.mutable_embeddings()->mutable_values() = emb.embeddings(0).mean();
  auto answer = client_->Search(r);
  ASSERT_THAT(answer, IsOk());
  EXPECT_EQ(answer->results(0).neighbors(0).trajectory_id(), 17);
}

// The version a server is serving is never modified: `vte-trainer index`
// publishes the next version, which the running server picks up on its
// next poll, while the old folder stays byte for byte what it was.
TEST_F(SearchOodStreamingTest,
       IndexPublishesANewVersionThatARunningServerLoads) {
  const std::string live = dir_ + "/live";
  fs::create_directories(live + "/hopper");
  fs::copy(dir_ + "/models/hopper/1", live + "/hopper/1",
           fs::copy_options::recursive);
  ASSERT_TRUE(WriteFileAtomically(live + "/models.pbtxt",
                                  "models { name: \"hopper\" }\n")
                  .ok());
  const auto before = ReadFile(live + "/hopper/1/manifest.pbtxt");
  ASSERT_THAT(before, IsOk());
  fs::create_directories(dir_ + "/live_server");
  auto server = ServerProcess::StartProgram(
      VTE_SERVER_BINARY, dir_ + "/live_server",
      absl::StrCat("model_repository: \"", live,
                   "\"\npoll_interval_seconds: 1\nworker_threads: 1\n"));
  ASSERT_THAT(server, IsOk());
  client::VteClient client(client::MakeChannel((*server)->address()),
                           absl::Seconds(30));
  auto latest = [&]() -> int64_t {
    auto list = client.ListModels();
    if (!list.ok() || list->models_size() != 1) return -1;
    return list->models(0).latest_version();
  };
  ASSERT_EQ(latest(), 1);

  const CommandResult r =
      Trainer({"index", "--bundle", live + "/hopper/1", "--dataset", dataset_});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr(live + "/hopper/2"));
  // the server polls every second; a generous deadline for a loaded machine
  ASSERT_TRUE(WaitUntil([&] { return latest() == 2; }, absl::Seconds(60)));
  v1::SearchRequest search;
  search.mutable_model_spec()->set_name("hopper");
  search.set_k(1);
  *search.mutable_trajectories()->add_trajectories() = Episode(17);
  auto answer = client.Search(search);
  ASSERT_THAT(answer, IsOk());
  EXPECT_EQ(answer->model_spec().version(), 2);
  EXPECT_EQ(answer->results(0).neighbors(0).trajectory_id(), 17);
  // version 1 has no index and is unchanged
  const auto after = ReadFile(live + "/hopper/1/manifest.pbtxt");
  ASSERT_THAT(after, IsOk());
  EXPECT_EQ(*after, *before);
  EXPECT_FALSE(fs::exists(live + "/hopper/1/search_index.bin"));
}

TEST_F(SearchOodStreamingTest, SearchRequestsAreValidated) {
  v1::SearchRequest r;
  r.mutable_model_spec()->set_name("hopper");
  *r.mutable_trajectories()->add_trajectories() = Episode(0);
  r.set_k(0);
  EXPECT_THAT(client_->Search(r),
              StatusIs(absl::StatusCode::kInvalidArgument, "k: 0"));
  r.set_k(kMaxSearchK + 1);
  EXPECT_THAT(client_->Search(r),
              StatusIs(absl::StatusCode::kResourceExhausted, "max_search_k"));
  r.set_k(3);
  r.clear_query();
  EXPECT_THAT(client_->Search(r),
              StatusIs(absl::StatusCode::kInvalidArgument, "query"));
  r.mutable_embeddings()->set_count(1);
  r.mutable_embeddings()->add_values(1.0f);
  EXPECT_THAT(client_->Search(r), StatusIs(absl::StatusCode::kInvalidArgument,
                                           "embeddings.values"));
  r.mutable_trajectories()->add_trajectories()->set_steps(0);
  EXPECT_THAT(client_->Search(r),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       "trajectories.trajectories[0].steps"));
  r.mutable_model_spec()->set_name("plain");
  *r.mutable_trajectories()->mutable_trajectories(0) = Episode(0);
  EXPECT_THAT(client_->Search(r),
              StatusIs(absl::StatusCode::kFailedPrecondition, "search index"));
}

TEST_F(SearchOodStreamingTest, OodScoreRanksARandomPolicyAboveHeldOutEpisodes) {
  EXPECT_THAT(ood_output_, HasSubstr("random_policy"));
  EXPECT_TRUE(fs::exists(dir_ + "/ood/ood.md"));
  std::vector<v1::Trajectory> held_out;
  for (int e = 0; e < ds_->num_episodes(); ++e)
    if (ds_->episodes[e].split == 1) held_out.push_back(Episode(e));
  ASSERT_EQ(held_out.size(), 12u);
  const v1::EmbedResponse in = Embed(held_out, /*with_ood=*/true);
  ASSERT_EQ(in.embeddings_size(), 12);
  float highest_in = -INFINITY;
  for (const v1::Embedding& e : in.embeddings()) {
    ASSERT_TRUE(e.has_ood());
    EXPECT_GE(e.ood().calibration_quantile(), 0.0f);
    EXPECT_LE(e.ood().calibration_quantile(), 1.0f);
    highest_in = std::max(highest_in, e.ood().score());
  }
  for (uint64_t seed : {101, 202, 303}) {
    const v1::EmbedResponse out =
        Embed({RandomPolicyEpisode(seed, 40)}, /*with_ood=*/true);
    ASSERT_EQ(out.embeddings_size(), 1);
    const v1::OodScore& s = out.embeddings(0).ood();
    EXPECT_GT(s.score(), highest_in) << "seed " << seed;
    EXPECT_TRUE(s.beyond_p99()) << "seed " << seed;
    EXPECT_FLOAT_EQ(s.calibration_quantile(), 1.0f);
  }
  // no score unless asked; a model without calibration refuses to score
  EXPECT_FALSE(Embed({Episode(0)}).embeddings(0).has_ood());
  v1::EmbedRequest r;
  r.mutable_model_spec()->set_name("plain");
  r.set_with_ood_score(true);
  *r.add_trajectories() = Episode(0);
  EXPECT_THAT(client_->Embed(r), StatusIs(absl::StatusCode::kFailedPrecondition,
                                          "with_ood_score"));
}

TEST_F(SearchOodStreamingTest, StreamUpdatesEqualEmbedOfTheStepsSoFar) {
  const int e = 5, k = 7;
  const v1::Trajectory whole = Episode(e);
  const int steps = static_cast<int>(whole.steps());
  auto stream = client::EmbedStream::Open(*client_, StreamOptions(k));
  ASSERT_THAT(stream, IsOk());
  std::vector<v1::StreamEmbedResponse> updates;
  for (int t = 0; t < steps; t += 3) {
    const int n = std::min(3, steps - t);
    auto u = (*stream)->Send(
        absl::MakeConstSpan(whole.observations().data() + t * kObs, n * kObs),
        absl::MakeConstSpan(whole.actions().data() + t * kAct, n * kAct), n);
    ASSERT_THAT(u, IsOk());
    if (u->has_value()) updates.push_back(**u);
  }
  auto last = (*stream)->Close();
  ASSERT_THAT(last, IsOk());
  // one update per multiple of k crossed (messages of 3 steps)
  ASSERT_EQ(static_cast<int>(updates.size()), steps / k);
  int64_t previous = 0;
  for (const auto& u : updates) {
    // the message that crossed the next multiple of k
    EXPECT_EQ(u.steps() / k, previous / k + 1);
    EXPECT_LT(u.steps() % k, 3);
    EXPECT_FALSE(u.final());
    previous = u.steps();
  }
  EXPECT_TRUE(last->final());
  EXPECT_EQ(last->steps(), steps);
  EXPECT_EQ(last->model_spec().version(), 3);

  const v1::EmbedResponse full = Embed({whole});
  const auto& want = full.embeddings(0);
  ASSERT_EQ(last->embedding().mean_size(), want.mean_size());
  for (int i = 0; i < want.mean_size(); ++i) {
    EXPECT_FLOAT_EQ(last->embedding().mean(i), want.mean(i)) << i;
    EXPECT_FLOAT_EQ(last->embedding().log_variance(i), want.log_variance(i));
  }
  v1::ClassifyRequest c;
  c.mutable_model_spec()->set_name("hopper");
  *c.mutable_trajectories()->add_trajectories() = whole;
  auto classified = client_->Classify(c);
  ASSERT_THAT(classified, IsOk());
  EXPECT_EQ(last->classification().level(),
            classified->classifications(0).level());
  for (int l = 0; l < 3; ++l) {
    EXPECT_FLOAT_EQ(last->classification().probabilities(l),
                    classified->classifications(0).probabilities(l));
  }
  v1::PredictReturnRequest p;
  p.mutable_model_spec()->set_name("hopper");
  *p.mutable_trajectories()->add_trajectories() = whole;
  auto predicted = client_->PredictReturn(p);
  ASSERT_THAT(predicted, IsOk());
  EXPECT_FLOAT_EQ(last->predicted_return(), predicted->returns(0));

  // an intermediate update equals Embed of that prefix
  const v1::StreamEmbedResponse& mid = updates.front();
  v1::Trajectory prefix;
  prefix.set_steps(mid.steps());
  prefix.mutable_observations()->Add(
      whole.observations().begin(),
      whole.observations().begin() + mid.steps() * kObs);
  prefix.mutable_actions()->Add(whole.actions().begin(),
                                whole.actions().begin() + mid.steps() * kAct);
  const v1::EmbedResponse part = Embed({prefix});
  for (int i = 0; i < want.mean_size(); ++i)
    EXPECT_FLOAT_EQ(mid.embedding().mean(i), part.embeddings(0).mean(i));
}

TEST_F(SearchOodStreamingTest,
       StreamsAreBoundedAndADroppedClientFreesItsState) {
  std::vector<std::unique_ptr<client::EmbedStream>> open;
  const v1::Trajectory t = Episode(1);
  auto send_one = [&](client::EmbedStream& s) {
    return s.Send(absl::MakeConstSpan(t.observations().data(), kObs),
                  absl::MakeConstSpan(t.actions().data(), kAct), 1);
  };
  for (int i = 0; i < kMaxStreams; ++i) {
    auto s = client::EmbedStream::Open(*client_, StreamOptions(1));
    ASSERT_THAT(s, IsOk());
    ASSERT_THAT(send_one(**s), IsOk());  // an update: the stream is open
    open.push_back(*std::move(s));
  }
  EXPECT_EQ(Metric("vte_streams_open"), kMaxStreams);
  auto refused = client::EmbedStream::Open(*client_, StreamOptions(1));
  if (refused.ok()) {
    EXPECT_THAT(send_one(**refused),
                StatusIs(absl::StatusCode::kResourceExhausted, "max_streams"));
  } else {
    EXPECT_THAT(refused,
                StatusIs(absl::StatusCode::kResourceExhausted, "max_streams"));
  }
  // the client drops one stream: the server frees it, a new one fits
  open.front()->Cancel();
  open.erase(open.begin());
  EXPECT_TRUE(
      WaitUntil([&] { return Metric("vte_streams_open") == kMaxStreams - 1; },
                absl::Seconds(10)));
  EXPECT_GE(Metric("vte_streams_closed_total{reason=\"cancelled\"}"), 1);
  EXPECT_GE(Metric("vte_streams_closed_total{reason=\"refused\"}"), 1);
  auto again = client::EmbedStream::Open(*client_, StreamOptions(1));
  ASSERT_THAT(again, IsOk());
  EXPECT_THAT(send_one(**again), IsOk());
  for (auto& s : open) EXPECT_THAT(s->Close(), IsOk());
  EXPECT_THAT((*again)->Close(), IsOk());
}

TEST_F(SearchOodStreamingTest, AnIdleStreamIsClosed) {
  auto s = client::EmbedStream::Open(*client_, StreamOptions(5));
  ASSERT_THAT(s, IsOk());
  const double before =
      Metric("vte_streams_closed_total{reason=\"idle_timeout\"}");
  absl::SleepFor(absl::Seconds(kIdleSeconds * 1.25 + 0.5));
  EXPECT_THAT((*s)->Close(),
              StatusIs(absl::StatusCode::kDeadlineExceeded, "idle"));
  EXPECT_EQ(Metric("vte_streams_closed_total{reason=\"idle_timeout\"}"),
            before + 1);
  // a client that keeps sending is not idle
  auto busy = client::EmbedStream::Open(*client_, StreamOptions(100));
  ASSERT_THAT(busy, IsOk());
  const v1::Trajectory t = Episode(2);
  for (int i = 0; i < 6; ++i) {
    absl::SleepFor(absl::Seconds(kIdleSeconds / 3));
    ASSERT_THAT(
        (*busy)->Send(absl::MakeConstSpan(t.observations().data(), kObs),
                      absl::MakeConstSpan(t.actions().data(), kAct), 1),
        IsOk());
  }
  auto last = (*busy)->Close();
  ASSERT_THAT(last, IsOk());
  EXPECT_EQ(last->steps(), 6);
}

// The error of a stream whose first message is `first` and second `second`.
absl::Status StreamError(client::VteClient& client,
                         const v1::StreamEmbedRequest& first,
                         const v1::StreamEmbedRequest* second = nullptr) {
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
  auto stream = client.stub().StreamEmbed(&context);
  stream->Write(first);
  if (second != nullptr) stream->Write(*second);
  stream->WritesDone();
  v1::StreamEmbedResponse ignored;
  while (stream->Read(&ignored)) {
  }
  return ToAbsl(stream->Finish());
}

TEST_F(SearchOodStreamingTest, StreamMessagesAreValidated) {
  v1::StreamEmbedRequest first;
  first.mutable_model_spec()->set_name("hopper");
  first.set_update_every(4);
  v1::StreamEmbedRequest m = first;
  m.clear_model_spec();
  EXPECT_THAT(StreamError(*client_, m),
              StatusIs(absl::StatusCode::kInvalidArgument, "model_spec.name"));
  m = first;
  m.set_update_every(0);
  EXPECT_THAT(StreamError(*client_, m),
              StatusIs(absl::StatusCode::kInvalidArgument, "update_every"));
  m.set_update_every(201);
  EXPECT_THAT(StreamError(*client_, m),
              StatusIs(absl::StatusCode::kResourceExhausted, "update_every"));
  m = first;
  m.mutable_model_spec()->set_name("nope");
  EXPECT_THAT(StreamError(*client_, m),
              StatusIs(absl::StatusCode::kNotFound, "nope"));
  m = first;
  m.mutable_model_spec()->set_name("plain");
  m.set_with_ood_score(true);
  EXPECT_THAT(
      StreamError(*client_, m),
      StatusIs(absl::StatusCode::kFailedPrecondition, "with_ood_score"));

  v1::StreamEmbedRequest steps;
  steps.set_steps(1);
  for (int i = 0; i < kObs; ++i) steps.add_observations(0.1f);
  for (int i = 0; i < kAct; ++i) steps.add_actions(0.1f);
  m = steps;
  m.add_observations(0.0f);
  EXPECT_THAT(StreamError(*client_, first, &m),
              StatusIs(absl::StatusCode::kInvalidArgument, "observations: 12"));
  m = steps;
  m.set_actions(1, std::nanf(""));
  EXPECT_THAT(StreamError(*client_, first, &m),
              StatusIs(absl::StatusCode::kInvalidArgument, "actions[1]: NaN"));
  m = steps;
  m.set_steps(-1);
  EXPECT_THAT(StreamError(*client_, first, &m),
              StatusIs(absl::StatusCode::kInvalidArgument, "steps: -1"));
  m.set_steps(201);
  EXPECT_THAT(StreamError(*client_, first, &m),
              StatusIs(absl::StatusCode::kResourceExhausted,
                       "max_steps_per_trajectory"));
  // a stream of no steps ends OK without updates
  EXPECT_THAT(StreamError(*client_, first), IsOk());
}

TEST_F(SearchOodStreamingTest,
       AStreamThatEndedFreesItsSlotBeforeItsClientSeesTheEnd) {
  // a client that saw its stream end opens the next one at once; the slot
  // must already be free (it was not when OnDone released it: CI flaked)
  v1::StreamEmbedRequest first;
  first.mutable_model_spec()->set_name("hopper");
  first.set_update_every(4);
  for (int i = 0; i < 10 * kMaxStreams; ++i) {
    ASSERT_THAT(StreamError(*client_, first), IsOk()) << "stream " << i;
  }
  EXPECT_EQ(Metric("vte_streams_open"), 0);
}

TEST_F(SearchOodStreamingTest, ClientSearchAndStreamingRollout) {
  const CommandResult search =
      RunCommand({VTE_CLIENT_BINARY, "search", "--server", server_->address(),
                  "--model", "hopper", "--demo", dataset_ + ":9", "--k", "3"});
  ASSERT_EQ(search.exit_code, 0) << search.out << search.err;
  EXPECT_THAT(search.out, HasSubstr("exact index of 84 trajectories"));
  EXPECT_THAT(search.out, ::testing::ContainsRegex("\n +1 +9 +0\\.0000"));

  const CommandResult rollout =
      RunCommand({VTE_CLIENT_BINARY, "rollout", "--server", server_->address(),
                  "--model", "hopper", "--demo", dataset_ + ":0", "--max_steps",
                  "45", "--stream", "--stream_every", "20"});
  ASSERT_EQ(rollout.exit_code, 0) << rollout.out << rollout.err;
  EXPECT_THAT(rollout.out, HasSubstr("live  step   20: level"));
  EXPECT_THAT(rollout.out, HasSubstr("final step"));
}

}  // namespace
}  // namespace vte::testing
