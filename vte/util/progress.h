// A progress line for long work: done/total, rate, ETA and a free-form tail,
// redrawn in place on a terminal and printed as plain lines otherwise (logs).
#ifndef VTE_UTIL_PROGRESS_H_
#define VTE_UTIL_PROGRESS_H_

#include <cstdint>
#include <string>

#include "absl/time/clock.h"
#include "absl/time/time.h"

namespace vte {

class ProgressLine {
 public:
  // `start` lets a resumed job count from where it stopped (the rate only
  // counts work done in this process).
  ProgressLine(std::string label, int64_t total, int64_t start = 0,
               absl::Duration interval = absl::Seconds(2));

  // Prints if `interval` has passed since the last print (or `force`).
  void Update(int64_t done, const std::string& tail = "", bool force = false);
  // Prints the final line and a newline.
  void Finish(const std::string& tail = "");

  double rate() const;  // units per second in this process

 private:
  std::string Format(int64_t done, const std::string& tail) const;

  std::string label_;
  int64_t total_;
  int64_t start_;
  int64_t done_;
  absl::Duration interval_;
  absl::Time started_;
  absl::Time last_print_;
  bool tty_;
};

// "1h02m", "3m04s", "12s".
std::string HumanDuration(absl::Duration d);

}  // namespace vte

#endif  // VTE_UTIL_PROGRESS_H_
