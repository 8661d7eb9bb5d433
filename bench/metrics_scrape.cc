#include "bench/metrics_scrape.h"

#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "vte/util/http_get.h"

namespace vte::bench {

absl::StatusOr<MetricSamples> ScrapeMetrics(int port) {
  auto text = HttpGet(port, "/metrics");
  if (!text.ok()) return text.status();
  MetricSamples samples;
  for (absl::string_view line : absl::StrSplit(*text, '\n')) {
    if (line.empty() || line[0] == '#') continue;
    const size_t space = line.rfind(' ');
    if (space == absl::string_view::npos) continue;
    double value = 0;
    if (!absl::SimpleAtod(line.substr(space + 1), &value)) continue;
    samples[std::string(line.substr(0, space))] = value;
  }
  return samples;
}

double SumOf(const MetricSamples& samples, const std::string& name,
             const std::vector<std::string>& labels) {
  double sum = 0;
  for (const auto& [series, value] : samples) {
    absl::string_view rest = series;
    if (!absl::ConsumePrefix(&rest, name)) continue;
    if (!rest.empty() && rest[0] != '{') continue;  // a longer name
    bool match = true;
    for (const std::string& l : labels) match &= rest.find(l) != rest.npos;
    if (match) sum += value;
  }
  return sum;
}

}  // namespace vte::bench
