// Small charts drawn with OpenCV (cv::line, cv::putText) for the evaluation report: axes with "nice"
// ticks (1-2-5 steps, Heckbert, "Nice numbers for graph labels", Graphics Gems, 1990), labels, legend;
// series as lines, points, bars, step histograms or horizontal reference lines. There is no plotting
// library among the project's dependencies.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace nir {

struct ChartSeries {
  enum class Kind { kLine, kPoints, kBars, kStep, kHorizontalLine };
  ChartSeries() = default;
  ChartSeries(std::string name_, cv::Scalar color_, Kind kind_)
      : name(std::move(name_)), color(color_), kind(kind_) {}
  std::string name;          // legend entry; empty: not in the legend
  cv::Scalar color;          // BGR
  Kind kind = Kind::kLine;
  std::vector<double> x, y;  // kBars: bar centres and heights; kStep: bin edges (n + 1) and counts (n);
                             // kHorizontalLine: y[0] only
  double bar_width = 0.8;    // kBars, in x units
  bool dashed = false;       // kLine, kHorizontalLine
  bool value_labels = false; // kBars: print each bar's value above it
};

struct Chart {
  std::string title, x_label, y_label;
  std::vector<ChartSeries> series;
  std::optional<std::pair<double, double>> x_range, y_range;  // default: from the data (y from 0 for bars)
  std::vector<std::string> x_categories;  // if set: ticks at x = 0, 1, ... with these labels
  cv::Size size = cv::Size(960, 520);
};

// Tick values covering [lo, hi] with about `target` steps of 1, 2 or 5 x 10^k.
std::vector<double> NiceTicks(double lo, double hi, int target = 6);
cv::Mat RenderChart(const Chart& chart);        // CV_8UC3, white background
// Charts stacked top to bottom (same width), written as PNG. Throws std::runtime_error if not written.
void SaveCharts(const std::vector<Chart>& charts, const std::string& path);

// A distinguishable palette (BGR) for series i.
cv::Scalar SeriesColor(int i);

}  // namespace nir
