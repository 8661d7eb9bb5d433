// The inference worker pool: a bounded queue of calls and the threads that
// run them, with optional dynamic batching.
//
// gRPC reaction threads only Submit; a worker picks the call up, runs it and
// the call finishes itself (calls the reactor's Finish). A full queue sheds
// the call at once with RESOURCE_EXHAUSTED. A call whose deadline passed or
// whose client went away while it waited is dropped with DEADLINE_EXCEEDED
// or CANCELLED instead of being run.
//
// Batching: a task with a batch key may be merged with the queued tasks of
// equal key (same model version, same RPC, same mode), up to
// `max_batch_rows` rows, into one Run. With a zero `max_queue_delay` only
// tasks already queued are merged: no call ever waits for a batch, and
// batches form exactly when the workers fall behind. A positive delay lets
// the first task of a batch wait up to that long for more.
//
// Time (queueing, the queue delay, deadlines) is read from `clock`.
//
// Thread-safe.
#ifndef VTE_SERVING_INFERENCE_POOL_H_
#define VTE_SERVING_INFERENCE_POOL_H_

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "absl/time/time.h"
#include "absl/types/span.h"
#include "vte/serving/clock.h"
#include "vte/serving/metrics.h"

namespace vte::serving {

class InferencePool {
 public:
  struct Options {
    int threads = 2;
    int queue_capacity = 256;
    bool batching = false;
    int64_t max_batch_rows = 64;
    absl::Duration max_queue_delay = absl::ZeroDuration();
    ServingMetrics* metrics = nullptr;   // optional; must outlive the pool
    const Clock* clock = Clock::Real();  // must outlive the pool
  };

  // Tasks with equal keys (non-null owner) may run together.
  struct BatchKey {
    const void* owner = nullptr;  // e.g. the Bundle
    int kind = 0;                 // e.g. the RPC and its mode
    bool operator==(const BatchKey& o) const {
      return owner == o.owner && kind == o.kind;
    }
  };

  class Task {
   public:
    virtual ~Task() = default;
    virtual BatchKey batch_key() const { return {}; }
    // Rows this task adds to a batch (states for Act, trajectories for Embed).
    virtual int64_t batch_rows() const { return 1; }
    virtual absl::Time deadline() const { return absl::InfiniteFuture(); }
    virtual bool cancelled() const { return false; }
    // Runs `batch`: this task first, then tasks of equal batch key (hence
    // the same dynamic type). Must finish every task of the batch.
    virtual void Run(absl::Span<Task* const> batch) = 0;
    // The task will not run; finish it with `status`.
    virtual void Drop(const absl::Status& status) = 0;

   private:
    friend class InferencePool;
    absl::Time enqueued_;
  };

  explicit InferencePool(Options options);
  // Shutdown().
  ~InferencePool();
  InferencePool(const InferencePool&) = delete;
  InferencePool& operator=(const InferencePool&) = delete;

  // Queues `task`. When the queue is full (ResourceExhausted) or the pool is
  // shut down (Unavailable) the task is dropped with that status at once,
  // on the caller's thread, and the status is returned.
  absl::Status Submit(std::unique_ptr<Task> task);

  // Stops accepting, runs what is queued, joins the workers. Idempotent.
  void Shutdown();

  int64_t queue_depth() const;

 private:
  void WorkerMain();
  // Moves tasks of `key` from the queue into `batch` while they fit.
  void CollectLocked(const BatchKey& key, int64_t* rows,
                     std::vector<std::unique_ptr<Task>>* batch);

  const Options options_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::unique_ptr<Task>> queue_;  // guarded by mu_
  bool stopping_ = false;                    // guarded by mu_
  std::vector<std::thread> workers_;
};

}  // namespace vte::serving

#endif  // VTE_SERVING_INFERENCE_POOL_H_
