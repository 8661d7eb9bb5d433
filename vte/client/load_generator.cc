#include "vte/client/load_generator.h"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <memory>
#include <mutex>

#include "absl/strings/str_format.h"
#include "absl/time/clock.h"

namespace vte::client {
namespace {

const char* CodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FAILED_PRECONDITION";
    case grpc::StatusCode::INTERNAL:
      return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    default:
      return "OTHER";
  }
}

struct Slot {
  std::unique_ptr<grpc::ClientContext> context;
  absl::Time started;
  std::vector<double> latencies_us;
  int64_t calls = 0, errors = 0, completions = 0;
  std::map<std::string, int64_t> errors_by_code;
  std::string first_error;
};

}  // namespace

double LoadReport::Percentile(double q) const {
  if (latencies_us.empty()) return 0.0;
  size_t rank = static_cast<size_t>(std::ceil(q / 100.0 * latencies_us.size()));
  rank = std::clamp<size_t>(rank, 1, latencies_us.size());
  return latencies_us[rank - 1];
}

LoadReport RunClosedLoop(const LoadOptions& options, const AsyncCall& call) {
  const int n = std::max(1, options.concurrency);
  std::vector<Slot> slots(n);
  std::mutex mu;
  std::condition_variable cv;
  int running = n;
  const absl::Time start = absl::Now();
  const absl::Time measure_from = start + options.warmup;
  const absl::Time end = measure_from + options.duration;

  // each completion records itself and issues the slot's next call
  std::function<void(int)> issue = [&](int i) {
    Slot& s = slots[i];
    s.context = std::make_unique<grpc::ClientContext>();
    s.context->set_deadline(absl::ToChronoTime(absl::Now() + options.timeout));
    s.started = absl::Now();
    call(i, s.context.get(), [&, i](grpc::Status status) {
      Slot& slot = slots[i];
      const absl::Time now = absl::Now();
      if (now >= measure_from && now <= end) ++slot.completions;
      if (slot.started >= measure_from && now <= end) {
        ++slot.calls;
        if (status.ok()) {
          slot.latencies_us.push_back(
              absl::ToDoubleMicroseconds(now - slot.started));
        } else {
          ++slot.errors;
          ++slot.errors_by_code[CodeName(status.error_code())];
          if (slot.first_error.empty())
            slot.first_error = status.error_message();
        }
      }
      if (now < end) {
        issue(i);
        return;
      }
      std::lock_guard<std::mutex> lock(mu);
      if (--running == 0) cv.notify_all();
    });
  };
  for (int i = 0; i < n; ++i) issue(i);
  {
    std::unique_lock<std::mutex> lock(mu);
    cv.wait(lock, [&] { return running == 0; });
  }

  LoadReport report;
  report.seconds = absl::ToDoubleSeconds(options.duration);
  for (Slot& s : slots) {
    report.calls += s.calls;
    report.completions += s.completions;
    report.errors += s.errors;
    for (const auto& [code, count] : s.errors_by_code)
      report.errors_by_code[code] += count;
    if (report.first_error.empty()) report.first_error = s.first_error;
    report.latencies_us.insert(report.latencies_us.end(),
                               s.latencies_us.begin(), s.latencies_us.end());
  }
  std::sort(report.latencies_us.begin(), report.latencies_us.end());
  return report;
}

std::string FormatReport(const LoadReport& r) {
  std::string s = absl::StrFormat(
      "calls %d in %.1f s: %.0f calls/s  p50 %.3f ms  p90 %.3f ms  p99 %.3f ms "
      " "
      "p99.9 %.3f ms  errors %d",
      r.calls, r.seconds, r.calls_per_second(), r.Percentile(50) / 1e3,
      r.Percentile(90) / 1e3, r.Percentile(99) / 1e3, r.Percentile(99.9) / 1e3,
      r.errors);
  for (const auto& [code, count] : r.errors_by_code) {
    absl::StrAppendFormat(&s, " %s=%d", code, count);
  }
  if (!r.first_error.empty())
    absl::StrAppendFormat(&s, " (first: %s)", r.first_error);
  return s;
}

}  // namespace vte::client
