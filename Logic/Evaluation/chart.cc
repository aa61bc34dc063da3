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
  const int left = 90, right = 20, top = 44, bottom = 64;
  const cv::Rect plot(left, top, chart.size.width - left - right, chart.size.height - top - bottom);

  // Data ranges.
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
  auto px = [&](double x) { return plot.x + (x - x0) / (x1 - x0) * plot.width; };
  auto py = [&](double y) { return plot.y + plot.height - (y - y0) / (y1 - y0) * plot.height; };

  // Grid and ticks.
  const std::vector<double> yticks = NiceTicks(y0, y1, 7);
  const double ystep = yticks.size() > 1 ? yticks[1] - yticks[0] : 1.0;
  for (double v : yticks) {
    if (v < y0 || v > y1) continue;
    const int y = static_cast<int>(std::lround(py(v)));
    cv::line(image, {plot.x, y}, {plot.x + plot.width, y}, kGrey, 1);
    cv::line(image, {plot.x - 5, y}, {plot.x, y}, kBlack, 1);
    PutText(image, TickLabel(v, ystep), {plot.x - 8, y}, 0.45, 1, kBlack, 1, true);
  }
  if (!chart.x_categories.empty()) {
    for (std::size_t i = 0; i < chart.x_categories.size(); ++i) {
      const int x = static_cast<int>(std::lround(px(static_cast<double>(i))));
      cv::line(image, {x, plot.y + plot.height}, {x, plot.y + plot.height + 5}, kBlack, 1);
      PutText(image, chart.x_categories[i], {x, plot.y + plot.height + 20}, 0.42, 1, kBlack, 0);
    }
  } else {
    const std::vector<double> xticks = NiceTicks(x0, x1, 8);
    const double xstep = xticks.size() > 1 ? xticks[1] - xticks[0] : 1.0;
    for (double v : xticks) {
      if (v < x0 || v > x1) continue;
      const int x = static_cast<int>(std::lround(px(v)));
      cv::line(image, {x, plot.y}, {x, plot.y + plot.height}, kGrey, 1);
      cv::line(image, {x, plot.y + plot.height}, {x, plot.y + plot.height + 5}, kBlack, 1);
      PutText(image, TickLabel(v, xstep), {x, plot.y + plot.height + 20}, 0.45, 1, kBlack, 0);
    }
  }
  if (y0 < 0 && y1 > 0) cv::line(image, {plot.x, int(py(0))}, {plot.x + plot.width, int(py(0))}, kDarkGrey, 1);

  // Series, clipped to the plot.
  cv::Mat canvas = image(plot);
  auto local = [&](double x, double y) { return cv::Point2d(px(x) - plot.x, py(y) - plot.y); };
  for (const auto& s : chart.series) {
    switch (s.kind) {
      case ChartSeries::Kind::kLine:
        for (std::size_t i = 1; i < s.x.size() && i < s.y.size(); ++i) {
          if (s.dashed) DashedLine(canvas, local(s.x[i - 1], s.y[i - 1]), local(s.x[i], s.y[i]), s.color, 2);
          else cv::line(canvas, local(s.x[i - 1], s.y[i - 1]), local(s.x[i], s.y[i]), s.color, 2, cv::LINE_AA);
        }
        for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
          cv::circle(canvas, local(s.x[i], s.y[i]), 3, s.color, cv::FILLED, cv::LINE_AA);
        break;
      case ChartSeries::Kind::kPoints:
        for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
          cv::circle(canvas, local(s.x[i], s.y[i]), 3, s.color, cv::FILLED, cv::LINE_AA);
        break;
      case ChartSeries::Kind::kBars:
        for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
          const cv::Point2d a = local(s.x[i] - s.bar_width / 2, std::max(0.0, y0));
          const cv::Point2d b = local(s.x[i] + s.bar_width / 2, s.y[i]);
          cv::rectangle(canvas, cv::Point(cvRound(a.x), cvRound(a.y)), cv::Point(cvRound(b.x) - 1, cvRound(b.y)),
                        s.color, cv::FILLED);
          if (s.value_labels) {
            const std::string text = s.y[i] < 0.1 ? fmt::format("{:.3f}", s.y[i]) : fmt::format("{:.2f}", s.y[i]);
            PutText(canvas, text, cv::Point(cvRound((a.x + b.x) / 2), cvRound(std::min(a.y, b.y)) - 4), 0.36, 1,
                    kBlack, 0);
          }
        }
        break;
      case ChartSeries::Kind::kStep:
        for (std::size_t i = 0; i + 1 < s.x.size() && i < s.y.size(); ++i) {
          const double prev = i == 0 ? 0.0 : s.y[i - 1];
          cv::line(canvas, local(s.x[i], prev), local(s.x[i], s.y[i]), s.color, 2, cv::LINE_AA);
          cv::line(canvas, local(s.x[i], s.y[i]), local(s.x[i + 1], s.y[i]), s.color, 2, cv::LINE_AA);
        }
        if (!s.y.empty() && s.x.size() > s.y.size())
          cv::line(canvas, local(s.x[s.y.size()], s.y.back()), local(s.x[s.y.size()], 0.0), s.color, 2,
                   cv::LINE_AA);
        break;
      case ChartSeries::Kind::kHorizontalLine:
        if (!s.y.empty()) {
          const cv::Point2d a = local(x0, s.y[0]), b = local(x1, s.y[0]);
          if (s.dashed) DashedLine(canvas, a, b, s.color, 2);
          else cv::line(canvas, a, b, s.color, 2, cv::LINE_AA);
        }
        break;
    }
  }
  cv::rectangle(image, plot, kBlack, 1);

  // Title, axis labels.
  PutText(image, chart.title, {chart.size.width / 2, 28}, 0.65, 2, kBlack, 0);
  PutText(image, chart.x_label, {plot.x + plot.width / 2, chart.size.height - 14}, 0.55, 1, kBlack, 0);
  if (!chart.y_label.empty()) {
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

  // Legend, top right inside the plot.
  std::vector<const ChartSeries*> entries;
  int width = 0;
  for (const auto& s : chart.series) {
    if (s.name.empty()) continue;
    entries.push_back(&s);
    int baseline = 0;
    width = std::max(width, cv::getTextSize(s.name, kFont, 0.45, 1, &baseline).width);
  }
  if (!entries.empty()) {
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
          if (s.dashed) DashedLine(image, a, b, s.color, 2);
          else cv::line(image, a, b, s.color, 2, cv::LINE_AA);
      }
      PutText(image, s.name, {b.x + 8, y}, 0.45, 1, kBlack, -1, true);
    }
  }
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
