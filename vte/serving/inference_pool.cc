#include "vte/serving/inference_pool.h"

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"
#include "vte/util/spare_cores.h"

namespace vte::serving {

InferencePool::InferencePool(Options options) : options_(std::move(options)) {
  const int threads = std::max(1, options_.threads);
  workers_.reserve(threads);
  for (int i = 0; i < threads; ++i)
    workers_.emplace_back([this] { WorkerMain(); });
}

InferencePool::~InferencePool() { Shutdown(); }

absl::Status InferencePool::Submit(std::unique_ptr<Task> task) {
  absl::Status refused;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_) {
      refused = absl::UnavailableError("the server is shutting down");
    } else if (static_cast<int>(queue_.size()) >= options_.queue_capacity) {
      refused = absl::ResourceExhaustedError(absl::StrCat(
          "inference queue full (", queue_.size(),
          " calls waiting, server limit queue_size); retry with back-off"));
    } else {
      task->enqueued_ = options_.clock->Now();
      queue_.push_back(std::move(task));
      if (options_.metrics) options_.metrics->SetQueueDepth(queue_.size());
    }
  }
  if (!refused.ok()) {
    task->Drop(refused);
    return refused;
  }
  cv_.notify_one();
  return absl::OkStatus();
}

void InferencePool::Shutdown() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  for (std::thread& t : workers_) {
    if (t.joinable()) t.join();
  }
}

int64_t InferencePool::queue_depth() const {
  std::lock_guard<std::mutex> lock(mu_);
  return queue_.size();
}

void InferencePool::CollectLocked(const BatchKey& key, int64_t* rows,
                                  std::vector<std::unique_ptr<Task>>* batch) {
  for (auto it = queue_.begin();
       it != queue_.end() && *rows < options_.max_batch_rows;) {
    if ((*it)->batch_key() == key &&
        *rows + (*it)->batch_rows() <= options_.max_batch_rows) {
      *rows += (*it)->batch_rows();
      batch->push_back(std::move(*it));
      it = queue_.erase(it);
    } else {
      ++it;
    }
  }
}

void InferencePool::WorkerMain() {
  std::vector<std::unique_ptr<Task>> batch;
  std::vector<Task*> runnable;
  while (true) {
    batch.clear();
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping and drained
      batch.push_back(std::move(queue_.front()));
      queue_.pop_front();
      const BatchKey key = batch.front()->batch_key();
      if (options_.batching && key.owner != nullptr) {
        int64_t rows = batch.front()->batch_rows();
        CollectLocked(key, &rows, &batch);
        // optionally wait for more calls of this kind
        const absl::Time until =
            batch.front()->enqueued_ + options_.max_queue_delay;
        while (rows < options_.max_batch_rows && !stopping_ &&
               options_.clock->Now() < until) {
          options_.clock->WaitUntil(cv_, lock, until);
          CollectLocked(key, &rows, &batch);
        }
      }
      if (options_.metrics) options_.metrics->SetQueueDepth(queue_.size());
      // wake another worker if work remains (notify_one may have gone to us)
      if (!queue_.empty()) cv_.notify_one();
    }

    // drop what expired or was abandoned while it waited
    const absl::Time now = options_.clock->Now();
    runnable.clear();
    for (auto& task : batch) {
      if (options_.metrics)
        options_.metrics->RecordQueueWait(now - task->enqueued_);
      if (now >= task->deadline()) {
        task->Drop(absl::DeadlineExceededError(
            absl::StrCat("the deadline passed after ",
                         absl::FormatDuration(absl::Trunc(
                             now - task->enqueued_, absl::Microseconds(1))),
                         " in the inference queue")));
      } else if (task->cancelled()) {
        task->Drop(
            absl::CancelledError("the call was cancelled while it waited"));
      } else {
        runnable.push_back(task.get());
      }
    }
    if (!runnable.empty()) {
      // a running call holds a core; a lone one may borrow the other
      // (vte/util/spare_cores.h)
      SpareCores::Busy busy;
      runnable.front()->Run(runnable);
    }
  }
}

}  // namespace vte::serving
