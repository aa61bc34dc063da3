// OpenCV chart rendering (see chart.h).
#include "Evaluation/chart.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace nir {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
const cv::Scalar kBlack(0, 0, 0), kGrey(200, 200, 200), kDarkGrey(90, 90, 90), kWhite(255, 255, 255);

double NiceNumber(double x, bool round) {
  const double exponent = std::floor(std::log10(x));
  const double fraction = x / std::pow(10.0, exponent);
  double nice;
  if (round) nice = fraction < 1.5 ? 1 : fraction < 3 ? 2 : fraction < 7 ? 5 : 10;
  else nice = fraction <= 1 ? 1 : fraction <= 2 ? 2 : fraction <= 5 ? 5 : 10;
  return nice * std::pow(10.0, exponent);
}

std::string TickLabel(double v, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  if (std::abs(v) < step * 1e-6) v = 0.0;
  return fmt::format("{:.{}f}", v, decimals);
}

void PutText(cv::Mat& image, const std::string& text, cv::Point origin, double scale, int thickness,
             const cv::Scalar& color, int align /*-1 left, 0 centre, 1 right*/, bool vcentre = false) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, thickness, &baseline);
  if (align == 0) origin.x -= size.width / 2;
  if (align == 1) origin.x -= size.width;
  if (vcentre) origin.y += size.height / 2;
  cv::putText(image, text, origin, kFont, scale, color, thickness, cv::LINE_AA);
}

void DashedLine(cv::Mat& image, cv::Point2d a, cv::Point2d b, const cv::Scalar& color, int thickness) {
  const double length = cv::norm(b - a);
  const double dash = 10.0, gap = 6.0;
  for (double s = 0.0; s < length; s += dash + gap) {
    const double e = std::min(length, s + dash);
    cv::line(image, a + (b - a) * (s / length), a + (b - a) * (e / length), color, thickness, cv::LINE_AA);
  }
}


// The data window [x0, x1] x [y0, y1] and its map onto the plot rectangle of the image.
struct PlotFrame {
  cv::Rect plot;
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  double X(double x) const { return plot.x + (x - x0) / (x1 - x0) * plot.width; }
  double Y(double y) const { return plot.y + plot.height - (y - y0) / (y1 - y0) * plot.height; }
  // In the plot's own pixels: series are drawn into the plot's sub-image, clipped to it.
  cv::Point2d Local(double x, double y) const { return cv::Point2d(X(x) - plot.x, Y(y) - plot.y); }
};

// The data ranges (bars and steps from 0, a margin above and below unless the chart fixes them).
PlotFrame PlotFrameFor(const Chart& chart) {
  const int left = 90, right = 20, top = 44, bottom = 64;
  PlotFrame f;
  f.plot = cv::Rect(left, top, chart.size.width - left - right, chart.size.height - top - bottom);
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  bool has_bars = false;
  for (const auto& s : chart.series) {
    if (s.kind == ChartSeries::Kind::kHorizontalLine) {
      if (!s.y.empty()) y0 = std::min(y0, s.y[0]), y1 = std::max(y1, s.y[0]);
      continue;
    }
    for (double v : s.x) {
      const double half = s.kind == ChartSeries::Kind::kBars ? s.bar_width / 2 : 0.0;
      x0 = std::min(x0, v - half);
      x1 = std::max(x1, v + half);
    }
    for (double v : s.y) y0 = std::min(y0, v), y1 = std::max(y1, v);
    has_bars = has_bars || s.kind == ChartSeries::Kind::kBars || s.kind == ChartSeries::Kind::kStep;
  }
  if (!chart.x_categories.empty()) {
    x0 = -0.5;
    x1 = chart.x_categories.size() - 0.5;
  }
  if (!std::isfinite(x0)) x0 = 0, x1 = 1;
  if (!std::isfinite(y0)) y0 = 0, y1 = 1;
  if (has_bars) y0 = std::min(0.0, y0);
  if (chart.x_range) std::tie(x0, x1) = *chart.x_range;
  if (chart.y_range) {
    std::tie(y0, y1) = *chart.y_range;
  } else {
    const double pad = 0.06 * (y1 - y0 > 0 ? y1 - y0 : 1.0);
    if (!(has_bars && y0 == 0.0)) y0 -= pad;
    y1 += pad;
  }
  if (x1 <= x0) x1 = x0 + 1;
  if (y1 <= y0) y1 = y0 + 1;
  f.x0 = x0, f.x1 = x1, f.y0 = y0, f.y1 = y1;
  return f;
}

// A tick mark below the plot at image column x, with its label.
void XTick(cv::Mat& image, const cv::Rect& plot, int x, const std::string& label, double scale) {
  cv::line(image, {x, plot.y + plot.height}, {x, plot.y + plot.height + 5}, kBlack, 1);
  PutText(image, label, {x, plot.y + plot.height + 20}, scale, 1, kBlack, 0);
}

// Grid lines, ticks and tick labels (categories on x if the chart has them), and the y = 0 line.
void DrawGrid(cv::Mat& image, const Chart& chart, const PlotFrame& f) {
  const cv::Rect& plot = f.plot;
  const std::vector<double> yticks = NiceTicks(f.y0, f.y1, 7);
  const double ystep = yticks.size() > 1 ? yticks[1] - yticks[0] : 1.0;
  for (double v : yticks) {
    if (v < f.y0 || v > f.y1) continue;
    const int y = static_cast<int>(std::lround(f.Y(v)));
    cv::line(image, {plot.x, y}, {plot.x + plot.width, y}, kGrey, 1);
    cv::line(image, {plot.x - 5, y}, {plot.x, y}, kBlack, 1);
    PutText(image, TickLabel(v, ystep), {plot.x - 8, y}, 0.45, 1, kBlack, 1, true);
  }
  if (!chart.x_categories.empty()) {
    for (std::size_t i = 0; i < chart.x_categories.size(); ++i)
      XTick(image, plot, static_cast<int>(std::lround(f.X(static_cast<double>(i)))), chart.x_categories[i], 0.42);
  } else {
    const std::vector<double> xticks = NiceTicks(f.x0, f.x1, 8);
    const double xstep = xticks.size() > 1 ? xticks[1] - xticks[0] : 1.0;
    for (double v : xticks) {
      if (v < f.x0 || v > f.x1) continue;
      const int x = static_cast<int>(std::lround(f.X(v)));
      cv::line(image, {x, plot.y}, {x, plot.y + plot.height}, kGrey, 1);
      XTick(image, plot, x, TickLabel(v, xstep), 0.45);
    }
  }
  if (f.y0 < 0 && f.y1 > 0)
    cv::line(image, {plot.x, int(f.Y(0))}, {plot.x + plot.width, int(f.Y(0))}, kDarkGrey, 1);
}

void SolidOrDashedLine(cv::Mat& image, cv::Point2d a, cv::Point2d b, const ChartSeries& s) {
  if (s.dashed) DashedLine(image, a, b, s.color, 2);
  else cv::line(image, a, b, s.color, 2, cv::LINE_AA);
}

void DrawPoints(cv::Mat& canvas, const ChartSeries& s, const PlotFrame& f) {
  for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
    cv::circle(canvas, f.Local(s.x[i], s.y[i]), 3, s.color, cv::FILLED, cv::LINE_AA);
}

void DrawBars(cv::Mat& canvas, const ChartSeries& s, const PlotFrame& f) {
  for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
    const cv::Point2d a = f.Local(s.x[i] - s.bar_width / 2, std::max(0.0, f.y0));
    const cv::Point2d b = f.Local(s.x[i] + s.bar_width / 2, s.y[i]);
    cv::rectangle(canvas, cv::Point(cvRound(a.x), cvRound(a.y)), cv::Point(cvRound(b.x) - 1, cvRound(b.y)),
                  s.color, cv::FILLED);
    if (s.value_labels) {
      const std::string text = s.y[i] < 0.1 ? fmt::format("{:.3f}", s.y[i]) : fmt::format("{:.2f}", s.y[i]);
      PutText(canvas, text, cv::Point(cvRound((a.x + b.x) / 2), cvRound(std::min(a.y, b.y)) - 4), 0.36, 1,
              kBlack, 0);
    }
  }
}

void DrawSteps(cv::Mat& canvas, const ChartSeries& s, const PlotFrame& f) {
  for (std::size_t i = 0; i + 1 < s.x.size() && i < s.y.size(); ++i) {
    const double prev = i == 0 ? 0.0 : s.y[i - 1];
    cv::line(canvas, f.Local(s.x[i], prev), f.Local(s.x[i], s.y[i]), s.color, 2, cv::LINE_AA);
    cv::line(canvas, f.Local(s.x[i], s.y[i]), f.Local(s.x[i + 1], s.y[i]), s.color, 2, cv::LINE_AA);
  }
  if (!s.y.empty() && s.x.size() > s.y.size())
    cv::line(canvas, f.Local(s.x[s.y.size()], s.y.back()), f.Local(s.x[s.y.size()], 0.0), s.color, 2,
             cv::LINE_AA);
}

// One series into the plot's sub-image `canvas`.
void DrawSeries(cv::Mat& canvas, const ChartSeries& s, const PlotFrame& f) {
  switch (s.kind) {
    case ChartSeries::Kind::kLine:
      for (std::size_t i = 1; i < s.x.size() && i < s.y.size(); ++i)
        SolidOrDashedLine(canvas, f.Local(s.x[i - 1], s.y[i - 1]), f.Local(s.x[i], s.y[i]), s);
      DrawPoints(canvas, s, f);
      break;
    case ChartSeries::Kind::kPoints:
      DrawPoints(canvas, s, f);
      break;
    case ChartSeries::Kind::kBars:
      DrawBars(canvas, s, f);
      break;
    case ChartSeries::Kind::kStep:
      DrawSteps(canvas, s, f);
      break;
    case ChartSeries::Kind::kHorizontalLine:
      if (!s.y.empty()) SolidOrDashedLine(canvas, f.Local(f.x0, s.y[0]), f.Local(f.x1, s.y[0]), s);
      break;
  }
}

// The title above the plot, the x label below it and the y label turned a quarter to its left.
void DrawTitleAndAxisLabels(cv::Mat& image, const Chart& chart, const cv::Rect& plot) {
  PutText(image, chart.title, {chart.size.width / 2, 28}, 0.65, 2, kBlack, 0);
  PutText(image, chart.x_label, {plot.x + plot.width / 2, chart.size.height - 14}, 0.55, 1, kBlack, 0);
  if (chart.y_label.empty()) return;
  int baseline = 0;
  const cv::Size size = cv::getTextSize(chart.y_label, kFont, 0.55, 1, &baseline);
  cv::Mat label(size.height + baseline + 6, size.width + 6, CV_8UC3, kWhite);
  cv::putText(label, chart.y_label, {3, size.height + 3}, kFont, 0.55, kBlack, 1, cv::LINE_AA);
  cv::Mat rotated;
  cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int ty = std::max(0, plot.y + plot.height / 2 - rotated.rows / 2);
  const int h = std::min(rotated.rows, image.rows - ty);
  rotated(cv::Rect(0, 0, rotated.cols, h)).copyTo(image(cv::Rect(8, ty, rotated.cols, h)));
}

// The legend of the named series, top right inside the plot.
void DrawLegend(cv::Mat& image, const Chart& chart, const cv::Rect& plot) {
  std::vector<const ChartSeries*> entries;
  int width = 0;
  for (const auto& s : chart.series) {
    if (s.name.empty()) continue;
    entries.push_back(&s);
    int baseline = 0;
    width = std::max(width, cv::getTextSize(s.name, kFont, 0.45, 1, &baseline).width);
  }
  if (entries.empty()) return;
  const int row = 20, box_w = width + 50, box_h = row * static_cast<int>(entries.size()) + 8;
  const cv::Rect box(plot.x + plot.width - box_w - 8, plot.y + 8, box_w, box_h);
  cv::rectangle(image, box, kWhite, cv::FILLED);
  cv::rectangle(image, box, kDarkGrey, 1);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const ChartSeries& s = *entries[i];
    const int y = box.y + 14 + row * static_cast<int>(i);
    const cv::Point a(box.x + 8, y), b(box.x + 36, y);
    switch (s.kind) {
      case ChartSeries::Kind::kBars:
        cv::rectangle(image, {a.x, y - 6}, {b.x, y + 6}, s.color, cv::FILLED);
        break;
      case ChartSeries::Kind::kPoints:
        cv::circle(image, (a + b) / 2, 4, s.color, cv::FILLED, cv::LINE_AA);
        break;
      default:
        SolidOrDashedLine(image, a, b, s);
    }
    PutText(image, s.name, {b.x + 8, y}, 0.45, 1, kBlack, -1, true);
  }
}

}  // namespace

std::vector<double> NiceTicks(double lo, double hi, int target) {
  if (!(hi > lo)) hi = lo + 1.0;
  const double step = NiceNumber((hi - lo) / std::max(1, target - 1), true);
  std::vector<double> ticks;
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) ticks.push_back(v);
  return ticks;
}

cv::Scalar SeriesColor(int i) {
  static const cv::Scalar palette[] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44}, {40, 39, 214},
                                       {189, 103, 148}, {75, 86, 140}, {194, 119, 227}, {34, 189, 188}};
  return palette[i % 8];
}

cv::Mat RenderChart(const Chart& chart) {
  cv::Mat image(chart.size, CV_8UC3, kWhite);
  const PlotFrame frame = PlotFrameFor(chart);
  DrawGrid(image, chart, frame);
  cv::Mat canvas = image(frame.plot);
  for (const auto& s : chart.series) DrawSeries(canvas, s, frame);
  cv::rectangle(image, frame.plot, kBlack, 1);
  DrawTitleAndAxisLabels(image, chart, frame.plot);
  DrawLegend(image, chart, frame.plot);
  return image;
}

void SaveCharts(const std::vector<Chart>& charts, const std::string& path) {
  std::vector<cv::Mat> images;
  for (const auto& chart : charts) images.push_back(RenderChart(chart));
  cv::Mat stacked;
  cv::vconcat(images, stacked);
  if (!cv::imwrite(path, stacked)) throw std::runtime_error(path + ": could not write the PNG");
}

}  // namespace nir
