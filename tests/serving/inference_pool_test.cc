// The worker pool: load shedding, deadlines, cancellation, batching and
// shutdown, with real threads; time-dependent behaviour runs on a fake
// clock.
#include "vte/serving/inference_pool.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#include "absl/synchronization/notification.h"
#include "absl/time/time.h"
#include "tests/serving/fake_clock.h"
#include "tests/test_util/status_matchers.h"

namespace vte::serving {
namespace {

using ::vte::testing::StatusIs;

// What happened to each task, by id.
struct Journal {
  const Clock* clock = Clock::Real();  // stamps run_at
  std::mutex mu;
  std::condition_variable changed;        // on every finished task
  std::vector<std::vector<int>> batches;  // ids run together
  std::vector<absl::Time> run_at;         // when each batch ran
  std::vector<std::pair<int, absl::Status>> dropped;
  std::atomic<int> finished{0};
};

// Holds the worker that runs a gated task inside Run until opened.
struct Gate {
  absl::Notification entered;  // a worker is in the task's Run
  absl::Notification open;
};

class TestTask : public InferencePool::Task {
 public:
  TestTask(Journal* j, int id, const void* key, int64_t rows = 1,
           absl::Time deadline = absl::InfiniteFuture(), Gate* gate = nullptr)
      : j_(j),
        id_(id),
        key_(key),
        rows_(rows),
        deadline_(deadline),
        gate_(gate) {}
  InferencePool::BatchKey batch_key() const override { return {key_, 1}; }
  int64_t batch_rows() const override { return rows_; }
  absl::Time deadline() const override { return deadline_; }
  bool cancelled() const override { return cancelled_; }
  void Run(absl::Span<InferencePool::Task* const> batch) override {
    if (gate_) {
      gate_->entered.Notify();
      gate_->open.WaitForNotification();
    }
    std::vector<int> ids;
    for (auto* t : batch) ids.push_back(static_cast<TestTask*>(t)->id_);
    std::lock_guard<std::mutex> lock(j_->mu);
    j_->batches.push_back(ids);
    j_->run_at.push_back(j_->clock->Now());
    j_->finished += static_cast<int>(batch.size());
    j_->changed.notify_all();
  }
  void Drop(const absl::Status& s) override {
    std::lock_guard<std::mutex> lock(j_->mu);
    j_->dropped.emplace_back(id_, s);
    ++j_->finished;
    j_->changed.notify_all();
  }
  bool cancelled_ = false;

 private:
  Journal* j_;
  int id_;
  const void* key_;
  int64_t rows_;
  absl::Time deadline_;
  Gate* gate_;
};

// Waits (up to 10 s) until `n` tasks finished.
void WaitFinished(Journal& j, int n) {
  std::unique_lock<std::mutex> lock(j.mu);
  j.changed.wait_for(lock, std::chrono::seconds(10),
                     [&] { return j.finished >= n; });
  ASSERT_EQ(j.finished.load(), n);
}

const int kA = 0, kB = 0;
const void* const kKeyA = &kA;
const void* const kKeyB = &kB;

TEST(InferencePoolTest, FullQueueShedsWithResourceExhausted) {
  Journal j;
  Gate gate;
  InferencePool pool({.threads = 1, .queue_capacity = 2});
  // one task blocks the only worker; two fill the queue; the fourth is shed
  ASSERT_TRUE(pool.Submit(std::make_unique<TestTask>(
                              &j, 0, nullptr, 1, absl::InfiniteFuture(), &gate))
                  .ok());
  gate.entered.WaitForNotification();
  ASSERT_EQ(pool.queue_depth(), 0);
  ASSERT_TRUE(pool.Submit(std::make_unique<TestTask>(&j, 1, nullptr)).ok());
  ASSERT_TRUE(pool.Submit(std::make_unique<TestTask>(&j, 2, nullptr)).ok());
  EXPECT_THAT(
      pool.Submit(std::make_unique<TestTask>(&j, 3, nullptr)),
      StatusIs(absl::StatusCode::kResourceExhausted, "inference queue full"));
  {
    std::lock_guard<std::mutex> lock(j.mu);
    ASSERT_EQ(j.dropped.size(), 1u);
    EXPECT_EQ(j.dropped[0].first, 3);
  }
  gate.open.Notify();
  WaitFinished(j, 4);
}

TEST(InferencePoolTest, ExpiredAndCancelledTasksAreDroppedNotRun) {
  FakeClock clock;
  Journal j;
  Gate gate;
  InferencePool pool({.threads = 1, .clock = &clock});
  ASSERT_TRUE(pool.Submit(std::make_unique<TestTask>(
                              &j, 0, nullptr, 1, absl::InfiniteFuture(), &gate))
                  .ok());
  ASSERT_TRUE(
      pool.Submit(std::make_unique<TestTask>(
                      &j, 1, nullptr, 1, clock.Now() + absl::Milliseconds(20)))
          .ok());
  auto cancelled = std::make_unique<TestTask>(&j, 2, nullptr);
  cancelled->cancelled_ = true;
  ASSERT_TRUE(pool.Submit(std::move(cancelled)).ok());
  ASSERT_TRUE(pool.Submit(std::make_unique<TestTask>(&j, 3, nullptr)).ok());
  clock.Advance(absl::Milliseconds(50));  // task 1's deadline passes queued
  gate.open.Notify();
  WaitFinished(j, 4);
  std::lock_guard<std::mutex> lock(j.mu);
  ASSERT_EQ(j.dropped.size(), 2u);
  EXPECT_EQ(j.dropped[0].first, 1);
  EXPECT_THAT(
      j.dropped[0].second,
      StatusIs(absl::StatusCode::kDeadlineExceeded,
               "the deadline passed after 50ms in the inference queue"));
  EXPECT_EQ(j.dropped[1].first, 2);
  EXPECT_EQ(j.dropped[1].second.code(), absl::StatusCode::kCancelled);
  EXPECT_THAT(j.batches,
              ::testing::ElementsAre(std::vector<int>{0}, std::vector<int>{3}));
}

// queue up tasks behind a blocked worker, then release it
std::vector<std::vector<int>> RunQueued(
    InferencePool::Options options,
    const std::vector<std::pair<const void*, int>>& tasks) {
  Journal j;
  Gate gate;
  options.threads = 1;
  InferencePool pool(options);
  EXPECT_TRUE(
      pool.Submit(std::make_unique<TestTask>(&j, -1, nullptr, 1,
                                             absl::InfiniteFuture(), &gate))
          .ok());
  gate.entered.WaitForNotification();
  for (size_t i = 0; i < tasks.size(); ++i) {
    EXPECT_TRUE(
        pool.Submit(std::make_unique<TestTask>(&j, static_cast<int>(i),
                                               tasks[i].first, tasks[i].second))
            .ok());
  }
  gate.open.Notify();
  WaitFinished(j, static_cast<int>(tasks.size()) + 1);
  std::lock_guard<std::mutex> lock(j.mu);
  return std::vector<std::vector<int>>(j.batches.begin() + 1, j.batches.end());
}

TEST(InferencePoolTest, BatchingOffRunsEveryTaskAlone) {
  auto batches =
      RunQueued({.batching = false}, {{kKeyA, 1}, {kKeyA, 1}, {kKeyA, 1}});
  EXPECT_THAT(batches,
              ::testing::ElementsAre(std::vector<int>{0}, std::vector<int>{1},
                                     std::vector<int>{2}));
}

TEST(InferencePoolTest, BatchingMergesQueuedTasksOfEqualKeyUpToMaxRows) {
  auto batches =
      RunQueued({.batching = true, .max_batch_rows = 4}, {{kKeyA, 1},
                                                          {kKeyB, 1},
                                                          {kKeyA, 2},
                                                          {nullptr, 1},
                                                          {kKeyA, 2},
                                                          {kKeyA, 1},
                                                          {kKeyB, 1}});
  // A: 0 (1 row) + 2 (2 rows) + 5 (1 row) = 4; 4 (2 rows) would not fit
  EXPECT_THAT(batches, ::testing::ElementsAre(
                           std::vector<int>{0, 2, 5}, std::vector<int>{1, 6},
                           std::vector<int>{3}, std::vector<int>{4}));
}

TEST(InferencePoolTest, QueueDelayWaitsForMoreCalls) {
  FakeClock clock;
  Journal j;
  j.clock = &clock;
  InferencePool pool({.threads = 1,
                      .batching = true,
                      .max_batch_rows = 3,
                      .max_queue_delay = absl::Milliseconds(300),
                      .clock = &clock});
  const absl::Time start = clock.Now();
  ASSERT_TRUE(pool.Submit(std::make_unique<TestTask>(&j, 0, kKeyA)).ok());
  clock.Advance(absl::Milliseconds(30));
  ASSERT_TRUE(pool.Submit(std::make_unique<TestTask>(&j, 1, kKeyA)).ok());
  clock.Advance(absl::Milliseconds(270));
  WaitFinished(j, 2);
  // a full batch does not wait: time stands still from here on
  ASSERT_TRUE(pool.Submit(std::make_unique<TestTask>(&j, 2, kKeyA)).ok());
  ASSERT_TRUE(pool.Submit(std::make_unique<TestTask>(&j, 3, kKeyA)).ok());
  ASSERT_TRUE(pool.Submit(std::make_unique<TestTask>(&j, 4, kKeyA)).ok());
  WaitFinished(j, 5);
  std::lock_guard<std::mutex> lock(j.mu);
  EXPECT_THAT(j.batches, ::testing::ElementsAre(std::vector<int>{0, 1},
                                                std::vector<int>{2, 3, 4}));
  // the first batch was not full: it ran when the delay expired
  EXPECT_EQ(j.run_at[0], start + absl::Milliseconds(300));
}

TEST(InferencePoolTest, ShutdownRunsWhatIsQueuedThenRefuses) {
  Journal j, probes;
  Gate gate;
  auto pool =
      std::make_unique<InferencePool>(InferencePool::Options{.threads = 1});
  ASSERT_TRUE(
      pool->Submit(std::make_unique<TestTask>(&j, 0, nullptr, 1,
                                              absl::InfiniteFuture(), &gate))
          .ok());
  ASSERT_TRUE(pool->Submit(std::make_unique<TestTask>(&j, 1, nullptr)).ok());
  // opens the gate once Shutdown has begun, which the pool shows by
  // refusing calls; every probe it took before must run too
  int probes_submitted = 0;
  std::thread releaser([&] {
    for (int id = 100;; ++id) {
      ++probes_submitted;
      if (pool->Submit(std::make_unique<TestTask>(&probes, id, nullptr))
              .code() == absl::StatusCode::kUnavailable) {
        break;
      }
      std::this_thread::yield();
    }
    gate.open.Notify();
  });
  pool->Shutdown();
  releaser.join();
  EXPECT_EQ(j.finished.load(), 2);
  EXPECT_EQ(j.batches.size(), 2u);
  EXPECT_EQ(probes.finished.load(), probes_submitted);
  EXPECT_THAT(pool->Submit(std::make_unique<TestTask>(&j, 2, nullptr)),
              StatusIs(absl::StatusCode::kUnavailable, "shutting down"));
}

TEST(InferencePoolTest, ManyThreadsManyTasksAllFinishOnce) {
  Journal j;
  {
    InferencePool pool({.threads = 4,
                        .queue_capacity = 100000,
                        .batching = true,
                        .max_batch_rows = 8});
    std::vector<std::thread> producers;
    for (int p = 0; p < 4; ++p) {
      producers.emplace_back([&, p] {
        for (int i = 0; i < 2000; ++i) {
          EXPECT_TRUE(pool.Submit(std::make_unique<TestTask>(
                                      &j, p * 2000 + i, i % 2 ? kKeyA : kKeyB))
                          .ok());
        }
      });
    }
    for (auto& t : producers) t.join();
  }
  EXPECT_EQ(j.finished.load(), 8000);
  std::vector<int> seen;
  for (const auto& b : j.batches) seen.insert(seen.end(), b.begin(), b.end());
  std::sort(seen.begin(), seen.end());
  ASSERT_EQ(seen.size(), 8000u);
  for (int i = 0; i < 8000; ++i) ASSERT_EQ(seen[i], i);
}

}  // namespace
}  // namespace vte::serving
