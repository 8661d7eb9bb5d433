#include "vte/report/perturbation_report.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "vte/plot/plot.h"
#include "vte/util/file_util.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

// Change of one metric against the level's unshifted cell, by dimension;
// a series per (level, shift).
std::string ChangePlot(const PerturbationResult& r,
                       const std::vector<std::string>& levels,
                       const std::vector<double>& shifts, int metric,
                       const ChartOptions& opt) {
  auto value = [metric](const PerturbationCell& c) {
    return metric == 0   ? c.return_mean
           : metric == 1 ? c.speed_mean
                         : c.pitch_mean;
  };
  std::vector<Series> series;
  for (int l = 0; l < r.levels; ++l) {
    const PerturbationCell* base = r.Find(l, -1, 0);
    for (double s : shifts) {
      Series line;
      line.name = absl::StrFormat("%s %+g sd", levels[l], s);
      for (int d = 0; d < r.dims; ++d) {
        const PerturbationCell* c = r.Find(l, d, s);
        line.x.push_back(d);
        line.y.push_back(c && base ? value(*c) - value(*base) : 0.0);
      }
      series.push_back(std::move(line));
    }
  }
  return LinePlotSvg(series, opt);
}

}  // namespace

absl::Status WritePerturbationPlots(const std::string& out_dir,
                                    const std::string& env_id,
                                    const PerturbationResult& result,
                                    const std::vector<std::string>& levels,
                                    const std::vector<double>& shifts) {
  const char* names[] = {"return", "speed", "pitch"};
  const char* labels[] = {"change in return", "change in forward speed (m/s)",
                          "change in torso pitch (rad)"};
  for (int metric = 0; metric < 3; ++metric) {
    ChartOptions opt;
    opt.title = absl::StrFormat("%s: %s when one embedding dimension moves",
                                env_id, labels[metric]);
    opt.x_label = "embedding dimension";
    opt.y_label = labels[metric];
    opt.h_lines = {{0.0, ""}};
    const std::string path =
        absl::StrCat(out_dir, "/perturbation_", names[metric], ".svg");
    VTE_RETURN_IF_ERROR(
        WriteSvg(path, ChangePlot(result, levels, shifts, metric, opt)));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> WritePerturbationReport(
    const std::string& out_dir, const std::string& env_id,
    const PerturbationResult& result, const std::vector<std::string>& levels,
    const std::vector<double>& shifts, const std::string& heading) {
  VTE_RETURN_IF_ERROR(MakeDirectories(out_dir));
  VTE_RETURN_IF_ERROR(
      WritePerturbationCsv(out_dir + "/perturbation.csv", result));
  std::string md = PerturbationMarkdown(result, levels, heading);
  VTE_RETURN_IF_ERROR(WriteFileAtomically(out_dir + "/perturbation.md", md));
  VTE_RETURN_IF_ERROR(
      WritePerturbationPlots(out_dir, env_id, result, levels, shifts));
  return md;
}

}  // namespace vte
