#include "vte/plot/plot.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/string_view.h"
#include "vte/util/file_util.h"

namespace vte {
namespace {

// ---------------------------------------------------------------------------
// Style.

constexpr absl::string_view kFontFamily =
    "'DejaVu Sans', 'Helvetica Neue', Helvetica, Arial, sans-serif";
constexpr double kFontSize = 12.0;       // tick labels, legend
constexpr double kTitleSize = 16.0;      // chart title
constexpr double kAxisLabelSize = 13.0;  // x_label, y_label
// Average advance of a glyph in em, to estimate text widths for the layout.
constexpr double kGlyphWidth = 0.6;

constexpr absl::string_view kInk = "#222222";    // titles, labels
constexpr absl::string_view kMuted = "#555555";  // tick labels, ref lines
constexpr absl::string_view kAxis = "#777777";   // axis lines, ticks
constexpr absl::string_view kGrid = "#e6e6e6";   // grid lines
constexpr absl::string_view kMissing = "#eeeeee";

// Okabe & Ito (2008), ordered for contrast on white; yellow last.
constexpr std::array<absl::string_view, 8> kPalette = {
    "#0072B2", "#E69F00", "#009E73", "#D55E00",
    "#CC79A7", "#56B4E9", "#000000", "#F0E442"};
// After the palette runs out, the colours repeat with these dashes.
constexpr std::array<absl::string_view, 4> kDashes = {"", "7 3", "2 3",
                                                      "9 3 2 3"};

absl::string_view SeriesColor(size_t i) {
  return kPalette[i % kPalette.size()];
}
absl::string_view SeriesDash(size_t i) {
  return kDashes[(i / kPalette.size()) % kDashes.size()];
}

// ---------------------------------------------------------------------------
// Text.

// XML-escapes `s`; control characters that XML 1.0 forbids become spaces and
// invalid UTF-8 becomes U+FFFD, so any label yields a well-formed document.
std::string Escape(absl::string_view s) {
  std::string out;
  out.reserve(s.size());
  size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      switch (c) {
        case '&':
          out += "&amp;";
          break;
        case '<':
          out += "&lt;";
          break;
        case '>':
          out += "&gt;";
          break;
        case '"':
          out += "&quot;";
          break;
        case '\'':
          out += "&apos;";
          break;
        default:
          out += (c < 0x20 && c != '\t' && c != '\n' && c != '\r')
                     ? ' '
                     : static_cast<char>(c);
      }
      ++i;
      continue;
    }
    // A multi-byte sequence: 2, 3 or 4 bytes with continuation bytes 10xxxxxx
    // (overlong forms and surrogates are not worth rejecting here).
    const size_t len = c >= 0xF0 && c < 0xF5   ? 4
                       : c >= 0xE0             ? 3
                       : c >= 0xC2 && c < 0xE0 ? 2
                                               : 0;
    bool valid = len > 0 && i + len <= s.size();
    for (size_t k = 1; valid && k < len; ++k) {
      valid = (static_cast<unsigned char>(s[i + k]) & 0xC0) == 0x80;
    }
    if (valid) {
      out.append(s.data() + i, len);
      i += len;
    } else {
      out += "\xEF\xBF\xBD";
      ++i;
    }
  }
  return out;
}

// Estimated width in pixels of `s` at `size` (code points x average glyph).
double TextWidth(absl::string_view s, double size) {
  int n = 0;
  for (char c : s) n += (static_cast<unsigned char>(c) & 0xC0) != 0x80;
  return n * size * kGlyphWidth;
}

// Shortens `s` to at most `max_chars` code points, ending with an ellipsis.
std::string Truncate(absl::string_view s, int max_chars) {
  int n = 0;
  size_t cut = s.size();
  for (size_t i = 0; i < s.size(); ++i) {
    if ((static_cast<unsigned char>(s[i]) & 0xC0) == 0x80) continue;
    if (n == max_chars - 1) cut = i;
    ++n;
  }
  if (n <= max_chars) return std::string(s);
  return absl::StrCat(s.substr(0, cut), "\xE2\x80\xA6");
}

// A pixel coordinate: always finite, at most two decimals, no trailing zeros.
std::string Px(double v) {
  if (!std::isfinite(v)) v = 0.0;
  v = std::clamp(v, -1e6, 1e6);
  std::string s = absl::StrFormat("%.2f", v);
  while (s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  if (s == "-0") s = "0";
  return s;
}

// ---------------------------------------------------------------------------
// Numbers.

std::string TrimZeros(std::string s) {
  if (s.find('.') == std::string::npos) return s;
  while (s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  return s;
}

// %.*f without a minus sign on zero.
std::string Fixed(double v, int decimals) {
  std::string s = absl::StrFormat("%.*f", decimals, v);
  if (s[0] == '-' && s.find_first_not_of("0.", 1) == std::string::npos) {
    s.erase(0, 1);
  }
  return s;
}

// Decimals needed to tell multiples of `step` apart.
int DecimalsFor(double step) {
  if (!(step > 0) || !std::isfinite(step)) return 0;
  return std::clamp(static_cast<int>(std::ceil(-std::log10(step) - 1e-9)), 0,
                    15);
}

// A tick value on an axis whose ticks are `step` apart and whose largest
// magnitude is `abs_max`: fixed decimals for ordinary ranges, SI suffixes
// ("250k", "1.5M") for large ones, and "2e-5" for tiny or huge ones.
std::string FormatTick(double v, double step, double abs_max) {
  const double a = std::abs(v);
  if (abs_max >= 1e4 && abs_max < 1e15) {
    if (a < step * 1e-6) return "0";
    if (a < 1e3) return TrimZeros(Fixed(v, DecimalsFor(step)));
    constexpr std::array<absl::string_view, 5> kSuffix = {"", "k", "M", "G",
                                                          "T"};
    const int e3 = std::clamp(
        static_cast<int>(std::floor(std::log10(a * (1 + 1e-12)) / 3)), 1, 4);
    const double scale = std::pow(10.0, 3 * e3);
    return absl::StrCat(TrimZeros(Fixed(v / scale, DecimalsFor(step / scale))),
                        kSuffix[e3]);
  }
  if (abs_max > 0 && (abs_max < 1e-3 || abs_max >= 1e15)) {
    if (a < step * 1e-6) return "0";
    const int e = static_cast<int>(std::floor(std::log10(a) + 1e-9));
    const double scale = std::pow(10.0, e);
    return absl::StrCat(TrimZeros(Fixed(v / scale, DecimalsFor(step / scale))),
                        "e", e);
  }
  return Fixed(v, DecimalsFor(step));
}

// The 1, 2 or 5 x 10^k nearest above `raw`'s order of magnitude.
double NiceStep(double raw) {
  if (!(raw > 0) || !std::isfinite(raw)) return 1.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1.0 : f < 3.0 ? 2.0 : f < 7.0 ? 5.0 : 10.0) * mag;
}

// A finite min/max accumulator that ignores NaN and infinities.
struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
};

// Makes [lo, hi] finite and non-empty: an empty range becomes [0, 1], a
// single value is padded by 10% of its magnitude (or 1 around zero).
void SanitizeRange(double* lo, double* hi) {
  if (!std::isfinite(*lo) || !std::isfinite(*hi) || *lo > *hi) {
    *lo = 0.0;
    *hi = 1.0;
    return;
  }
  // keep hi - lo representable
  *lo = std::clamp(*lo, -1e300, 1e300);
  *hi = std::clamp(*hi, -1e300, 1e300);
  const double mag = std::max(std::abs(*lo), std::abs(*hi));
  if (*hi - *lo <= mag * 1e-12) {
    const double pad = mag > 0 ? 0.1 * mag : 1.0;
    *lo -= pad;
    *hi += pad;
  }
}

struct Axis {
  double lo = 0.0;  // the values at the two ends of the axis
  double hi = 1.0;
  double step = 0.2;
  std::vector<double> ticks;
  std::vector<std::string> labels;

  // Maps `v` from [lo, hi] onto [p0, p1].
  double Map(double v, double p0, double p1) const {
    return p0 + (v - lo) / (hi - lo) * (p1 - p0);
  }
  double MaxLabelWidth(double size) const {
    double w = 0;
    for (const std::string& l : labels) w = std::max(w, TextWidth(l, size));
    return w;
  }
};

// An axis over [lo, hi] with about `target` nice ticks. Ends marked `expand`
// are rounded outwards to a tick; the others stay where they are. `integer`
// keeps ticks on whole numbers (counts).
Axis MakeAxis(double lo, double hi, int target, bool expand_lo, bool expand_hi,
              bool integer = false) {
  SanitizeRange(&lo, &hi);
  Axis a;
  a.step = NiceStep((hi - lo) / std::max(target, 1));
  if (integer) a.step = std::max(a.step, 1.0);
  // work in units of steps, with a tolerance for the rounding of lo / step
  const double q_lo = lo / a.step;
  const double q_hi = hi / a.step;
  const double tol_lo = 1e-9 + 1e-12 * std::abs(q_lo);
  const double tol_hi = 1e-9 + 1e-12 * std::abs(q_hi);
  const double i0 =
      expand_lo ? std::floor(q_lo + tol_lo) : std::ceil(q_lo - tol_lo);
  const double i1 =
      expand_hi ? std::ceil(q_hi - tol_hi) : std::floor(q_hi + tol_hi);
  a.lo = expand_lo ? i0 * a.step : lo;
  a.hi = expand_hi ? i1 * a.step : hi;
  if (!(a.hi > a.lo) || !std::isfinite(a.hi - a.lo)) {
    a.lo = lo;
    a.hi = hi;
  }
  for (double i = i0; i <= i1 && a.ticks.size() < 64; ++i) {
    const double v = i * a.step;
    a.ticks.push_back(std::abs(v) < a.step * 1e-9 ? 0.0 : v);
  }
  const double abs_max = std::max(std::abs(a.lo), std::abs(a.hi));
  for (double t : a.ticks) a.labels.push_back(FormatTick(t, a.step, abs_max));
  return a;
}

// An x axis whose tick labels do not collide over `pixels`.
Axis MakeXAxis(double lo, double hi, double pixels, bool integer = false) {
  int target = std::clamp(static_cast<int>(pixels / 80), 2, 10);
  Axis a = MakeAxis(lo, hi, target, true, true, integer);
  while (target > 2 &&
         a.MaxLabelWidth(kFontSize) + 14 > pixels * a.step / (a.hi - a.lo)) {
    a = MakeAxis(lo, hi, --target, true, true, integer);
  }
  return a;
}

// ---------------------------------------------------------------------------
// Colours.

struct Rgb {
  double r, g, b;  // 0..255
};

std::string Hex(const Rgb& c) {
  auto byte = [](double v) {
    return static_cast<int>(std::lround(std::clamp(v, 0.0, 255.0)));
  };
  return absl::StrFormat("#%02x%02x%02x", byte(c.r), byte(c.g), byte(c.b));
}

// Viridis (matplotlib's default sequential map), sampled at 11 points.
constexpr std::array<Rgb, 11> kViridis = {{{68, 1, 84},
                                           {72, 36, 117},
                                           {65, 68, 135},
                                           {53, 95, 141},
                                           {42, 120, 142},
                                           {33, 145, 140},
                                           {34, 168, 132},
                                           {68, 191, 112},
                                           {122, 209, 81},
                                           {189, 223, 38},
                                           {253, 231, 37}}};

Rgb Viridis(double t) {
  if (!std::isfinite(t)) t = 0.5;
  t = std::clamp(t, 0.0, 1.0) * (kViridis.size() - 1);
  const size_t i = std::min(static_cast<size_t>(t), kViridis.size() - 2);
  const double f = t - i;
  const Rgb& a = kViridis[i];
  const Rgb& b = kViridis[i + 1];
  return {a.r + f * (b.r - a.r), a.g + f * (b.g - a.g), a.b + f * (b.b - a.b)};
}

// Relative luminance in [0, 1], to pick dark or light text on a cell.
double Luminance(const Rgb& c) {
  return (0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b) / 255.0;
}

// ---------------------------------------------------------------------------
// SVG building blocks.

void OpenSvg(std::string* out, double width, double height) {
  absl::StrAppend(out,
                  "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                  "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"",
                  Px(width), "\" height=\"", Px(height), "\" viewBox=\"0 0 ",
                  Px(width), " ", Px(height), "\" font-family=\"", kFontFamily,
                  "\" font-size=\"", Px(kFontSize), "\">\n");
  absl::StrAppend(out, "<rect width=\"", Px(width), "\" height=\"", Px(height),
                  "\" fill=\"#ffffff\"/>\n");
}

void CloseSvg(std::string* out) { out->append("</svg>\n"); }

// `anchor` is start, middle or end; `extra` holds more attributes.
void Text(std::string* out, double x, double y, absl::string_view text,
          absl::string_view anchor, absl::string_view extra = "") {
  absl::StrAppend(out, "<text x=\"", Px(x), "\" y=\"", Px(y),
                  "\" text-anchor=\"", anchor, "\"", extra.empty() ? "" : " ",
                  extra, ">", Escape(text), "</text>\n");
}

void Line(std::string* out, double x1, double y1, double x2, double y2,
          absl::string_view stroke, double width,
          absl::string_view extra = "") {
  absl::StrAppend(out, "<line x1=\"", Px(x1), "\" y1=\"", Px(y1), "\" x2=\"",
                  Px(x2), "\" y2=\"", Px(y2), "\" stroke=\"", stroke,
                  "\" stroke-width=\"", Px(width), "\"",
                  extra.empty() ? "" : " ", extra, "/>\n");
}

void Title(std::string* out, const ChartOptions& opt, double center_x) {
  if (opt.title.empty()) return;
  Text(out, center_x, 26, opt.title, "middle",
       absl::StrCat("class=\"title\" font-size=\"", Px(kTitleSize),
                    "\" font-weight=\"bold\" fill=\"", kInk, "\""));
}

double TitleHeight(const ChartOptions& opt) {
  return opt.title.empty() ? 12.0 : 40.0;
}

enum class Marker { kCircle, kSquare, kTriangle, kDiamond };

Marker SeriesMarker(size_t i) { return static_cast<Marker>(i % 4); }

// A closed subpath drawing `marker` of radius `r` around (x, y); the shapes
// have about the same area so no series looks heavier than another.
std::string MarkerPath(Marker marker, double x, double y, double r) {
  switch (marker) {
    case Marker::kCircle:
      return absl::StrCat("M", Px(x - r), " ", Px(y), "a", Px(r), " ", Px(r),
                          " 0 1 0 ", Px(2 * r), " 0a", Px(r), " ", Px(r),
                          " 0 1 0 ", Px(-2 * r), " 0Z");
    case Marker::kSquare: {
      const double h = 0.89 * r;
      return absl::StrCat("M", Px(x - h), " ", Px(y - h), "h", Px(2 * h), "v",
                          Px(2 * h), "h", Px(-2 * h), "Z");
    }
    case Marker::kTriangle: {
      const double h = 1.35 * r;
      return absl::StrCat("M", Px(x), " ", Px(y - h), "L", Px(x + 0.866 * h),
                          " ", Px(y + 0.5 * h), "L", Px(x - 0.866 * h), " ",
                          Px(y + 0.5 * h), "Z");
    }
    case Marker::kDiamond: {
      const double h = 1.25 * r;
      return absl::StrCat("M", Px(x), " ", Px(y - h), "L", Px(x + h), " ",
                          Px(y), "L", Px(x), " ", Px(y + h), "L", Px(x - h),
                          " ", Px(y), "Z");
    }
  }
  return "";
}

// ---------------------------------------------------------------------------
// Legends: one centred row (or more, wrapped) under the title.

struct LegendItem {
  enum class Swatch { kLine, kMarker, kBox };
  std::string name;
  absl::string_view color;
  absl::string_view dash;
  Swatch swatch = Swatch::kLine;
  Marker marker = Marker::kCircle;
  bool band = false;  // a shaded band behind the line
};

struct LegendLayout {
  std::vector<double> x;  // left edge of each item's swatch
  std::vector<int> row;
  int rows = 0;
};

constexpr double kSwatchWidth = 22.0;
constexpr double kLegendRowHeight = 20.0;

double LegendItemWidth(const LegendItem& item) {
  return kSwatchWidth + 6 + TextWidth(Truncate(item.name, 40), kFontSize);
}

LegendLayout LayOutLegend(const std::vector<LegendItem>& items, double width) {
  LegendLayout l;
  if (items.empty()) return l;
  constexpr double kGap = 18.0;
  const double avail = std::max(width - 24, 60.0);
  // greedy rows, then centre each row
  std::vector<std::vector<size_t>> rows(1);
  double row_w = 0;
  for (size_t i = 0; i < items.size(); ++i) {
    const double w = LegendItemWidth(items[i]);
    if (!rows.back().empty() && row_w + kGap + w > avail) {
      rows.emplace_back();
      row_w = 0;
    }
    row_w += (rows.back().empty() ? 0 : kGap) + w;
    rows.back().push_back(i);
  }
  l.x.resize(items.size());
  l.row.resize(items.size());
  for (size_t r = 0; r < rows.size(); ++r) {
    double total = 0;
    for (size_t i : rows[r]) total += LegendItemWidth(items[i]);
    total += kGap * (rows[r].size() - 1);
    double x = std::max((width - total) / 2, 12.0);
    for (size_t i : rows[r]) {
      l.x[i] = x;
      l.row[i] = static_cast<int>(r);
      x += LegendItemWidth(items[i]) + kGap;
    }
  }
  l.rows = static_cast<int>(rows.size());
  return l;
}

void DrawLegend(std::string* out, const std::vector<LegendItem>& items,
                const LegendLayout& layout, double top) {
  if (items.empty()) return;
  out->append("<g class=\"legend\">\n");
  for (size_t i = 0; i < items.size(); ++i) {
    const LegendItem& it = items[i];
    const double x = layout.x[i];
    const double cy = top + kLegendRowHeight * layout.row[i] + 10;
    switch (it.swatch) {
      case LegendItem::Swatch::kLine:
        if (it.band) {
          absl::StrAppend(out, "<rect x=\"", Px(x), "\" y=\"", Px(cy - 5),
                          "\" width=\"", Px(kSwatchWidth),
                          "\" height=\"10\" fill=\"", it.color,
                          "\" fill-opacity=\"0.2\"/>\n");
        }
        Line(out, x, cy, x + kSwatchWidth, cy, it.color, 2.5,
             it.dash.empty()
                 ? ""
                 : absl::StrCat("stroke-dasharray=\"", it.dash, "\""));
        break;
      case LegendItem::Swatch::kMarker:
        absl::StrAppend(out, "<path d=\"",
                        MarkerPath(it.marker, x + kSwatchWidth / 2, cy, 4.5),
                        "\" fill=\"", it.color, "\" fill-opacity=\"0.85\"/>\n");
        break;
      case LegendItem::Swatch::kBox:
        absl::StrAppend(
            out, "<rect x=\"", Px(x + 3), "\" y=\"", Px(cy - 6), "\" width=\"",
            Px(kSwatchWidth - 6), "\" height=\"12\" fill=\"", it.color,
            "\" fill-opacity=\"0.4\" stroke=\"", it.color, "\"/>\n");
        break;
    }
    Text(out, x + kSwatchWidth + 6, cy + 4, Truncate(it.name, 40), "start",
         absl::StrCat("class=\"legend-label\" fill=\"", kInk, "\""));
  }
  out->append("</g>\n");
}

std::vector<LegendItem> LegendFor(const std::vector<Series>& series,
                                  LegendItem::Swatch swatch) {
  std::vector<LegendItem> items;
  bool any_name = false;
  for (const Series& s : series) any_name |= !s.name.empty();
  if (!any_name) return items;
  for (size_t i = 0; i < series.size(); ++i) {
    LegendItem it;
    it.name = series[i].name;
    it.color = SeriesColor(i);
    it.dash = SeriesDash(i);
    it.swatch = swatch;
    it.marker = SeriesMarker(i);
    items.push_back(it);
  }
  return items;
}

// ---------------------------------------------------------------------------
// The frame shared by line plots, scatter plots and histograms.

struct Frame {
  double width = 0, height = 0;
  double left = 0, top = 0, right = 0, bottom = 0;  // the plot area
  Axis x, y;
  double X(double v) const { return x.Map(v, left, right); }
  double Y(double v) const { return y.Map(v, bottom, top); }
};

struct FrameSpec {
  Range x, y;  // data ranges (h_lines already in y)
  bool x_integer = false;
  bool y_integer = false;
  bool y_from_zero = false;  // histograms: counts start at 0
  std::string y_label;
};

Frame LayOutFrame(const ChartOptions& opt, const FrameSpec& spec,
                  int legend_rows) {
  Frame f;
  f.width = std::max(opt.width, 240);
  f.height = std::max(opt.height, 180);
  f.top = TitleHeight(opt) + legend_rows * kLegendRowHeight +
          (legend_rows > 0 ? 8 : 0);
  f.bottom = f.height - (12 + 16 + 8 + (opt.x_label.empty() ? 0 : 24));
  f.bottom = std::max(f.bottom, f.top + 40);

  double y_lo = spec.y_from_zero ? 0.0 : spec.y.lo;
  double y_hi = spec.y.hi;
  if (spec.y.empty()) {
    y_lo = 0.0;
    y_hi = 1.0;
  }
  if (opt.y_min.has_value() && std::isfinite(*opt.y_min)) y_lo = *opt.y_min;
  if (opt.y_max.has_value() && std::isfinite(*opt.y_max)) y_hi = *opt.y_max;
  const int y_target =
      std::clamp(static_cast<int>((f.bottom - f.top) / 55), 2, 10);
  const bool fixed_lo = opt.y_min.has_value() || spec.y_from_zero;
  const bool fixed_hi = opt.y_max.has_value();
  f.y = MakeAxis(y_lo, y_hi, y_target, !fixed_lo, !fixed_hi, spec.y_integer);

  f.left =
      14 + (spec.y_label.empty() ? 0 : 22) + f.y.MaxLabelWidth(kFontSize) + 9;
  // the last x label is centred on the right edge: leave room for its half
  f.right = f.width - 28;
  f.right = std::max(f.right, f.left + 40);
  double x_lo = spec.x.empty() ? 0.0 : spec.x.lo;
  double x_hi = spec.x.empty() ? 1.0 : spec.x.hi;
  f.x = MakeXAxis(x_lo, x_hi, f.right - f.left, spec.x_integer);
  if (!f.x.labels.empty()) {
    const double half = TextWidth(f.x.labels.back(), kFontSize) / 2 + 6;
    if (f.width - f.right < half) {
      f.right = std::max(f.width - half, f.left + 40);
      f.x = MakeXAxis(x_lo, x_hi, f.right - f.left, spec.x_integer);
    }
  }
  return f;
}

// Background grid lines, under the data.
void DrawGrid(std::string* out, const Frame& f) {
  out->append("<g class=\"grid\">\n");
  for (double t : f.y.ticks) {
    const double y = f.Y(t);
    Line(out, f.left, y, f.right, y, kGrid, 1);
  }
  for (double t : f.x.ticks) {
    const double x = f.X(t);
    Line(out, x, f.top, x, f.bottom, kGrid, 1);
  }
  out->append("</g>\n");
}

// Axis lines, ticks, tick labels and axis labels, over the data.
void DrawAxes(std::string* out, const Frame& f, const ChartOptions& opt,
              absl::string_view y_label) {
  out->append("<g class=\"axes\">\n");
  Line(out, f.left, f.bottom, f.right, f.bottom, kAxis, 1);
  Line(out, f.left, f.top, f.left, f.bottom, kAxis, 1);
  const std::string tick_attrs =
      absl::StrCat("fill=\"", kMuted, "\" class=\"tick-label x\"");
  for (size_t i = 0; i < f.x.ticks.size(); ++i) {
    const double x = f.X(f.x.ticks[i]);
    Line(out, x, f.bottom, x, f.bottom + 5, kAxis, 1);
    Text(out, x, f.bottom + 19, f.x.labels[i], "middle", tick_attrs);
  }
  const std::string y_tick_attrs =
      absl::StrCat("fill=\"", kMuted, "\" class=\"tick-label y\"");
  for (size_t i = 0; i < f.y.ticks.size(); ++i) {
    const double y = f.Y(f.y.ticks[i]);
    Line(out, f.left - 5, y, f.left, y, kAxis, 1);
    Text(out, f.left - 8, y + 4, f.y.labels[i], "end", y_tick_attrs);
  }
  const std::string label_attrs =
      absl::StrCat("font-size=\"", Px(kAxisLabelSize), "\" fill=\"", kInk,
                   "\" class=\"axis-label\"");
  if (!opt.x_label.empty()) {
    Text(out, (f.left + f.right) / 2, f.bottom + 44, opt.x_label, "middle",
         label_attrs);
  }
  if (!y_label.empty()) {
    const double cx = 20;
    const double cy = (f.top + f.bottom) / 2;
    Text(out, 0, 0, y_label, "middle",
         absl::StrCat(label_attrs, " transform=\"translate(", Px(cx), " ",
                      Px(cy), ") rotate(-90)\""));
  }
  out->append("</g>\n");
}

// Dashed horizontal reference lines with right-aligned labels.
void DrawHLines(std::string* out, const Frame& f, const ChartOptions& opt) {
  if (opt.h_lines.empty()) return;
  out->append("<g class=\"h-lines\">\n");
  for (const auto& [value, label] : opt.h_lines) {
    if (!std::isfinite(value) || value < f.y.lo || value > f.y.hi) continue;
    const double y = f.Y(value);
    Line(out, f.left, y, f.right, y, kMuted, 1.2,
         "stroke-dasharray=\"6 4\" class=\"h-line\"");
    if (label.empty()) continue;
    // above the line, or below it when the line hugs the top
    const double ty = y - f.top < 16 ? y + 15 : y - 5;
    Text(out, f.right - 6, ty, label, "end",
         absl::StrCat("font-size=\"11\" fill=\"", kMuted,
                      "\" stroke=\"#ffffff\" stroke-width=\"3\" "
                      "stroke-linejoin=\"round\" paint-order=\"stroke\" "
                      "class=\"h-line-label\""));
  }
  out->append("</g>\n");
}

// Starts clipping to the plot area; close with EndClip.
void BeginClip(std::string* out, const Frame& f) {
  // a little slack so markers and lines on the edges are not cut in half
  absl::StrAppend(
      out, "<defs><clipPath id=\"plot-area\"><rect x=\"", Px(f.left - 4),
      "\" y=\"", Px(f.top - 4), "\" width=\"", Px(f.right - f.left + 8),
      "\" height=\"", Px(f.bottom - f.top + 8),
      "\"/></clipPath></defs>\n<g clip-path=\"url(#plot-area)\">\n");
}
void EndClip(std::string* out) { out->append("</g>\n"); }

void NoData(std::string* out, const Frame& f) {
  Text(out, (f.left + f.right) / 2, (f.top + f.bottom) / 2 + 5, "no data",
       "middle", "fill=\"#999999\" font-size=\"14\" class=\"no-data\"");
}

// The points of a series: x defaults to the index; only as many as both
// coordinates have.
size_t NumPoints(const Series& s) {
  return s.x.empty() ? s.y.size() : std::min(s.x.size(), s.y.size());
}
double XAt(const Series& s, size_t i) {
  return s.x.empty() ? static_cast<double>(i) : s.x[i];
}
bool Finite(double x, double y) { return std::isfinite(x) && std::isfinite(y); }

// Ranges of the finite points (and bands) of all series, plus the h_lines.
FrameSpec SpecFor(const std::vector<Series>& series, const ChartOptions& opt,
                  bool with_bands) {
  FrameSpec spec;
  spec.y_label = opt.y_label;
  spec.x_integer = true;  // until a fractional x shows up
  for (const Series& s : series) {
    const size_t n = NumPoints(s);
    const bool band = with_bands && s.y_err.size() >= n;
    for (size_t i = 0; i < n; ++i) {
      const double x = XAt(s, i);
      const double y = s.y[i];
      if (!Finite(x, y)) continue;
      spec.x.Add(x);
      spec.y.Add(y);
      spec.x_integer &= x == std::round(x);
      if (band && std::isfinite(s.y_err[i])) {
        spec.y.Add(y - std::abs(s.y_err[i]));
        spec.y.Add(y + std::abs(s.y_err[i]));
      }
    }
  }
  spec.x_integer &= !spec.x.empty();
  if (!spec.x.empty()) {
    for (const auto& h : opt.h_lines) spec.y.Add(h.first);
  }
  return spec;
}

// Renders an x-y chart: `draw_data` writes the clipped data layer.
template <typename DrawData>
std::string RenderFrame(const ChartOptions& opt, const FrameSpec& spec,
                        const std::vector<LegendItem>& legend,
                        DrawData draw_data) {
  const double width = std::max(opt.width, 240);
  const LegendLayout layout = LayOutLegend(legend, width);
  const Frame f = LayOutFrame(opt, spec, layout.rows);
  std::string out;
  OpenSvg(&out, f.width, f.height);
  Title(&out, opt, f.width / 2);
  DrawLegend(&out, legend, layout, TitleHeight(opt));
  DrawGrid(&out, f);
  if (spec.x.empty()) {
    NoData(&out, f);
  } else {
    BeginClip(&out, f);
    draw_data(f, &out);
    EndClip(&out);
    DrawHLines(&out, f, opt);
  }
  DrawAxes(&out, f, opt, spec.y_label);
  CloseSvg(&out);
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------

std::string LinePlotSvg(const std::vector<Series>& series,
                        const ChartOptions& opt) {
  std::vector<LegendItem> legend = LegendFor(series, LegendItem::Swatch::kLine);
  for (size_t i = 0; i < legend.size(); ++i) {
    legend[i].band = !series[i].y_err.empty();
  }
  const FrameSpec spec = SpecFor(series, opt, /*with_bands=*/true);
  return RenderFrame(opt, spec, legend, [&](const Frame& f, std::string* out) {
    // bands first, so that no band covers another series' line
    for (size_t si = 0; si < series.size(); ++si) {
      const Series& s = series[si];
      const size_t n = NumPoints(s);
      if (s.y_err.size() < n || n == 0) continue;
      std::string d;
      size_t i = 0;
      while (i < n) {
        // one polygon per run of points with finite x, y and error
        auto ok = [&](size_t k) {
          return Finite(XAt(s, k), s.y[k]) && std::isfinite(s.y_err[k]);
        };
        if (!ok(i)) {
          ++i;
          continue;
        }
        size_t j = i;
        while (j < n && ok(j)) ++j;
        for (size_t k = i; k < j; ++k) {
          absl::StrAppend(&d, k == i ? "M" : "L", Px(f.X(XAt(s, k))), " ",
                          Px(f.Y(s.y[k] + std::abs(s.y_err[k]))));
        }
        for (size_t k = j; k-- > i;) {
          absl::StrAppend(&d, "L", Px(f.X(XAt(s, k))), " ",
                          Px(f.Y(s.y[k] - std::abs(s.y_err[k]))));
        }
        d += "Z";
        i = j;
      }
      if (d.empty()) continue;
      absl::StrAppend(out, "<path class=\"band\" d=\"", d, "\" fill=\"",
                      SeriesColor(si), "\" fill-opacity=\"0.18\"/>\n");
    }
    for (size_t si = 0; si < series.size(); ++si) {
      const Series& s = series[si];
      const size_t n = NumPoints(s);
      std::string d;
      std::vector<std::pair<double, double>> lone;  // points without a segment
      int finite_points = 0;
      int run = 0;  // points drawn in the current run
      double last_x = 0, last_y = 0;
      for (size_t i = 0; i <= n; ++i) {
        if (i == n || !Finite(XAt(s, i), s.y[i])) {
          if (run == 1) lone.emplace_back(last_x, last_y);
          run = 0;
          continue;
        }
        ++finite_points;
        const double x = f.X(XAt(s, i));
        const double y = f.Y(s.y[i]);
        if (run > 0 && std::abs(x - last_x) < 0.3 &&
            std::abs(y - last_y) < 0.3) {
          continue;  // invisible at this resolution
        }
        absl::StrAppend(&d, run == 0 ? "M" : "L", Px(x), " ", Px(y));
        ++run;
        last_x = x;
        last_y = y;
      }
      const absl::string_view dash = SeriesDash(si);
      absl::StrAppend(out, "<g class=\"series\" data-name=\"", Escape(s.name),
                      "\">\n");
      if (!d.empty()) {
        absl::StrAppend(out, "<path class=\"line\" d=\"", d,
                        "\" fill=\"none\" stroke=\"", SeriesColor(si),
                        "\" stroke-width=\"2\" stroke-linejoin=\"round\" "
                        "stroke-linecap=\"round\"",
                        dash.empty()
                            ? ""
                            : absl::StrCat(" stroke-dasharray=\"", dash, "\""),
                        "/>\n");
      }
      // markers on sparse series, and wherever a point has no neighbour
      std::string m;
      if (finite_points <= 30) {
        for (size_t i = 0; i < n; ++i) {
          if (!Finite(XAt(s, i), s.y[i])) continue;
          m += MarkerPath(Marker::kCircle, f.X(XAt(s, i)), f.Y(s.y[i]), 3);
        }
      } else {
        for (const auto& [x, y] : lone)
          m += MarkerPath(Marker::kCircle, x, y, 3);
      }
      if (!m.empty()) {
        absl::StrAppend(out, "<path class=\"markers\" d=\"", m, "\" fill=\"",
                        SeriesColor(si),
                        "\" stroke=\"#ffffff\" stroke-width=\"1\"/>\n");
      }
      out->append("</g>\n");
    }
  });
}

std::string ScatterPlotSvg(const std::vector<Series>& series,
                           const ChartOptions& opt) {
  const std::vector<LegendItem> legend =
      LegendFor(series, LegendItem::Swatch::kMarker);
  const FrameSpec spec = SpecFor(series, opt, /*with_bands=*/false);
  size_t total = 0;
  for (const Series& s : series) total += NumPoints(s);
  // smaller, lighter points when there are many, so density stays visible
  const double r = total > 2000 ? 2.2 : total > 300 ? 3.0 : 4.0;
  const double opacity = total > 2000 ? 0.5 : 0.75;
  return RenderFrame(opt, spec, legend, [&](const Frame& f, std::string* out) {
    for (size_t si = 0; si < series.size(); ++si) {
      const Series& s = series[si];
      std::string d;
      for (size_t i = 0; i < NumPoints(s); ++i) {
        if (!Finite(XAt(s, i), s.y[i])) continue;
        d += MarkerPath(SeriesMarker(si), f.X(XAt(s, i)), f.Y(s.y[i]), r);
      }
      absl::StrAppend(out, "<g class=\"series\" data-name=\"", Escape(s.name),
                      "\">\n");
      if (!d.empty()) {
        absl::StrAppend(out, "<path class=\"points\" d=\"", d, "\" fill=\"",
                        SeriesColor(si), "\" fill-opacity=\"", Px(opacity),
                        "\"/>\n");
      }
      out->append("</g>\n");
    }
  });
}

std::string HistogramSvg(const std::vector<Series>& samples, int bins,
                         const ChartOptions& opt) {
  auto values_of = [](const Series& s) -> const std::vector<double>& {
    return s.y.empty() ? s.x : s.y;
  };
  Range range;
  size_t largest = 0;
  for (const Series& s : samples) {
    size_t n = 0;
    for (double v : values_of(s)) {
      range.Add(v);
      n += std::isfinite(v);
    }
    largest = std::max(largest, n);
  }
  if (bins <= 0) {  // Sturges
    bins =
        static_cast<int>(std::ceil(std::log2(std::max<size_t>(largest, 1)))) +
        1;
  }
  bins = std::clamp(bins, 1, 1000);
  double lo = range.lo;
  double hi = range.hi;
  if (!range.empty()) SanitizeRange(&lo, &hi);
  const double width = (hi - lo) / bins;

  std::vector<std::vector<int64_t>> counts(samples.size(),
                                           std::vector<int64_t>(bins, 0));
  FrameSpec spec;
  spec.y_label = opt.y_label.empty() ? "count" : opt.y_label;
  spec.y_integer = true;
  spec.y_from_zero = true;
  if (!range.empty()) {
    spec.x.Add(lo);
    spec.x.Add(hi);
    spec.y.Add(0);
    for (size_t si = 0; si < samples.size(); ++si) {
      for (double v : values_of(samples[si])) {
        if (!std::isfinite(v)) continue;
        const int b = static_cast<int>(
            std::clamp(std::floor((v - lo) / width), 0.0, bins - 1.0));
        spec.y.Add(static_cast<double>(++counts[si][b]));
      }
    }
    for (const auto& h : opt.h_lines) spec.y.Add(h.first);
  }
  const std::vector<LegendItem> legend =
      LegendFor(samples, LegendItem::Swatch::kBox);
  return RenderFrame(opt, spec, legend, [&](const Frame& f, std::string* out) {
    const double base = f.Y(0);
    for (size_t si = 0; si < samples.size(); ++si) {
      std::string d;
      for (int b = 0; b < bins; ++b) {
        if (counts[si][b] == 0) continue;
        const double x0 = f.X(lo + b * width);
        const double x1 = f.X(b + 1 == bins ? hi : lo + (b + 1) * width);
        const double y = f.Y(static_cast<double>(counts[si][b]));
        absl::StrAppend(&d, "M", Px(x0), " ", Px(base), "V", Px(y), "H", Px(x1),
                        "V", Px(base), "Z");
      }
      absl::StrAppend(out, "<g class=\"series\" data-name=\"",
                      Escape(samples[si].name), "\">\n");
      if (!d.empty()) {
        absl::StrAppend(out, "<path class=\"bars\" d=\"", d, "\" fill=\"",
                        SeriesColor(si), "\" fill-opacity=\"0.4\" stroke=\"",
                        SeriesColor(si),
                        "\" stroke-width=\"1\" stroke-linejoin=\"round\"/>\n");
      }
      out->append("</g>\n");
    }
  });
}

std::string HeatMapSvg(const std::vector<std::vector<double>>& values,
                       const std::vector<std::string>& row_labels,
                       const std::vector<std::string>& col_labels,
                       const ChartOptions& opt) {
  const double width = std::max(opt.width, 240);
  const double height = std::max(opt.height, 180);
  size_t cols = col_labels.size();
  for (const auto& row : values) cols = std::max(cols, row.size());
  const size_t rows = std::max(values.size(), row_labels.size());
  auto cell = [&](size_t r, size_t c) {
    return r < values.size() && c < values[r].size()
               ? values[r][c]
               : std::numeric_limits<double>::quiet_NaN();
  };
  Range range;
  bool integers = true;
  for (const auto& row : values) {
    for (double v : row) {
      range.Add(v);
      if (std::isfinite(v))
        integers &= v == std::round(v) && std::abs(v) < 1e15;
    }
  }

  // Cell values: enough decimals to tell apart values 1/50 of the range
  // apart (or for three significant digits when all are equal), none for
  // integers, SI suffixes for big ones.
  const double abs_max =
      range.empty() ? 0.0 : std::max(std::abs(range.lo), std::abs(range.hi));
  int decimals = 0;
  if (!integers && range.hi > range.lo) {
    decimals = std::min(DecimalsFor(NiceStep((range.hi - range.lo) / 50)), 4);
  } else if (!integers && abs_max > 0) {
    decimals =
        std::clamp(2 - static_cast<int>(std::floor(std::log10(abs_max))), 0, 4);
  }
  // big values share one SI suffix and precision: "12.3k", "0.6k", "-7.0k"
  int si = 0;
  if (abs_max >= 1e4 && abs_max < 1e15) {
    si =
        std::clamp(static_cast<int>(std::floor(std::log10(abs_max) / 3)), 1, 4);
    const double scale = std::pow(10.0, 3 * si);
    decimals =
        range.hi > range.lo
            ? std::min(
                  DecimalsFor(NiceStep((range.hi - range.lo) / 50) / scale), 2)
            : 1;
  }
  // tiny or astronomic ones get a mantissa and an exponent: "3.5e-6"
  const bool scientific = abs_max > 0 && (abs_max < 1e-3 || abs_max >= 1e15);
  const double sci_step =
      range.hi > range.lo ? NiceStep((range.hi - range.lo) / 50)
                          : std::pow(10.0, std::floor(std::log10(abs_max)) - 2);
  auto format_value = [&](double v) -> std::string {
    if (scientific) return FormatTick(v, sci_step, abs_max);
    if (si == 0) return Fixed(v, decimals);
    if (v == 0) return "0";
    constexpr std::array<absl::string_view, 5> kSuffix = {"", "k", "M", "G",
                                                          "T"};
    return absl::StrCat(Fixed(v / std::pow(10.0, 3 * si), decimals),
                        kSuffix[si]);
  };

  std::vector<std::string> rlabels(rows), clabels(cols);
  double row_label_w = 0, col_label_w = 0;
  for (size_t r = 0; r < rows; ++r) {
    if (r < row_labels.size()) rlabels[r] = Truncate(row_labels[r], 28);
    row_label_w = std::max(row_label_w, TextWidth(rlabels[r], kFontSize));
  }
  for (size_t c = 0; c < cols; ++c) {
    if (c < col_labels.size()) clabels[c] = Truncate(col_labels[c], 24);
    col_label_w = std::max(col_label_w, TextWidth(clabels[c], kFontSize));
  }

  // Layout: row labels | cells | colour bar with its tick labels.
  const double top = TitleHeight(opt) + 4;
  double left =
      14 + (opt.y_label.empty() ? 0 : 22) + row_label_w + (rows > 0 ? 8 : 0);
  Axis bar_axis;
  double bar_label_w = 0;
  if (!range.empty()) {
    bar_axis = MakeAxis(range.lo, range.hi, 5, false, false);
    if (range.lo == range.hi) {  // one value: one tick in the middle
      bar_axis.ticks = {range.lo};
      bar_axis.labels = {format_value(range.lo)};
    }
    bar_label_w = bar_axis.MaxLabelWidth(kFontSize);
  }
  const double bar_w = 14;
  const double right =
      width - (range.empty() ? 16 : 18 + bar_w + 6 + bar_label_w + 12);
  double cell_w = std::max(right - left, 40.0) / std::max<size_t>(cols, 1);
  // column labels turn 45 degrees when they do not fit under their cell
  const bool rotate = col_label_w > cell_w - 6;
  if (rotate) {
    // the first label hangs left of its cell: keep it inside the chart
    const double needed = col_label_w * 0.71 + 8 - cell_w / 2;
    if (needed > left) {
      left = std::min(needed, right - 40);
      cell_w = std::max(right - left, 40.0) / std::max<size_t>(cols, 1);
    }
  }
  const double col_label_h = cols == 0 ? 0
                             : rotate  ? col_label_w * 0.71 + 14
                                       : 20;
  const double bottom = std::max(
      height - (10 + col_label_h + (opt.x_label.empty() ? 0 : 24)), top + 40);
  const double cell_h = rows > 0 ? (bottom - top) / rows : bottom - top;

  std::string out;
  OpenSvg(&out, width, height);
  Title(&out, opt, width / 2);
  if (rows == 0 || cols == 0) {
    Text(&out, (left + right) / 2, (top + bottom) / 2 + 5, "no data", "middle",
         "fill=\"#999999\" font-size=\"14\" class=\"no-data\"");
    CloseSvg(&out);
    return out;
  }

  // the cells, with their values in a size that fits
  int max_chars = 1;
  for (size_t r = 0; r < rows; ++r) {
    for (size_t c = 0; c < cols; ++c) {
      if (std::isfinite(cell(r, c))) {
        max_chars = std::max(max_chars,
                             static_cast<int>(format_value(cell(r, c)).size()));
      }
    }
  }
  const double value_size =
      std::min({12.0, cell_h * 0.45, (cell_w - 4) / (max_chars * kGlyphWidth)});
  const double span = range.hi - range.lo;
  out.append("<g class=\"cells\">\n");
  for (size_t r = 0; r < rows; ++r) {
    for (size_t c = 0; c < cols; ++c) {
      const double v = cell(r, c);
      const double x = left + c * cell_w;
      const double y = top + r * cell_h;
      const bool finite = std::isfinite(v);
      const Rgb color = Viridis(span > 0 ? (v - range.lo) / span : 0.5);
      absl::StrAppend(&out, "<rect class=\"cell\" x=\"", Px(x), "\" y=\"",
                      Px(y), "\" width=\"", Px(cell_w), "\" height=\"",
                      Px(cell_h), "\" fill=\"",
                      finite ? Hex(color) : std::string(kMissing),
                      "\" stroke=\"#ffffff\" stroke-width=\"1\"/>\n");
      if (finite && value_size >= 6) {
        Text(&out, x + cell_w / 2, y + cell_h / 2 + value_size * 0.36,
             format_value(v), "middle",
             absl::StrCat("class=\"cell-value\" font-size=\"", Px(value_size),
                          "\" fill=\"",
                          Luminance(color) > 0.45 ? "#1a1a1a" : "#ffffff",
                          "\""));
      }
    }
  }
  out.append("</g>\n<g class=\"axes\">\n");
  const std::string label_attrs =
      absl::StrCat("fill=\"", kInk, "\" class=\"row-label\"");
  for (size_t r = 0; r < rows; ++r) {
    Text(&out, left - 8, top + (r + 0.5) * cell_h + 4, rlabels[r], "end",
         label_attrs);
  }
  for (size_t c = 0; c < cols; ++c) {
    const double x = left + (c + 0.5) * cell_w;
    if (rotate) {
      Text(&out, 0, 0, clabels[c], "end",
           absl::StrCat("fill=\"", kInk,
                        "\" class=\"col-label\" transform=\"translate(",
                        Px(x + 4), " ", Px(bottom + 10), ") rotate(-45)\""));
    } else {
      Text(&out, x, bottom + 17, clabels[c], "middle",
           absl::StrCat("fill=\"", kInk, "\" class=\"col-label\""));
    }
  }
  const std::string axis_label_attrs =
      absl::StrCat("font-size=\"", Px(kAxisLabelSize), "\" fill=\"", kInk,
                   "\" class=\"axis-label\"");
  if (!opt.x_label.empty()) {
    Text(&out, (left + left + cols * cell_w) / 2, height - 14, opt.x_label,
         "middle", axis_label_attrs);
  }
  if (!opt.y_label.empty()) {
    Text(&out, 0, 0, opt.y_label, "middle",
         absl::StrCat(axis_label_attrs, " transform=\"translate(20 ",
                      Px((top + bottom) / 2), ") rotate(-90)\""));
  }
  out.append("</g>\n");

  // the colour bar: a gradient from the smallest (bottom) to the largest value
  if (!range.empty()) {
    const double bx = left + cols * cell_w + 18;
    out.append(
        "<defs><linearGradient id=\"viridis\" x1=\"0\" y1=\"1\" "
        "x2=\"0\" y2=\"0\">");
    for (size_t i = 0; i < kViridis.size(); ++i) {
      const double t = static_cast<double>(i) / (kViridis.size() - 1);
      absl::StrAppend(&out, "<stop offset=\"", Px(t), "\" stop-color=\"",
                      Hex(span > 0 ? kViridis[i] : Viridis(0.5)), "\"/>");
    }
    out.append("</linearGradient></defs>\n<g class=\"color-bar\">\n");
    absl::StrAppend(&out, "<rect x=\"", Px(bx), "\" y=\"", Px(top),
                    "\" width=\"", Px(bar_w), "\" height=\"", Px(bottom - top),
                    "\" fill=\"url(#viridis)\"/>\n");
    for (size_t i = 0; i < bar_axis.ticks.size(); ++i) {
      const double y = span > 0 ? bar_axis.Map(bar_axis.ticks[i], bottom, top)
                                : (top + bottom) / 2;
      Line(&out, bx + bar_w, y, bx + bar_w + 4, y, kAxis, 1);
      Text(&out, bx + bar_w + 7, y + 4, bar_axis.labels[i], "start",
           absl::StrCat("fill=\"", kMuted, "\" class=\"tick-label bar\""));
    }
    out.append("</g>\n");
  }
  CloseSvg(&out);
  return out;
}

absl::Status WriteSvg(const std::string& path, const std::string& svg) {
  return WriteFileAtomically(path, svg);
}

}  // namespace vte
