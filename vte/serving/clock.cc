#include "vte/serving/clock.h"

#include "absl/time/clock.h"

namespace vte::serving {
namespace {

class RealClock final : public Clock {
 public:
  absl::Time Now() const override { return absl::Now(); }
  void WaitUntil(std::condition_variable& cv,
                 std::unique_lock<std::mutex>& lock,
                 absl::Time deadline) const override {
    // a relative wait: steady, unlike a system_clock time point
    cv.wait_for(lock, absl::ToChronoNanoseconds(deadline - absl::Now()));
  }
};

}  // namespace

const Clock* Clock::Real() {
  // (stateless, so its destruction at exit cannot matter)
  static const RealClock clock;
  return &clock;
}

}  // namespace vte::serving
