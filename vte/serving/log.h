// Structured logs: one line per event on stderr, in logfmt
// (`ts=... level=info event=model_loaded model=hopper version=3 ms=41`), so
// that log shippers and grep both read them. Lines are written whole (one
// write per line), so concurrent threads never interleave within a line.
#ifndef VTE_SERVING_LOG_H_
#define VTE_SERVING_LOG_H_

#include <cstdint>
#include <initializer_list>
#include <mutex>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "vte/serving/clock.h"

namespace vte::serving {

enum class LogLevel { kInfo, kWarning, kError };

// One key=value pair; the value is quoted when it holds spaces, quotes or '='.
struct LogField {
  LogField(absl::string_view k, const absl::AlphaNum& v)
      : key(k), value(v.Piece()) {}
  absl::string_view key;
  std::string value;
};

// Writes `ts=<UTC, ms> level=<level> event=<event> <fields...>` to stderr.
void Log(LogLevel level, absl::string_view event,
         std::initializer_list<LogField> fields = {});

// Formats the line Log writes (without the timestamp), for tests.
std::string FormatLogFields(absl::string_view event,
                            std::initializer_list<LogField> fields);

// Lets through at most `per_second` events per second (a token bucket with a
// burst of `per_second`, refilled as `clock` moves); thread-safe. Allow()
// also reports how many events were refused since the last one allowed, so
// the next logged line can say "suppressed=N". `clock` must outlive the
// limiter.
class LogRateLimiter {
 public:
  explicit LogRateLimiter(int per_second, const Clock* clock = Clock::Real());
  bool Allow(int64_t* suppressed_since_last);

 private:
  std::mutex mu_;
  const Clock* const clock_;
  double per_second_;
  double tokens_;
  absl::Time last_refill_;
  int64_t suppressed_ = 0;
};

}  // namespace vte::serving

#endif  // VTE_SERVING_LOG_H_
