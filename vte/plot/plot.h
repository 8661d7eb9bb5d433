// Minimal SVG charts (line plots, scatter plots, heat maps, histograms) so
// that training curves and embedding maps can be looked at without any
// plotting package.
//
// The charts use "nice" axis ticks (1, 2 or 5 x 10^k), the colour-blind safe
// Okabe-Ito palette (series 9 and later reuse it with dashes), a legend when
// any series has a name, and a viridis scale for heat maps. Non-finite values
// are skipped; empty or degenerate inputs give a valid chart saying "no data"
// or a padded axis, never NaN in the SVG. All text is XML-escaped.
#ifndef VTE_PLOT_PLOT_H_
#define VTE_PLOT_PLOT_H_

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"

namespace vte {

struct Series {
  std::string name;
  std::vector<double> x;  // empty = 0, 1, 2, ... (the index of y)
  std::vector<double> y;
  std::vector<double> y_err;  // optional: a shaded +- band (size of y)
};

struct ChartOptions {
  std::string title;
  std::string x_label;
  std::string y_label;
  int width = 720;
  int height = 440;
  // Horizontal reference lines (e.g. the paper's returns), with labels.
  std::vector<std::pair<double, std::string>> h_lines;
  // Fixes an end of the y axis (x-y charts); unset ends fit the data.
  std::optional<double> y_min;
  std::optional<double> y_max;
};

// Lines through the points of each series.
std::string LinePlotSvg(const std::vector<Series>& series,
                        const ChartOptions& opt);
// Points only (y_err ignored); each series gets its own marker shape.
std::string ScatterPlotSvg(const std::vector<Series>& series,
                           const ChartOptions& opt);
// A matrix of values with row/column labels and the value in each cell,
// coloured on a viridis scale from the smallest to the largest finite value.
// Ragged rows and missing labels are allowed; missing or non-finite cells are
// drawn grey and empty.
std::string HeatMapSvg(const std::vector<std::vector<double>>& values,
                       const std::vector<std::string>& row_labels,
                       const std::vector<std::string>& col_labels,
                       const ChartOptions& opt);
// Histograms of several samples over shared bins: the sample of each series
// is its `y` (or its `x` when `y` is empty). `bins` <= 0 picks Sturges' rule.
// The y axis counts values ("count" unless opt.y_label says otherwise).
std::string HistogramSvg(const std::vector<Series>& samples, int bins,
                         const ChartOptions& opt);

// Writes atomically (see WriteFileAtomically).
absl::Status WriteSvg(const std::string& path, const std::string& svg);

}  // namespace vte

#endif  // VTE_PLOT_PLOT_H_
