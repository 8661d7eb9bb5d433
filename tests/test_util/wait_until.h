// Awaiting a condition instead of sleeping a fixed time: the condition is
// polled until it holds or a deadline passes, so a test runs as fast as the
// code under test allows and stays bounded on a loaded machine.
#ifndef VTE_TESTS_TEST_UTIL_WAIT_UNTIL_H_
#define VTE_TESTS_TEST_UTIL_WAIT_UNTIL_H_

#include <algorithm>

#include "absl/functional/function_ref.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"

namespace vte::testing {

// Calls `condition` on the calling thread until it returns true or `timeout`
// has passed, and returns whether it held. It is called at least once and
// once more at the deadline; between calls the wait starts at 1 ms and
// doubles up to `max_poll`.
inline bool WaitUntil(absl::FunctionRef<bool()> condition,
                      absl::Duration timeout,
                      absl::Duration max_poll = absl::Milliseconds(20)) {
  const absl::Time deadline = absl::Now() + timeout;
  absl::Duration poll = absl::Milliseconds(1);
  while (true) {
    if (condition()) return true;
    const absl::Time now = absl::Now();
    if (now >= deadline) return false;
    absl::SleepFor(std::min(poll, deadline - now));
    poll = std::min(2 * poll, max_poll);
  }
}

}  // namespace vte::testing

#endif  // VTE_TESTS_TEST_UTIL_WAIT_UNTIL_H_
