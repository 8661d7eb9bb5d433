// A serving Clock that moves only when the test says so. Advance wakes
// every WaitUntil in progress, which returns if its deadline passed (and
// otherwise waits on), so code waiting for a time the test moves to goes
// on at once, and nothing waits in real time for a fake deadline.
//
// Thread-safe. The condition variables and mutexes passed to WaitUntil
// must outlive the Advance calls made while they wait.
#ifndef TESTS_SERVING_FAKE_CLOCK_H_
#define TESTS_SERVING_FAKE_CLOCK_H_

#include <algorithm>
#include <condition_variable>
#include <mutex>
#include <utility>
#include <vector>

#include "absl/time/time.h"
#include "vte/serving/clock.h"

namespace vte::serving {

class FakeClock final : public Clock {
 public:
  explicit FakeClock(absl::Time start = absl::FromUnixSeconds(1700000000))
      : now_(start) {}

  absl::Time Now() const override {
    std::lock_guard<std::mutex> lock(mu_);
    return now_;
  }

  void WaitUntil(std::condition_variable& cv,
                 std::unique_lock<std::mutex>& lock,
                 absl::Time deadline) const override {
    const Waiter me{&cv, lock.mutex()};
    {
      // (registered under mu_ with the check, so an Advance after the
      // check sees this waiter)
      std::lock_guard<std::mutex> guard(mu_);
      if (now_ >= deadline) return;
      waiters_.push_back(me);
    }
    cv.wait(lock);
    std::lock_guard<std::mutex> guard(mu_);
    waiters_.erase(std::find(waiters_.begin(), waiters_.end(), me));
  }

  void Advance(absl::Duration d) {
    std::vector<Waiter> waiting;
    {
      std::lock_guard<std::mutex> lock(mu_);
      now_ += d;
      waiting = waiters_;
    }
    // a waiter holds its mutex from its check until cv.wait releases it,
    // so taking the mutex here means the notify cannot be missed
    for (const Waiter& w : waiting) {
      std::lock_guard<std::mutex> lock(*w.mu);
      w.cv->notify_all();
    }
  }

 private:
  struct Waiter {
    std::condition_variable* cv;
    std::mutex* mu;
    bool operator==(const Waiter& o) const { return cv == o.cv && mu == o.mu; }
  };

  mutable std::mutex mu_;
  absl::Time now_;                       // guarded by mu_
  mutable std::vector<Waiter> waiters_;  // guarded by mu_
};

}  // namespace vte::serving

#endif  // TESTS_SERVING_FAKE_CLOCK_H_
