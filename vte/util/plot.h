// Minimal SVG charts (line plots, scatter plots, heat maps) so that training
// curves and embedding maps can be looked at without any plotting package.
#ifndef VTE_UTIL_PLOT_H_
#define VTE_UTIL_PLOT_H_

#include <string>
#include <vector>

#include "absl/status/status.h"

namespace vte {

struct Series {
  std::string name;
  std::vector<double> x;
  std::vector<double> y;
  std::vector<double> y_err;  // optional: a shaded +- band
};

struct ChartOptions {
  std::string title;
  std::string x_label;
  std::string y_label;
  int width = 720;
  int height = 440;
  // Horizontal reference lines (e.g. the paper's returns), with labels.
  std::vector<std::pair<double, std::string>> h_lines;
};

// Lines through the points of each series.
std::string LinePlotSvg(const std::vector<Series>& series, const ChartOptions& opt);
// Points only (y_err ignored).
std::string ScatterPlotSvg(const std::vector<Series>& series, const ChartOptions& opt);
// A matrix of values with row/column labels and the value in each cell.
std::string HeatMapSvg(const std::vector<std::vector<double>>& values,
                       const std::vector<std::string>& row_labels,
                       const std::vector<std::string>& col_labels,
                       const ChartOptions& opt);
// Histograms of several samples over shared bins.
std::string HistogramSvg(const std::vector<Series>& samples, int bins,
                         const ChartOptions& opt);

absl::Status WriteSvg(const std::string& path, const std::string& svg);

}  // namespace vte

#endif  // VTE_UTIL_PLOT_H_
