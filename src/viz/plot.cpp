#include "aquaev/viz/plot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "aquaev/core/error.hpp"

namespace aquaev::viz {
namespace {

// Layout of one panel in pixels (fixed drawing geometry, not tunables of any algorithm).
constexpr int kMarginLeft = 78;
constexpr int kMarginRight = 18;
constexpr int kMarginTop = 32;
constexpr int kMarginBottom = 52;
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTickScale = 0.42;
constexpr double kLabelScale = 0.48;
constexpr double kTitleScale = 0.55;
constexpr int kTickLen = 5;

const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrid(228, 228, 228);
const cv::Scalar kAxis(60, 60, 60);
const cv::Scalar kVline(140, 140, 140);

// Matplotlib's "tab10" palette, BGR.
const std::array<cv::Scalar, 10> kPalette = {cv::Scalar(180, 119, 31),  cv::Scalar(14, 127, 255),
                                             cv::Scalar(44, 160, 44),   cv::Scalar(40, 39, 214),
                                             cv::Scalar(189, 103, 148), cv::Scalar(75, 86, 140),
                                             cv::Scalar(194, 119, 227), cv::Scalar(127, 127, 127),
                                             cv::Scalar(34, 189, 188),  cv::Scalar(207, 190, 23)};

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  [[nodiscard]] bool valid() const { return lo <= hi; }
  [[nodiscard]] double span() const { return hi - lo; }
};

/// Widens an empty or one-value range so that it can be drawn.
void widen_degenerate(Range& r, double fallback_lo, double fallback_hi) {
  if (!r.valid()) {
    r.lo = fallback_lo;
    r.hi = fallback_hi;
    return;
  }
  if (r.span() <= std::max(std::abs(r.lo), std::abs(r.hi)) * 1e-12) {
    const double d = r.lo == 0.0 ? 1.0 : std::abs(r.lo) * 0.1;
    r.lo -= d;
    r.hi += d;
  }
}

/// 1, 2 or 5 times a power of ten, close to span / target_ticks.
double nice_step(double span, int target_ticks) {
  const double raw = span / std::max(1, target_ticks);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  const double nice = f < 1.5 ? 1.0 : (f < 3.5 ? 2.0 : (f < 7.5 ? 5.0 : 10.0));
  return nice * mag;
}

/// Tick label for value v on an axis whose ticks are `step` apart.
std::string tick_label(double v, double step) {
  char buf[64];
  if (std::abs(v) < step * 1e-9) v = 0.0;  // avoid "-0" and 1e-17 at the origin
  const double a = std::max(std::abs(v), step);
  if (a >= 1e6 || step < 1e-4) {
    std::snprintf(buf, sizeof(buf), "%.3g", v);
  } else {
    const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
    std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  }
  return buf;
}

struct Axis {
  double lo = 0.0, hi = 1.0;  // in axis space (log10(x) when log)
  bool log = false;
  std::vector<double> ticks;  // in axis space
  std::vector<std::string> labels;
};

void make_linear_ticks(Axis& a, int target) {
  const double step = nice_step(a.hi - a.lo, target);
  const double first = std::ceil(a.lo / step - 1e-9) * step;
  for (double t = first; t <= a.hi + step * 1e-9; t += step) {
    a.ticks.push_back(t);
    a.labels.push_back(tick_label(t, step));
    if (a.ticks.size() > 50) break;
  }
}

void make_log_ticks(Axis& a) {
  const int d0 = static_cast<int>(std::ceil(a.lo - 1e-9));
  const int d1 = static_cast<int>(std::floor(a.hi + 1e-9));
  const int decades = d1 - d0 + 1;
  const int stride = std::max(1, decades / 8);
  for (int d = d0; d <= d1; d += stride) {
    a.ticks.push_back(d);
    char buf[32];
    if (d >= -3 && d <= 4) {
      std::snprintf(buf, sizeof(buf), "%g", std::pow(10.0, d));
    } else {
      std::snprintf(buf, sizeof(buf), "1e%d", d);
    }
    a.labels.emplace_back(buf);
  }
  if (decades <= 2) {  // too few decades: add 2x and 5x ticks
    for (int d = d0 - 1; d <= d1; ++d) {
      for (double m : {2.0, 5.0}) {
        const double t = d + std::log10(m);
        if (t >= a.lo && t <= a.hi) {
          a.ticks.push_back(t);
          a.labels.push_back(tick_label(std::pow(10.0, t), std::pow(10.0, d)));
        }
      }
    }
  }
}

/// Draws text with its anchor at (x, y): h_align -1/0/1 = left/centre/right, v_align likewise
/// for top/middle/baseline-bottom.
void put_text(cv::Mat& img, const std::string& s, cv::Point p, double scale, int h_align,
              int v_align, const cv::Scalar& color = kBlack) {
  if (s.empty()) return;
  int base = 0;
  const cv::Size sz = cv::getTextSize(s, kFont, scale, 1, &base);
  int x = p.x;
  if (h_align == 0) x -= sz.width / 2;
  if (h_align == 1) x -= sz.width;
  int y = p.y;  // baseline
  if (v_align == -1) y += sz.height;
  if (v_align == 0) y += sz.height / 2;
  cv::putText(img, s, {x, y}, kFont, scale, color, 1, cv::LINE_AA);
}

/// Draws text rotated by 90 degrees (reading bottom to top), centred on c.
void put_text_vertical(cv::Mat& img, const std::string& s, cv::Point c, double scale) {
  if (s.empty()) return;
  int base = 0;
  const cv::Size sz = cv::getTextSize(s, kFont, scale, 1, &base);
  cv::Mat tmp(sz.height + base + 4, sz.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(tmp, s, {2, sz.height + 2}, kFont, scale, kBlack, 1, cv::LINE_AA);
  cv::Mat rot;
  cv::rotate(tmp, rot, cv::ROTATE_90_COUNTERCLOCKWISE);
  cv::Rect dst(c.x - rot.cols / 2, c.y - rot.rows / 2, rot.cols, rot.rows);
  const cv::Rect bounds(0, 0, img.cols, img.rows);
  const cv::Rect clipped = dst & bounds;
  if (clipped.area() <= 0) return;
  const cv::Rect src(clipped.x - dst.x, clipped.y - dst.y, clipped.width, clipped.height);
  rot(src).copyTo(img(clipped));
}

/// Pixel coordinate of an axis-space value, clamped far outside so that int conversion is safe.
double to_px(double v, const Axis& a, double px0, double px1) {
  const double u = (v - a.lo) / (a.hi - a.lo);
  return std::clamp(px0 + u * (px1 - px0), -1e5, 1e5);
}

bool usable(double x, double y, bool log_x) {
  return std::isfinite(x) && std::isfinite(y) && (!log_x || x > 0.0);
}

void draw_panel(cv::Mat& img, const Panel& panel) {
  const int W = img.cols;
  const int H = img.rows;
  const cv::Rect area(kMarginLeft, kMarginTop, std::max(10, W - kMarginLeft - kMarginRight),
                      std::max(10, H - kMarginTop - kMarginBottom));

  // Data ranges over the finite points.
  Range rx, ry;
  for (const Series& s : panel.series) {
    const std::size_t n = std::min(s.x.size(), s.y.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (!usable(s.x[i], s.y[i], panel.log_x)) continue;
      rx.add(panel.log_x ? std::log10(s.x[i]) : s.x[i]);
      ry.add(s.y[i]);
    }
  }
  const bool has_data = rx.valid();
  for (double v : panel.vlines) {
    if (std::isfinite(v) && (!panel.log_x || v > 0.0) && has_data) {
      rx.add(panel.log_x ? std::log10(v) : v);
    }
  }
  widen_degenerate(rx, panel.log_x ? 0.0 : 0.0, 1.0);
  widen_degenerate(ry, 0.0, 1.0);
  // 4% padding so that curves do not sit on the frame.
  const double padx = panel.log_x ? 0.02 * rx.span() : 0.04 * rx.span();
  const double pady = 0.06 * ry.span();
  rx.lo -= padx;
  rx.hi += padx;
  ry.lo -= pady;
  ry.hi += pady;

  if (panel.equal_axes) {  // same units per pixel on both axes: widen the tighter axis
    const double sx = rx.span() / area.width;
    const double sy = ry.span() / area.height;
    if (sx > sy) {
      const double c = 0.5 * (ry.lo + ry.hi);
      ry.lo = c - 0.5 * sx * area.height;
      ry.hi = c + 0.5 * sx * area.height;
    } else {
      const double c = 0.5 * (rx.lo + rx.hi);
      rx.lo = c - 0.5 * sy * area.width;
      rx.hi = c + 0.5 * sy * area.width;
    }
  }

  Axis ax{rx.lo, rx.hi, panel.log_x, {}, {}};
  Axis ay{ry.lo, ry.hi, false, {}, {}};
  if (panel.log_x) {
    make_log_ticks(ax);
  } else {
    make_linear_ticks(ax, std::max(3, area.width / 90));
  }
  make_linear_ticks(ay, std::max(3, area.height / 55));

  const double x0 = area.x, x1 = area.x + area.width;
  const double y0 = area.y + area.height, y1 = area.y;  // y grows upwards

  // Grid and ticks.
  for (std::size_t i = 0; i < ax.ticks.size(); ++i) {
    const int px = static_cast<int>(std::lround(to_px(ax.ticks[i], ax, x0, x1)));
    cv::line(img, {px, area.y}, {px, area.y + area.height}, kGrid, 1);
    cv::line(img, {px, area.y + area.height}, {px, area.y + area.height + kTickLen}, kAxis, 1);
    put_text(img, ax.labels[i], {px, area.y + area.height + kTickLen + 3}, kTickScale, 0, -1);
  }
  for (std::size_t i = 0; i < ay.ticks.size(); ++i) {
    const int py = static_cast<int>(std::lround(to_px(ay.ticks[i], ay, y0, y1)));
    cv::line(img, {area.x, py}, {area.x + area.width, py}, kGrid, 1);
    cv::line(img, {area.x - kTickLen, py}, {area.x, py}, kAxis, 1);
    put_text(img, ay.labels[i], {area.x - kTickLen - 3, py}, kTickScale, 1, 0);
  }

  // Curves, drawn into the plot area only (the sub-image clips them).
  cv::Mat plot = img(area);
  auto local = [&](double x, double y) {
    const double xv = panel.log_x ? std::log10(x) : x;
    return cv::Point(static_cast<int>(std::lround(to_px(xv, ax, x0, x1) - area.x)),
                     static_cast<int>(std::lround(to_px(y, ay, y0, y1) - area.y)));
  };
  for (double v : panel.vlines) {
    if (!std::isfinite(v) || (panel.log_x && v <= 0.0)) continue;
    const cv::Point top = local(v, ay.hi);
    for (int y = 0; y < area.height; y += 8) {  // dashed
      cv::line(plot, {top.x, y}, {top.x, std::min(area.height, y + 4)}, kVline, 1);
    }
  }
  int auto_color = 0;
  std::vector<std::pair<std::string, cv::Scalar>> legend;
  std::vector<std::pair<bool, bool>> legend_style;
  for (const Series& s : panel.series) {
    const int ci = s.color >= 0 ? s.color : auto_color++;
    const cv::Scalar col = palette_color(ci);
    const int thick = std::clamp(s.thickness, 1, 20);
    const std::size_t n = std::min(s.x.size(), s.y.size());
    bool have_prev = false;
    cv::Point prev;
    for (std::size_t i = 0; i < n; ++i) {
      if (!usable(s.x[i], s.y[i], panel.log_x)) {
        have_prev = false;
        continue;
      }
      const cv::Point p = local(s.x[i], s.y[i]);
      if (s.line && have_prev) cv::line(plot, prev, p, col, thick, cv::LINE_AA);
      if (s.markers) cv::circle(plot, p, thick + 1, col, cv::FILLED, cv::LINE_AA);
      prev = p;
      have_prev = true;
    }
    if (!s.label.empty()) {
      legend.emplace_back(s.label, col);
      legend_style.emplace_back(s.line, s.markers);
    }
  }
  if (!has_data) {
    put_text(img, "no data", {area.x + area.width / 2, area.y + area.height / 2}, kLabelScale, 0, 0,
             kVline);
  }

  // Frame, labels, title.
  cv::rectangle(img, area, kAxis, 1);
  put_text(img, panel.xlabel, {area.x + area.width / 2, H - 8}, kLabelScale, 0, 1);
  put_text_vertical(img, panel.ylabel, {14, area.y + area.height / 2}, kLabelScale);
  put_text(img, panel.title, {area.x + area.width / 2, 10}, kTitleScale, 0, -1);

  // Legend box in the top-right corner of the plot area.
  if (!legend.empty()) {
    int wmax = 0, hline = 0, base = 0;
    for (const auto& [label, col] : legend) {
      const cv::Size sz = cv::getTextSize(label, kFont, kTickScale, 1, &base);
      wmax = std::max(wmax, sz.width);
      hline = std::max(hline, sz.height + base + 4);
    }
    const int bw = wmax + 40, bh = hline * static_cast<int>(legend.size()) + 8;
    const cv::Rect box(area.x + area.width - bw - 6, area.y + 6, bw, bh);
    cv::Mat roi = img(box & cv::Rect(0, 0, W, H));
    roi.convertTo(roi, -1, 0.15, 255.0 * 0.85);  // translucent white
    cv::rectangle(img, box, kGrid, 1);
    for (std::size_t i = 0; i < legend.size(); ++i) {
      const int cy = box.y + 4 + hline * static_cast<int>(i) + hline / 2;
      const cv::Scalar& col = legend[i].second;
      if (legend_style[i].first || !legend_style[i].second) {
        cv::line(img, {box.x + 6, cy}, {box.x + 28, cy}, col, 2, cv::LINE_AA);
      }
      if (legend_style[i].second)
        cv::circle(img, {box.x + 17, cy}, 3, col, cv::FILLED, cv::LINE_AA);
      put_text(img, legend[i].first, {box.x + 34, cy}, kTickScale, -1, 0);
    }
  }
}

}  // namespace

int palette_size() { return static_cast<int>(kPalette.size()); }

cv::Scalar palette_color(int i) {
  const int n = palette_size();
  return kPalette[static_cast<std::size_t>(((i % n) + n) % n)];
}

cv::Mat render(const std::vector<Panel>& panels, int cols, int panel_width, int panel_height) {
  cols = std::max(1, cols);
  panel_width = std::max(160, panel_width);
  panel_height = std::max(120, panel_height);
  const int n = std::max<int>(1, static_cast<int>(panels.size()));
  const int c = std::min(cols, n);
  const int rows = (n + c - 1) / c;
  cv::Mat img(rows * panel_height, c * panel_width, CV_8UC3, cv::Scalar(255, 255, 255));
  for (std::size_t i = 0; i < panels.size(); ++i) {
    const int r = static_cast<int>(i) / c;
    const int k = static_cast<int>(i) % c;
    cv::Mat sub = img(cv::Rect(k * panel_width, r * panel_height, panel_width, panel_height));
    draw_panel(sub, panels[i]);
  }
  return img;
}

void save_png(const std::string& path, const std::vector<Panel>& panels, int cols, int panel_width,
              int panel_height) {
  const cv::Mat img = render(panels, cols, panel_width, panel_height);
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", img, png)) throw InputError("cannot encode plot for '" + path + "'");
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InputError("cannot write plot '" + path + "': cannot open the file");
  out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  out.close();
  if (!out) throw InputError("cannot write plot '" + path + "': write failed");
}

}  // namespace aquaev::viz
