#include "vte/util/progress.h"

#include <unistd.h>

#include <cstdio>

#include "absl/strings/str_format.h"

namespace vte {

std::string HumanDuration(absl::Duration d) {
  const int64_t s = absl::ToInt64Seconds(d);
  if (s >= 3600) return absl::StrFormat("%dh%02dm", s / 3600, (s % 3600) / 60);
  if (s >= 60) return absl::StrFormat("%dm%02ds", s / 60, s % 60);
  return absl::StrFormat("%ds", s);
}

ProgressLine::ProgressLine(std::string label, int64_t total, int64_t start,
                           absl::Duration interval)
    : label_(std::move(label)),
      total_(total),
      start_(start),
      done_(start),
      interval_(interval),
      started_(absl::Now()),
      last_print_(absl::InfinitePast()),
      tty_(::isatty(STDERR_FILENO) != 0) {}

double ProgressLine::rate() const {
  const double secs = absl::ToDoubleSeconds(absl::Now() - started_);
  return secs > 0 ? static_cast<double>(done_ - start_) / secs : 0.0;
}

std::string ProgressLine::Format(int64_t done, const std::string& tail) const {
  const double r = rate();
  std::string eta = "?";
  if (r > 0 && total_ > done) {
    eta = HumanDuration(absl::Seconds(static_cast<double>(total_ - done) / r));
  } else if (total_ <= done) {
    eta = "0s";
  }
  const double pct =
      total_ > 0 ? 100.0 * static_cast<double>(done) / total_ : 100.0;
  return absl::StrFormat("[%s] %d/%d (%.1f%%) %.1f/s elapsed %s ETA %s%s%s",
                         label_, done, total_, pct, r,
                         HumanDuration(absl::Now() - started_), eta,
                         tail.empty() ? "" : " | ", tail);
}

void ProgressLine::Update(int64_t done, const std::string& tail, bool force) {
  done_ = done;
  const absl::Time now = absl::Now();
  if (!force && now - last_print_ < interval_) return;
  last_print_ = now;
  const std::string line = Format(done, tail);
  if (tty_) {
    std::fprintf(stderr, "\r\033[K%s", line.c_str());
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
}

void ProgressLine::Finish(const std::string& tail) {
  const std::string line = Format(done_, tail);
  std::fprintf(stderr, tty_ ? "\r\033[K%s\n" : "%s\n", line.c_str());
  std::fflush(stderr);
}

}  // namespace vte
