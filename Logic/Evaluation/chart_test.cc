// Pixel-identity guard of the chart renderer: two fixed charts drawing every series kind (solid and
// dashed lines, points, bars with value labels, steps, solid and dashed reference lines), numeric and
// category ticks, a y range across 0, the turned y label and the legend must render exactly the pixels
// fingerprinted in testdata/chart.golden. That file was recorded from RenderChart before it was split
// into steps, with  NIR_WRITE_GOLDEN=1 nir_evaluation_tests --gtest_filter=Chart.FixedChartsRenderAsRecorded
// Any changed pixel fails the test; record again only for an intended change of the drawing.
#include "Evaluation/chart.h"

#include <gtest/gtest.h>

#include "Testing/golden_file.h"

namespace nir {
namespace {

Chart EveryLineKindChart() {
  Chart chart;
  chart.title = "Every series kind on numeric axes";
  chart.x_label = "x (units)";
  chart.y_label = "y (mm)";
  ChartSeries line{"solid line", SeriesColor(0), ChartSeries::Kind::kLine};
  line.x = {0.0, 1.5, 3.0, 4.5, 6.0};
  line.y = {-0.8, 0.4, 1.1, 0.2, 1.9};
  ChartSeries dashed{"dashed line", SeriesColor(1), ChartSeries::Kind::kLine};
  dashed.x = {0.0, 6.0};
  dashed.y = {1.5, -0.3};
  dashed.dashed = true;
  ChartSeries points{"points", SeriesColor(2), ChartSeries::Kind::kPoints};
  points.x = {0.5, 2.2, 3.9, 5.1};
  points.y = {0.1, -0.5, 0.7, 1.3};
  ChartSeries steps{"steps", SeriesColor(3), ChartSeries::Kind::kStep};
  steps.x = {1.0, 2.0, 3.0, 4.0};
  steps.y = {0.6, 1.2, 0.3};
  ChartSeries reference{"reference 1.0", SeriesColor(4), ChartSeries::Kind::kHorizontalLine};
  reference.y = {1.0};
  reference.dashed = true;
  ChartSeries unnamed{"", SeriesColor(5), ChartSeries::Kind::kHorizontalLine};  // not in the legend
  unnamed.y = {-0.6};
  chart.series = {line, dashed, points, steps, reference, unnamed};
  return chart;
}

Chart BarsOnCategoriesChart() {
  Chart chart;
  chart.title = "Bars on categories";
  chart.x_label = "condition";
  chart.y_label = "found (%)";
  chart.size = cv::Size(800, 360);
  chart.x_categories = {"first", "second", "third"};
  for (int k = 0; k < 2; ++k) {
    ChartSeries bars{k == 0 ? "bars" : "labelled bars", SeriesColor(k), ChartSeries::Kind::kBars};
    bars.bar_width = 0.35;
    bars.value_labels = k == 1;
    for (int i = 0; i < 3; ++i) {
      bars.x.push_back(i - 0.2 + 0.4 * k);
      bars.y.push_back(k == 0 ? 0.05 + 0.3 * i : 0.5 + 0.04 * i);
    }
    chart.series.push_back(bars);
  }
  chart.y_range = std::make_pair(0.0, 1.2);
  return chart;
}

TEST(Chart, FixedChartsRenderAsRecorded) {
  const std::string fingerprints = "every line kind " + ImageFingerprint(RenderChart(EveryLineKindChart())) +
                                   "\nbars on categories " + ImageFingerprint(RenderChart(BarsOnCategoriesChart())) +
                                   "\n";
  ExpectMatchesGolden(std::string(NIR_TEST_GOLDEN_DIR) + "/chart.golden", fingerprints);
}

}  // namespace
}  // namespace nir
