#include "vte/plot/plot.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "vte/util/file_util.h"

namespace vte {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

int CountOf(const std::string& haystack, const std::string& needle) {
  int n = 0;
  for (size_t p = haystack.find(needle); p != std::string::npos;
       p = haystack.find(needle, p + needle.size())) {
    ++n;
  }
  return n;
}

// The contents of every <text> whose class attribute is exactly `cls`.
std::vector<std::string> TextsOfClass(const std::string& svg,
                                      const std::string& cls) {
  std::vector<std::string> out;
  const std::string key = absl::StrCat("class=\"", cls, "\"");
  for (size_t p = svg.find(key); p != std::string::npos;
       p = svg.find(key, p + 1)) {
    const size_t open = svg.find('>', p);
    const size_t close = svg.find("</text>", open);
    if (open == std::string::npos || close == std::string::npos) break;
    out.push_back(svg.substr(open + 1, close - open - 1));
  }
  return out;
}

bool HavePython() {
  return std::system(
             "python3 -c 'import xml.etree.ElementTree' >/dev/null 2>&1") == 0;
}

// Parses each SVG with Python's XML parser (one process for all of them).
void ExpectWellFormed(const std::vector<std::string>& svgs) {
  std::vector<std::string> paths;
  for (size_t i = 0; i < svgs.size(); ++i) {
    const std::string path = absl::StrCat(testing::TempDir(), "/plot_test_",
                                          ::getpid(), "_", i, ".svg");
    ASSERT_TRUE(WriteSvg(path, svgs[i]).ok());
    paths.push_back(path);
  }
  const std::string cmd = absl::StrCat(
      "python3 -c \"import sys, xml.etree.ElementTree as E\n"
      "bad = 0\n"
      "for p in sys.argv[1:]:\n"
      "    try:\n"
      "        r = E.parse(p).getroot()\n"
      "        assert r.tag == '{http://www.w3.org/2000/svg}svg', r.tag\n"
      "    except Exception as e:\n"
      "        print(p, e); bad = 1\n"
      "sys.exit(bad)\" ",
      absl::StrJoin(paths, " "));
  EXPECT_EQ(std::system(cmd.c_str()), 0) << "some SVG is not well-formed XML";
  for (const std::string& p : paths) std::remove(p.c_str());
}

void ExpectNoNonFinite(const std::string& svg) {
  const std::string lower = absl::AsciiStrToLower(svg);
  EXPECT_THAT(lower, Not(HasSubstr("nan"))) << svg;
  EXPECT_THAT(lower, Not(HasSubstr("inf"))) << svg;
}

// Whether the labels are consecutive multiples of one 1/2/5 x 10^k step.
void ExpectNiceTicks(const std::vector<std::string>& labels) {
  ASSERT_GE(labels.size(), 2u);
  std::vector<double> v;
  double abs_max = 0;
  for (const std::string& l : labels) {
    double x;
    ASSERT_TRUE(absl::SimpleAtod(l, &x)) << "tick label '" << l << "'";
    v.push_back(x);
    abs_max = std::max(abs_max, std::abs(x));
  }
  const double raw_step = v[1] - v[0];
  ASSERT_GT(raw_step, 0);
  // the labels are decimal: allow for their rounding to a double
  const double tol = 1e-6 + 1e-12 * abs_max / raw_step;
  const double mag = std::pow(10.0, std::floor(std::log10(raw_step) + 1e-9));
  const double m = std::round(raw_step / mag);
  EXPECT_TRUE(m == 1 || m == 2 || m == 5 || m == 10) << "step " << raw_step;
  EXPECT_NEAR(raw_step / mag, m, tol) << "step " << raw_step;
  const double step = m * mag;
  for (size_t i = 0; i < v.size(); ++i) {
    EXPECT_NEAR(v[i] / step, std::round(v[i] / step), tol) << labels[i];
    if (i > 0) {
      EXPECT_NEAR((v[i] - v[i - 1]) / step, 1.0, tol) << labels[i];
    }
  }
}

std::vector<Series> ThreeCurves() {
  std::vector<Series> s(3);
  s[0].name = "SAC";
  s[1].name = "TD3";
  s[2].name = "random";
  for (int i = 0; i <= 50; ++i) {
    const double t = i * 20000.0;
    s[0].x.push_back(t);
    s[0].y.push_back(3000 * (1 - std::exp(-i / 15.0)));
    s[0].y_err.push_back(200 + 3 * i);
    s[1].x.push_back(t);
    s[1].y.push_back(2500 * (1 - std::exp(-i / 20.0)));
    s[2].x.push_back(t);
    s[2].y.push_back(-50 + 10 * std::sin(i));
  }
  return s;
}

TEST(PlotTest, LinePlotHasOneLinePerSeriesAndALegend) {
  ChartOptions opt;
  opt.title = "Hopper-v4";
  opt.x_label = "environment steps";
  opt.y_label = "return";
  opt.h_lines = {{3234.3, "paper"}};
  const std::string svg = LinePlotSvg(ThreeCurves(), opt);
  EXPECT_EQ(CountOf(svg, "<path class=\"line\""), 3);
  EXPECT_EQ(CountOf(svg, "<path class=\"band\""), 1);
  EXPECT_THAT(TextsOfClass(svg, "legend-label"),
              ::testing::ElementsAre("SAC", "TD3", "random"));
  EXPECT_THAT(TextsOfClass(svg, "h-line-label"),
              ::testing::ElementsAre("paper"));
  EXPECT_THAT(TextsOfClass(svg, "title"), ::testing::ElementsAre("Hopper-v4"));
  // three distinct colours
  EXPECT_THAT(svg, HasSubstr("#0072B2"));
  EXPECT_THAT(svg, HasSubstr("#E69F00"));
  EXPECT_THAT(svg, HasSubstr("#009E73"));
  ExpectNiceTicks(TextsOfClass(svg, "tick-label y"));
  // the reference line is inside the y range: the top tick is above it
  const std::vector<std::string> y = TextsOfClass(svg, "tick-label y");
  double top;
  ASSERT_TRUE(absl::SimpleAtod(y.back(), &top));
  EXPECT_GE(top, 3234.3);
  // a million steps reads as 0, 200k, ..., 1M
  EXPECT_THAT(TextsOfClass(svg, "tick-label x"), ::testing::Contains("1M"));
  if (HavePython()) ExpectWellFormed({svg});
}

TEST(PlotTest, TicksAreNiceNumbers) {
  struct Case {
    double lo, hi;
  };
  for (const Case& c : std::vector<Case>{{0, 1},
                                         {0.13, 0.87},
                                         {-3.7, 12.2},
                                         {100, 101},
                                         {-0.004, 0.0031},
                                         {1, 999},
                                         {2.5, 2.5000001}}) {
    Series s;
    s.x = {c.lo, c.hi};
    s.y = {c.lo, c.hi};
    const std::string svg = LinePlotSvg({s}, ChartOptions());
    SCOPED_TRACE(absl::StrCat(c.lo, "..", c.hi));
    ExpectNiceTicks(TextsOfClass(svg, "tick-label x"));
    ExpectNiceTicks(TextsOfClass(svg, "tick-label y"));
    // the axes cover the data
    const std::vector<std::string> y = TextsOfClass(svg, "tick-label y");
    double first, last;
    ASSERT_TRUE(absl::SimpleAtod(y.front(), &first));
    ASSERT_TRUE(absl::SimpleAtod(y.back(), &last));
    EXPECT_LE(first, c.lo + 1e-12);
    EXPECT_GE(last, c.hi - 1e-12);
  }
}

TEST(PlotTest, DegenerateInputsGiveValidChartsWithoutNaN) {
  std::vector<std::vector<Series>> cases;
  cases.push_back({});                             // no series
  cases.push_back({Series{"empty", {}, {}, {}}});  // an empty series
  cases.push_back({Series{"one", {3}, {7}, {}}});  // a single point
  cases.push_back({Series{"flat", {1, 2, 3}, {5, 5, 5}, {}}});
  cases.push_back({Series{"zero", {0, 0}, {0, 0}, {}}});
  cases.push_back({Series{"holes",
                          {0, 1, 2, 3, 4, 5},
                          {1, kNaN, 2, kInf, -kInf, 3},
                          {0.1, 0.1, kNaN, 0.1, 0.1, 0.1}}});
  cases.push_back({Series{"all missing", {kNaN, 1}, {1, kNaN}, {}}});
  cases.push_back({Series{"huge", {0, 1}, {-1e308, 1e308}, {}}});
  cases.push_back({Series{"mismatched", {1, 2, 3}, {1, 2}, {0.5}}});
  std::vector<std::string> svgs;
  for (const auto& series : cases) {
    ChartOptions opt;
    opt.title = "degenerate";
    opt.h_lines = {{kNaN, "bad"}, {1.5, "ok"}};
    svgs.push_back(LinePlotSvg(series, opt));
    svgs.push_back(ScatterPlotSvg(series, opt));
    svgs.push_back(HistogramSvg(series, 10, opt));
    svgs.push_back(HistogramSvg(series, 0, opt));
    svgs.push_back(HistogramSvg(series, -3, opt));
  }
  svgs.push_back(HeatMapSvg({}, {}, {}, ChartOptions()));
  svgs.push_back(HeatMapSvg({{}}, {"r"}, {}, ChartOptions()));
  svgs.push_back(HeatMapSvg({{kNaN, kInf}, {-kInf, kNaN}}, {"a", "b"},
                            {"c", "d"}, ChartOptions()));
  svgs.push_back(
      HeatMapSvg({{4, 4}, {4, 4}}, {"a", "b"}, {"c", "d"}, ChartOptions()));
  svgs.push_back(
      HeatMapSvg({{1, 2, 3}, {4}}, {"ragged"}, {"x"}, ChartOptions()));
  ChartOptions tiny;
  tiny.width = 1;
  tiny.height = -5;
  tiny.y_min = 3;
  tiny.y_max = 1;  // inverted
  svgs.push_back(LinePlotSvg(ThreeCurves(), tiny));
  svgs.push_back(HeatMapSvg({{1, 2}, {3, 4}}, {"a", "b"}, {"c", "d"}, tiny));
  for (const std::string& svg : svgs) {
    ExpectNoNonFinite(svg);
    EXPECT_TRUE(absl::EndsWith(svg, "</svg>\n"));
  }
  if (HavePython()) ExpectWellFormed(svgs);
}

TEST(PlotTest, EmptyChartsSayNoData) {
  EXPECT_THAT(LinePlotSvg({}, ChartOptions()), HasSubstr(">no data<"));
  EXPECT_THAT(HistogramSvg({Series{"a", {}, {kNaN}, {}}}, 5, ChartOptions()),
              HasSubstr(">no data<"));
  EXPECT_THAT(HeatMapSvg({}, {}, {}, ChartOptions()), HasSubstr(">no data<"));
}

TEST(PlotTest, SinglePointGetsAMarker) {
  const std::string svg =
      LinePlotSvg({Series{"one", {3}, {7}, {}}}, ChartOptions());
  EXPECT_EQ(CountOf(svg, "<path class=\"markers\""), 1);
  ExpectNiceTicks(TextsOfClass(svg, "tick-label y"));
}

TEST(PlotTest, LabelsAreEscaped) {
  ChartOptions opt;
  opt.title = "a<b & c>d \"q\" 's'";
  opt.x_label = "<x>";
  opt.y_label = "y & z";
  opt.h_lines = {{1.0, "<ref>"}};
  std::vector<Series> series = {Series{"<&>", {0, 1, 2}, {0, 1, 2}, {}}};
  std::vector<std::string> svgs = {
      LinePlotSvg(series, opt), ScatterPlotSvg(series, opt),
      HistogramSvg(series, 3, opt),
      HeatMapSvg({{1, 2}}, {"<row>"}, {"&col", "c\x01ontrol"}, opt)};
  for (const std::string& svg : svgs) {
    EXPECT_THAT(svg,
                HasSubstr("a&lt;b &amp; c&gt;d &quot;q&quot; &apos;s&apos;"));
    EXPECT_THAT(svg, Not(HasSubstr("<&>")));
    EXPECT_THAT(svg, Not(HasSubstr("<x>")));
    EXPECT_THAT(svg, Not(HasSubstr("a<b")));
  }
  EXPECT_THAT(svgs[0], HasSubstr(">&lt;&amp;&gt;</text>"));
  EXPECT_THAT(svgs[0], HasSubstr(">&lt;ref&gt;</text>"));
  EXPECT_THAT(svgs[3], HasSubstr(">&lt;row&gt;</text>"));
  EXPECT_THAT(svgs[3], HasSubstr(">&amp;col</text>"));
  EXPECT_THAT(svgs[3], Not(HasSubstr("\x01")));
  // invalid UTF-8 must not make the document ill-formed either
  svgs.push_back(LinePlotSvg(
      {Series{"bad \xff\xfe utf8 \xc3", {0, 1}, {0, 1}, {}}}, ChartOptions()));
  if (HavePython()) ExpectWellFormed(svgs);
}

TEST(PlotTest, ScatterHasOnePathPerSeries) {
  std::vector<Series> s(2);
  s[0].name = "walk";
  s[1].name = "run";
  for (int i = 0; i < 40; ++i) {
    s[0].x.push_back(std::cos(i));
    s[0].y.push_back(std::sin(i));
    s[1].x.push_back(2 + std::cos(i * 0.7));
    s[1].y.push_back(std::sin(i * 1.3));
  }
  const std::string svg = ScatterPlotSvg(s, ChartOptions());
  EXPECT_EQ(CountOf(svg, "<path class=\"points\""), 2);
  EXPECT_THAT(TextsOfClass(svg, "legend-label"),
              ::testing::ElementsAre("walk", "run"));
  ExpectNiceTicks(TextsOfClass(svg, "tick-label x"));
}

TEST(PlotTest, HeatMapPrintsEveryCellAndLabel) {
  const std::vector<std::vector<double>> v = {{0.12, 0.5, 0.91},
                                              {0.33, kNaN, 1.0}};
  const std::string svg = HeatMapSvg(v, {"Hopper", "Walker2d"},
                                     {"1k", "10k", "100k"}, ChartOptions());
  EXPECT_EQ(CountOf(svg, "<rect class=\"cell\""), 6);
  EXPECT_THAT(TextsOfClass(svg, "cell-value"),
              ::testing::ElementsAre("0.12", "0.50", "0.91", "0.33", "1.00"));
  EXPECT_THAT(TextsOfClass(svg, "row-label"),
              ::testing::ElementsAre("Hopper", "Walker2d"));
  EXPECT_THAT(TextsOfClass(svg, "col-label"),
              ::testing::ElementsAre("1k", "10k", "100k"));
  // the smallest value is viridis' dark end, the largest its yellow end
  EXPECT_THAT(svg, HasSubstr("fill=\"#440154\""));
  EXPECT_THAT(svg, HasSubstr("fill=\"#fde725\""));
  if (HavePython()) ExpectWellFormed({svg});
}

TEST(PlotTest, HistogramSharesBinsAndCountsIntegers) {
  std::vector<Series> s(2);
  s[0].name = "before";
  s[1].name = "after";
  for (int i = 0; i < 100; ++i) {
    s[0].y.push_back(i % 10);
    s[1].y.push_back(5 + (i % 7));
  }
  const std::string svg = HistogramSvg(s, 12, ChartOptions());
  EXPECT_EQ(CountOf(svg, "<path class=\"bars\""), 2);
  EXPECT_THAT(TextsOfClass(svg, "legend-label"),
              ::testing::ElementsAre("before", "after"));
  EXPECT_THAT(TextsOfClass(svg, "axis-label"), ::testing::Contains("count"));
  const std::vector<std::string> y = TextsOfClass(svg, "tick-label y");
  ExpectNiceTicks(y);
  for (const std::string& l : y) EXPECT_EQ(l.find('.'), std::string::npos) << l;
  EXPECT_EQ(y.front(), "0");
  EXPECT_THAT(svg, HasSubstr("fill-opacity=\"0.4\""));
}

TEST(PlotTest, WriteSvgWritesTheFile) {
  const std::string path =
      absl::StrCat(testing::TempDir(), "/plot_test_write.svg");
  const std::string svg = LinePlotSvg(ThreeCurves(), ChartOptions());
  ASSERT_TRUE(WriteSvg(path, svg).ok());
  auto back = ReadFile(path);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, svg);
  std::remove(path.c_str());
  EXPECT_FALSE(WriteSvg("/nonexistent-dir/x.svg", svg).ok());
}

// Writes one example of each chart when VTE_PLOT_EXAMPLES names a folder, to
// look at them (e.g. rsvg-convert -o x.png x.svg).
TEST(PlotTest, WritesExamplesOnRequest) {
  const char* dir = std::getenv("VTE_PLOT_EXAMPLES");
  if (dir == nullptr)
    GTEST_SKIP() << "set VTE_PLOT_EXAMPLES=<folder> to write examples";
  ChartOptions line;
  line.title = "Hopper-v4: return during training";
  line.x_label = "environment steps";
  line.y_label = "average return";
  line.h_lines = {{3234.3, "SAC paper (3234)"}, {0, ""}};
  ASSERT_TRUE(
      WriteSvg(absl::StrCat(dir, "/line.svg"), LinePlotSvg(ThreeCurves(), line))
          .ok());

  std::vector<Series> clusters(4);
  const char* names[] = {"hop", "walk", "run", "fall"};
  for (int c = 0; c < 4; ++c) {
    clusters[c].name = names[c];
    for (int i = 0; i < 150; ++i) {
      const double r = 0.3 + 0.7 * std::fmod(i * 0.618, 1.0);
      const double a = i * 2.399;
      clusters[c].x.push_back(3 * std::cos(c * 1.57) + r * std::cos(a));
      clusters[c].y.push_back(2 * std::sin(c * 1.57) + r * std::sin(a));
    }
  }
  ChartOptions scatter;
  scatter.title = "Trajectory embeddings (t-SNE)";
  scatter.x_label = "dimension 1";
  scatter.y_label = "dimension 2";
  ASSERT_TRUE(WriteSvg(absl::StrCat(dir, "/scatter.svg"),
                       ScatterPlotSvg(clusters, scatter))
                  .ok());

  std::vector<std::vector<double>> m(3, std::vector<double>(5));
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 5; ++c)
      m[r][c] = 0.2 + 0.15 * c + 0.1 * r - 0.02 * r * c;
  }
  m[2][4] = kNaN;
  ChartOptions heat;
  heat.title = "Success rate by task and latent size";
  heat.x_label = "latent dimensions";
  heat.y_label = "task";
  ASSERT_TRUE(
      WriteSvg(absl::StrCat(dir, "/heat.svg"),
               HeatMapSvg(m, {"Hopper-v4", "Walker2d-v4", "HalfCheetah-v4"},
                          {"2", "4", "8", "16", "32"}, heat))
          .ok());

  std::vector<Series> h(2);
  h[0].name = "SAC";
  h[1].name = "random policy";
  uint64_t x = 12345;
  auto normal = [&x]() {
    double sum = 0;
    for (int k = 0; k < 12; ++k) {
      x = x * 6364136223846793005ULL + 1442695040888963407ULL;
      sum += static_cast<double>(x >> 11) * 0x1.0p-53;
    }
    return sum - 6;
  };
  for (int i = 0; i < 2000; ++i) {
    h[0].y.push_back(2800 + 300 * normal());
    h[1].y.push_back(1900 + 500 * normal());
  }
  ChartOptions hist;
  hist.title = "Episode returns";
  hist.x_label = "return";
  ASSERT_TRUE(
      WriteSvg(absl::StrCat(dir, "/hist.svg"), HistogramSvg(h, 40, hist)).ok());
}

}  // namespace
}  // namespace vte
