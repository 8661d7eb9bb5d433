// Reads a Prometheus text exposition over HTTP (vte-server's /metrics), so
// the serving benchmark can difference the server's own per-stage
// histograms (queue wait, inference, request) across a measured window.
#ifndef VTE_BENCH_METRICS_SCRAPE_H_
#define VTE_BENCH_METRICS_SCRAPE_H_

#include <map>
#include <string>

#include "absl/status/statusor.h"

namespace vte::bench {

// Series (the sample line up to its value, e.g.
// `vte_queue_wait_seconds_sum`, `vte_requests_total{code="OK",...}`) to value.
using MetricSamples = std::map<std::string, double>;

// GET http://127.0.0.1:<port>/metrics, parsed (comments skipped).
absl::StatusOr<MetricSamples> ScrapeMetrics(int port);

// The sum over series called `name` whose labels include every one of
// `labels` (each written as in the exposition: `method="Act"`); 0 if none.
double SumOf(const MetricSamples& samples, const std::string& name,
             const std::vector<std::string>& labels = {});

}  // namespace vte::bench

#endif  // VTE_BENCH_METRICS_SCRAPE_H_
