// vte-server's life under traffic: hot reload, clients pinned to a version
// across a reload, a broken new version, SIGTERM with calls in flight (and
// with calls that outlast the grace), deadlines, load shedding, dynamic
// batching.
#include <signal.h>

#include <atomic>
#include <cstdlib>
#include <map>
#include <mutex>
#include <thread>

#include "absl/strings/match.h"
#include "absl/time/clock.h"
#include "tests/serving/end_to_end_fixture.h"
#include "tests/test_util/wait_until.h"

namespace vte::testing {
namespace {

using ::testing::HasSubstr;
using Code = absl::StatusCode;

class ServerLifecycleTest : public EndToEndTest {};

v1::ActRequest HopperAct(int states = 1) {
  v1::ActRequest r;
  r.mutable_model_spec()->set_name("hopper");
  r.set_num_states(states);
  for (int i = 0; i < 11 * states; ++i) r.add_states(0.01f * i);
  for (int i = 0; i < 4; ++i) r.add_embeddings(0.3f);
  return r;
}

// Several threads calling Act until stopped; every answer is recorded.
// With `pin`, each call names the version it holds then (0: the latest).
class ActLoad {
 public:
  ActLoad(const client::VteClient& client, int threads,
          const std::atomic<int64_t>* pin = nullptr) {
    for (int t = 0; t < threads; ++t) {
      threads_.emplace_back([this, &client, pin] {
        v1::ActRequest r = HopperAct();
        while (!stop_) {
          if (pin != nullptr) r.mutable_model_spec()->set_version(pin->load());
          auto a = client.Act(r);
          std::lock_guard<std::mutex> lock(mu_);
          if (a.ok()) {
            ++versions_[a->model_spec().version()];
          } else {
            errors_.push_back(a.status());
          }
        }
      });
    }
  }
  void Stop() {
    stop_ = true;
    for (auto& t : threads_) t.join();
    threads_.clear();
  }
  ~ActLoad() {
    if (!threads_.empty()) Stop();
  }
  std::map<int64_t, int> versions() {
    std::lock_guard<std::mutex> lock(mu_);
    return versions_;
  }
  // How many calls `version` has answered so far.
  int answered_by(int64_t version) {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = versions_.find(version);
    return it == versions_.end() ? 0 : it->second;
  }
  std::vector<absl::Status> errors() {
    std::lock_guard<std::mutex> lock(mu_);
    return errors_;
  }

 private:
  std::atomic<bool> stop_{false};
  std::vector<std::thread> threads_;
  std::mutex mu_;
  std::map<int64_t, int> versions_;
  std::vector<absl::Status> errors_;
};

void WaitForVersion(const client::VteClient& c, int64_t version) {
  EXPECT_TRUE(WaitUntil(
      [&] {
        auto m = c.GetModelMetadata("hopper");
        return m.ok() && m->model_spec().version() == version;
      },
      absl::Seconds(30)))
      << "version " << version << " never became latest";
}

// The value of an unlabelled series (e.g. "vte_queue_depth") in the server's
// /metrics; -1 if the scrape fails or has no such series.
double Scraped(const ServerProcess& server, const std::string& series) {
  auto text = HttpGet(server.metrics_port(), "/metrics");
  if (!text.ok()) return -1;
  const std::string key = "\n" + series + " ";
  const size_t at = text->find(key);
  return at == std::string::npos ? -1
                                 : std::atof(text->c_str() + at + key.size());
}

// Calls the inference workers have taken off the queue so far.
double QueueWaits(const ServerProcess& server) {
  return Scraped(server, "vte_queue_wait_seconds_count");
}

TEST_F(ServerLifecycleTest, HotReloadUnderLoadLosesNoRequest) {
  // each version answers this many calls under load before the next arrives
  constexpr int kCallsPerVersion = 40;
  WriteRepository({SpecFor("hopper", 1)});
  StartServer("poll_interval_seconds: 0.05\nretain_previous_seconds: 0.5\n");
  ActLoad load(*client_, 4);
  auto serves_load = [&](int64_t version) {
    return WaitUntil(
        [&] { return load.answered_by(version) >= kCallsPerVersion; },
        absl::Seconds(30));
  };
  EXPECT_TRUE(serves_load(1));
  // a polled pick-up and an explicit ReloadModels, both under load
  ASSERT_THAT(PublishTestBundle(repo_ + "/hopper", SpecFor("hopper", 2)),
              IsOk());
  WaitForVersion(*client_, 2);
  EXPECT_TRUE(serves_load(2));
  ASSERT_THAT(PublishTestBundle(repo_ + "/hopper", SpecFor("hopper", 3)),
              IsOk());
  auto reloaded = admin_client_->ReloadModels();
  ASSERT_THAT(reloaded, IsOk());
  WaitForVersion(*client_, 3);
  EXPECT_TRUE(serves_load(3));
  load.Stop();

  EXPECT_THAT(load.errors(), ::testing::IsEmpty());
  auto versions = load.versions();
  EXPECT_GT(versions[1], 0);
  EXPECT_GT(versions[2], 0);
  EXPECT_GT(versions[3], 0);
  int total = 0;
  for (auto& [v, n] : versions) total += n;
  EXPECT_GT(total, 100);
  // the old versions were unloaded once their last requests finished
  for (const char* event :
       {"event=model_version_unloaded model=hopper version=1",
        "event=model_version_freed model=hopper version=1",
        "event=model_version_freed model=hopper version=2"}) {
    EXPECT_TRUE(
        WaitUntil([&] { return absl::StrContains(server_->Log(), event); },
                  absl::Seconds(10)))
        << event << " not in the log:\n"
        << server_->Log();
  }
}

TEST_F(ServerLifecycleTest, ClientsPinnedToAVersionMoveOnAcrossAReload) {
  constexpr int kCalls = 20;  // answered per step of the rollout
  WriteRepository({SpecFor("hopper", 1)});
  StartServer("poll_interval_seconds: 0\nretain_previous_seconds: 5\n");
  std::atomic<int64_t> pin{1};
  ActLoad pinned(*client_, 2, &pin);
  ActLoad latest(*client_, 1);
  auto answered = [&](int64_t version, int at_least) {
    return WaitUntil([&] { return pinned.answered_by(version) >= at_least; },
                     absl::Seconds(30));
  };
  EXPECT_TRUE(answered(1, kCalls));

  ASSERT_THAT(PublishTestBundle(repo_ + "/hopper", SpecFor("hopper", 2)),
              IsOk());
  auto reloaded = admin_client_->ReloadModels();
  ASSERT_THAT(reloaded, IsOk());
  ASSERT_EQ(reloaded->changes_size(), 2);
  EXPECT_EQ(reloaded->changes(0).version(), 2);
  EXPECT_EQ(reloaded->changes(0).kind(),
            v1::ReloadModelsResponse::Change::LOADED);
  EXPECT_EQ(reloaded->changes(1).version(), 1);
  EXPECT_EQ(reloaded->changes(1).kind(),
            v1::ReloadModelsResponse::Change::RETIRING);
  // the new version serves unpinned calls; the replaced one still answers
  // the clients pinned to it, and says it is retiring
  auto list = client_->ListModels();
  ASSERT_THAT(list, IsOk());
  EXPECT_EQ(list->models(0).latest_version(), 2);
  ASSERT_EQ(list->models(0).versions_size(), 2);
  EXPECT_EQ(list->models(0).versions(0).state(),
            v1::ModelVersionStatus::RETIRING);
  EXPECT_EQ(list->models(0).versions(1).state(),
            v1::ModelVersionStatus::AVAILABLE);
  auto meta = client_->GetModelMetadata("hopper");
  ASSERT_THAT(meta, IsOk());
  EXPECT_EQ(meta->model_spec().version(), 2);
  EXPECT_THAT(meta->loaded_versions(), ::testing::ElementsAre(1, 2));
  EXPECT_TRUE(answered(1, pinned.answered_by(1) + kCalls));
  EXPECT_TRUE(WaitUntil([&] { return latest.answered_by(2) >= kCalls; },
                        absl::Seconds(30)));

  // the pinned clients move to the new version; the old one then retires
  pin = 2;
  EXPECT_TRUE(answered(2, kCalls));
  EXPECT_TRUE(WaitUntil(
      [&] {
        auto l = client_->ListModels();
        return l.ok() && l->models(0).versions_size() == 1;
      },
      absl::Seconds(30)))
      << "version 1 never retired";
  EXPECT_THAT(server_->Log(),
              HasSubstr("event=model_version_unloaded model=hopper version=1 "
                        "reason=retired"));
  pinned.Stop();
  latest.Stop();
  EXPECT_THAT(pinned.errors(), ::testing::IsEmpty());
  EXPECT_THAT(latest.errors(), ::testing::IsEmpty());
}

TEST_F(ServerLifecycleTest, BrokenVersionIsRefusedAndTheOldOneKeepsServing) {
  WriteRepository({SpecFor("hopper", 1)});
  StartServer();
  // version 2 arrives with a weight file that does not match its digest
  ASSERT_THAT(PublishTestBundle(repo_ + "/hopper", SpecFor("hopper", 2)),
              IsOk());
  ASSERT_THAT(WriteFileAtomically(repo_ + "/hopper/2/weights.pt", "not torch"),
              IsOk());
  auto reloaded = admin_client_->ReloadModels();
  ASSERT_THAT(reloaded, IsOk());
  ASSERT_EQ(reloaded->changes_size(), 1);
  EXPECT_EQ(reloaded->changes(0).version(), 2);
  EXPECT_EQ(reloaded->changes(0).kind(),
            v1::ReloadModelsResponse::Change::FAILED);
  EXPECT_THAT(reloaded->changes(0).error(), HasSubstr("digest"));

  auto acted = client_->Act(HopperAct());
  ASSERT_THAT(acted, IsOk());
  EXPECT_EQ(acted->model_spec().version(), 1);
  auto list = client_->ListModels();
  ASSERT_THAT(list, IsOk());
  ASSERT_EQ(list->models(0).versions_size(), 2);
  EXPECT_EQ(list->models(0).versions(1).state(),
            v1::ModelVersionStatus::FAILED);
  EXPECT_THAT(list->models(0).versions(1).error(), HasSubstr("digest"));
  EXPECT_EQ(list->models(0).latest_version(), 1);
  auto metrics = HttpGet(server_->metrics_port(), "/metrics");
  ASSERT_THAT(metrics, IsOk());
  EXPECT_THAT(*metrics,
              HasSubstr("vte_model_load_failures_total{model=\"hopper\"} 1"));
  EXPECT_THAT(server_->Log(),
              HasSubstr("event=model_version_refused model=hopper version=2"));

  // the vte-client reload command reports nothing new, exit 0
  CommandResult r = RunCommand(
      {ClientBinary(), "reload", "--server", server_->admin_address()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("no changes"));
}

TEST_F(ServerLifecycleTest, SigtermCompletesCallsInFlightThenExitsZero) {
  TestBundleSpec slow = SpecFor("hopper", 1);
  slow.delay_ms = 300;
  WriteRepository({slow});
  StartServer(
      "poll_interval_seconds: 0\nworker_threads: 2\n"
      "drain_notice_seconds: 0.5\nshutdown_grace_seconds: 10\n");
  // four slow calls: two run, two wait in the queue
  std::vector<std::thread> callers;
  std::mutex mu;
  std::vector<absl::Status> results;
  for (int i = 0; i < 4; ++i) {
    callers.emplace_back([&] {
      auto a = client_->Act(HopperAct());
      std::lock_guard<std::mutex> lock(mu);
      results.push_back(a.status());
    });
  }
  // signalled once the server holds all four, taken by a worker or queued
  // (taken ones are scraped first, so that none is counted twice)
  EXPECT_TRUE(WaitUntil(
      [&] {
        const double taken = QueueWaits(*server_);
        return taken + Scraped(*server_, "vte_queue_depth") >= 4;
      },
      absl::Seconds(10)));
  const absl::Time signalled = absl::Now();
  server_->Signal(SIGTERM);
  // during the notice the server still answers, but health says NOT_SERVING
  client::VteClient probe(client::MakeChannel(server_->address()),
                          absl::Seconds(2));
  absl::StatusOr<grpc::health::v1::HealthCheckResponse::ServingStatus> health;
  WaitUntil(
      [&] {
        health = probe.Health("vte.v1.VteService");
        return !health.ok() ||
               *health != grpc::health::v1::HealthCheckResponse::SERVING;
      },
      absl::Seconds(5));
  EXPECT_THAT(health,
              IsOkAndHolds(grpc::health::v1::HealthCheckResponse::NOT_SERVING));
  for (auto& t : callers) t.join();
  EXPECT_EQ(server_->Wait(absl::Seconds(20)), 0);
  EXPECT_LT(absl::Now() - signalled, absl::Seconds(5));
  ASSERT_EQ(results.size(), 4u);
  for (const absl::Status& s : results) EXPECT_THAT(s, IsOk());
  const std::string log = server_->Log();
  EXPECT_THAT(log, HasSubstr("event=signal_received signal=SIGTERM"));
  EXPECT_THAT(log, HasSubstr("event=server_draining"));
  EXPECT_THAT(log, HasSubstr("event=server_stopped"));
  // and it no longer accepts calls
  EXPECT_FALSE(probe.Act(HopperAct()).ok());
}

TEST_F(ServerLifecycleTest, SigtermExitsOnTimeWhenCallsOutlastTheGrace) {
  TestBundleSpec slow = SpecFor("hopper", 1);
  slow.act_delay_ms = 4000;  // far longer than notice + grace + 1 s
  WriteRepository({slow});
  StartServer(
      "poll_interval_seconds: 0\nworker_threads: 2\n"
      "drain_notice_seconds: 0.2\nshutdown_grace_seconds: 0.5\n");
  // three slow calls: two computing, one queued
  std::vector<std::thread> callers;
  std::mutex mu;
  std::vector<absl::Status> results;
  for (int i = 0; i < 3; ++i) {
    callers.emplace_back([&] {
      auto a = client_->Act(HopperAct());
      std::lock_guard<std::mutex> lock(mu);
      results.push_back(a.status());
    });
  }
  EXPECT_TRUE(WaitUntil(
      [&] {
        const double taken = QueueWaits(*server_);
        return taken >= 2 && taken + Scraped(*server_, "vte_queue_depth") >= 3;
      },
      absl::Seconds(10)));
  const absl::Time signalled = absl::Now();
  server_->Signal(SIGTERM);
  EXPECT_EQ(server_->Wait(absl::Seconds(20)), 0);
  const absl::Duration took = absl::Now() - signalled;
  EXPECT_LT(took, absl::Seconds(0.2 + 0.5 + 1)) << "exited after " << took;
  for (auto& t : callers) t.join();
  // no call could finish; each client heard so instead of hanging
  ASSERT_EQ(results.size(), 3u);
  for (const absl::Status& s : results) EXPECT_FALSE(s.ok());
  const std::string log = server_->Log();
  EXPECT_THAT(log, HasSubstr("event=server_draining"));
  EXPECT_THAT(log, HasSubstr("event=server_exit_forced"));
}

TEST_F(ServerLifecycleTest, ExpiredDeadlinesAndAFullQueueAreAnsweredNotHung) {
  TestBundleSpec slow = SpecFor("hopper", 1);
  slow.delay_ms = 200;
  WriteRepository({slow});
  StartServer(
      "poll_interval_seconds: 0\nworker_threads: 1\nlimits { queue_size: 2 "
      "}\n");
  std::vector<std::thread> callers;
  std::mutex mu;
  std::map<Code, int> codes;
  // the worker is busy with one call and two more fill the queue; calls
  // beyond that are shed at once
  const double waits_at_start = QueueWaits(*server_);
  for (int i = 0; i < 8; ++i) {
    callers.emplace_back([&] {
      auto a = client_->Act(HopperAct());
      std::lock_guard<std::mutex> lock(mu);
      ++codes[a.status().code()];
    });
    // the other seven arrive once the worker holds the first
    if (i == 0) {
      EXPECT_TRUE(
          WaitUntil([&] { return QueueWaits(*server_) > waits_at_start; },
                    absl::Seconds(10)));
    }
  }
  for (auto& t : callers) t.join();
  EXPECT_GE(codes[Code::kOk], 3);
  EXPECT_GE(codes[Code::kResourceExhausted], 1);
  EXPECT_EQ(codes[Code::kOk] + codes[Code::kResourceExhausted], 8);

  // a call whose deadline passes while it waits is dropped with
  // DEADLINE_EXCEEDED. The busy call must hold the worker before the
  // impatient one arrives (a loaded machine can start the busy thread late),
  // so wait until the worker has taken it off the queue.
  auto metrics_text = [&] {
    auto m = HttpGet(server_->metrics_port(), "/metrics");
    return m.ok() ? *m : std::string();
  };
  const double waits_before = QueueWaits(*server_);
  std::thread busy([&] { EXPECT_THAT(client_->Act(HopperAct()), IsOk()); });
  WaitUntil([&] { return QueueWaits(*server_) > waits_before; },
            absl::Seconds(10));
  client::VteClient impatient(client::MakeChannel(server_->address()),
                              absl::Milliseconds(100));
  const absl::Time start = absl::Now();
  EXPECT_THAT(impatient.Act(HopperAct()),
              StatusIs(Code::kDeadlineExceeded, ""));
  EXPECT_LT(absl::Now() - start, absl::Milliseconds(1000));
  busy.join();
  // the server drops it when the worker frees up
  const std::string dropped =
      "code=\"DEADLINE_EXCEEDED\",method=\"Act\",model=\"hopper\"";
  std::string metrics;
  WaitUntil(
      [&] {
        metrics = metrics_text();
        return absl::StrContains(metrics, dropped);
      },
      absl::Seconds(10));
  EXPECT_THAT(
      metrics,
      HasSubstr("code=\"RESOURCE_EXHAUSTED\",method=\"Act\",model=\"hopper\""));
  EXPECT_THAT(metrics, HasSubstr(dropped));
}

TEST_F(ServerLifecycleTest, DynamicBatchingMergesCallsAndAnswersEachCorrectly) {
  TestBundleSpec spec = SpecFor("hopper", 1);
  spec.delay_ms = 5;  // keeps the single worker behind, so calls queue up
  WriteRepository({spec});
  StartServer(
      "poll_interval_seconds: 0\nworker_threads: 1\n"
      "batching { enabled: true max_batch_size: 16 }\n");
  std::unique_ptr<Bundle> local = InProcess("hopper", 1);
  ASSERT_NE(local, nullptr);
  std::vector<std::thread> callers;
  std::atomic<int> ok{0}, wrong{0};
  for (int t = 0; t < 12; ++t) {
    callers.emplace_back([&, t] {
      for (int i = 0; i < 10; ++i) {
        // every call has its own states, some several; one embedding each
        v1::ActRequest r = HopperAct(1 + (t + i) % 3);
        for (int k = 0; k < r.states_size(); ++k)
          r.set_states(k, 0.001f * (t * 100 + i + k));
        auto a = client_->Act(r);
        if (!a.ok()) {
          ++wrong;
          continue;
        }
        std::vector<float> states(r.states().begin(), r.states().end()), emb,
            expected;
        for (int s = 0; s < r.num_states(); ++s) {
          emb.insert(emb.end(), r.embeddings().begin(), r.embeddings().end());
        }
        EXPECT_THAT(local->Act(states, emb, true, 0, &expected), IsOk());
        if (::testing::Matches(FloatsNear(expected))(a->actions())) {
          ++ok;
        } else {
          ++wrong;
        }
      }
    });
  }
  for (auto& t : callers) t.join();
  EXPECT_EQ(ok.load(), 120);
  EXPECT_EQ(wrong.load(), 0);
  auto metrics = HttpGet(server_->metrics_port(), "/metrics");
  ASSERT_THAT(metrics, IsOk());
  // 120 calls in fewer forward passes
  auto value = [&](const std::string& series) {
    size_t at = metrics->find(series + " ");
    EXPECT_NE(at, std::string::npos) << series;
    return at == std::string::npos
               ? 0.0
               : std::stod(metrics->substr(at + series.size() + 1));
  };
  const double passes = value("vte_batch_calls_count{method=\"Act\"}");
  const double calls = value("vte_batch_calls_sum{method=\"Act\"}");
  EXPECT_EQ(calls, 120);
  EXPECT_LT(passes, 80) << "calls were not merged";
}

}  // namespace
}  // namespace vte::testing
