// The time source of the serving components that measure time or wait for
// it (the inference pool's queue delay and deadlines, the log rate
// limiter), so that a test can move time by hand instead of sleeping.
//
// Thread-safe: Now and WaitUntil may be called from any thread.
#ifndef VTE_SERVING_CLOCK_H_
#define VTE_SERVING_CLOCK_H_

#include <condition_variable>
#include <mutex>

#include "absl/time/time.h"

namespace vte::serving {

class Clock {
 public:
  virtual ~Clock() = default;

  virtual absl::Time Now() const = 0;

  // Waits on `cv` until it is notified or this clock reaches `deadline`;
  // may also return spuriously, so callers re-check their condition.
  // `lock` holds the mutex `cv` waits with, on entry and on return.
  virtual void WaitUntil(std::condition_variable& cv,
                         std::unique_lock<std::mutex>& lock,
                         absl::Time deadline) const = 0;

  // absl::Now and a timed condition wait; lives as long as the process.
  static const Clock* Real();
};

}  // namespace vte::serving

#endif  // VTE_SERVING_CLOCK_H_
