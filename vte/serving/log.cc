#include "vte/serving/log.h"

#include <unistd.h>

#include <algorithm>

#include "absl/strings/str_replace.h"
#include "absl/time/clock.h"

namespace vte::serving {
namespace {

bool NeedsQuotes(absl::string_view v) {
  if (v.empty()) return true;
  return v.find_first_of(" =\"\t\n\r\\") != absl::string_view::npos;
}

void AppendValue(std::string* out, absl::string_view v) {
  if (!NeedsQuotes(v)) {
    out->append(v.data(), v.size());
    return;
  }
  out->push_back('"');
  out->append(absl::StrReplaceAll(v, {{"\\", "\\\\"},
                                      {"\"", "\\\""},
                                      {"\n", "\\n"},
                                      {"\r", "\\r"},
                                      {"\t", "\\t"}}));
  out->push_back('"');
}

const char* LevelName(LogLevel level) {
  switch (level) {
    case LogLevel::kInfo:
      return "info";
    case LogLevel::kWarning:
      return "warning";
    case LogLevel::kError:
      return "error";
  }
  return "info";
}

}  // namespace

std::string FormatLogFields(absl::string_view event,
                            std::initializer_list<LogField> fields) {
  std::string line = absl::StrCat("event=");
  AppendValue(&line, event);
  for (const LogField& f : fields) {
    absl::StrAppend(&line, " ", f.key, "=");
    AppendValue(&line, f.value);
  }
  return line;
}

void Log(LogLevel level, absl::string_view event,
         std::initializer_list<LogField> fields) {
  std::string line = absl::StrCat(
      "ts=",
      absl::FormatTime("%Y-%m-%dT%H:%M:%E3SZ", absl::Now(),
                       absl::UTCTimeZone()),
      " level=", LevelName(level), " ", FormatLogFields(event, fields), "\n");
  // one write(2) per line keeps concurrent lines whole
  const char* p = line.data();
  size_t left = line.size();
  while (left > 0) {
    ssize_t n = ::write(STDERR_FILENO, p, left);
    if (n <= 0) break;
    p += n;
    left -= static_cast<size_t>(n);
  }
}

LogRateLimiter::LogRateLimiter(int per_second, const Clock* clock)
    : clock_(clock),
      per_second_(std::max(1, per_second)),
      tokens_(per_second_),
      last_refill_(clock_->Now()) {}

bool LogRateLimiter::Allow(int64_t* suppressed_since_last) {
  std::lock_guard<std::mutex> lock(mu_);
  const absl::Time now = clock_->Now();
  tokens_ = std::min(
      per_second_,
      tokens_ + absl::ToDoubleSeconds(now - last_refill_) * per_second_);
  last_refill_ = now;
  if (tokens_ < 1.0) {
    ++suppressed_;
    return false;
  }
  tokens_ -= 1.0;
  *suppressed_since_last = suppressed_;
  suppressed_ = 0;
  return true;
}

}  // namespace vte::serving
