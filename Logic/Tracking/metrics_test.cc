#include "Tracking/metrics.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace nir {
namespace {

TEST(LatencyHistogram, NearestRankPercentilesAtBinResolution) {
  LatencyHistogram h;
  EXPECT_EQ(h.Percentile(0.5), 0.0);
  // 1..100 ms in 1 ms steps: p50 is 50 ms, p99 is 99 ms (nearest rank), mean 50.5.
  for (int i = 1; i <= 100; ++i) h.Add(i * 1.0);
  EXPECT_NEAR(h.Percentile(0.5), 50.0, 0.011);
  EXPECT_NEAR(h.Percentile(0.99), 99.0, 0.011);
  EXPECT_NEAR(h.mean_ms(), 50.5, 1e-9);
  EXPECT_EQ(h.max_ms(), 100.0);
  EXPECT_EQ(h.count(), 100u);
  // Samples beyond the range are capped at the true maximum, not lost.
  h.Add(5000.0);
  EXPECT_EQ(h.Percentile(1.0), 5000.0);
  h.Clear();
  EXPECT_EQ(h.count(), 0u);
}

TEST(PipelineMetrics, WindowsAndTotals) {
  PipelineMetrics m({"ToolA", "ToolB"});
  for (int i = 0; i < 10; ++i) m.RecordCaptured();
  m.RecordDropped();
  m.RecordProcessed({true, false});
  m.RecordProcessed({true, true});
  m.RecordLatency(Stage::kEndToEnd, 0.5);
  m.RecordLatency(Stage::kEndToEnd, 1.5);
  const MetricsSnapshot w = m.TakeWindow();
  EXPECT_EQ(w.frames_captured, 10u);
  EXPECT_EQ(w.frames_dropped, 1u);
  EXPECT_EQ(w.frames_processed, 2u);
  EXPECT_DOUBLE_EQ(w.tool_visible_fraction[0], 1.0);
  EXPECT_DOUBLE_EQ(w.tool_visible_fraction[1], 0.5);
  EXPECT_EQ(w.stages[static_cast<int>(Stage::kEndToEnd)].count, 2u);
  m.RecordProcessed({false, false});
  const MetricsSnapshot w2 = m.TakeWindow();
  EXPECT_EQ(w2.frames_processed, 1u);
  EXPECT_EQ(w2.stages[static_cast<int>(Stage::kEndToEnd)].count, 0u);
  const MetricsSnapshot t = m.Total();
  EXPECT_EQ(t.frames_processed, 3u);
  EXPECT_NEAR(t.tool_visible_fraction[0], 2.0 / 3.0, 1e-12);
  const auto j = MetricsToJson(t);
  EXPECT_EQ(j.at("frames_processed"), 3);
  EXPECT_TRUE(j.at("latency").contains("end_to_end"));
  EXPECT_NE(FormatMetricsLine(t).find("ToolA 67%"), std::string::npos) << FormatMetricsLine(t);
}

TEST(PipelineMetrics, CameraLossesAndStateInTheLineAndJson) {
  PipelineMetrics metrics({"ToolA"});
  EXPECT_EQ(FormatMetricsLine(metrics.Total()).find("cameras"), std::string::npos);  // not a live source
  CaptureHealthSnapshot health;
  health.cameras.resize(2);
  health.cameras[0].side = "left";
  health.cameras[0].name = "NIRL";
  health.cameras[0].unpaired = 12;
  health.cameras[1].side = "right";
  health.cameras[1].name = "NIRR";
  health.cameras[1].state = "lost";
  health.cameras[1].reason = "stopped answering";
  health.cameras[1].down_for_s = 1.25;
  health.cameras[1].reopen_attempts = 3;
  health.cameras[1].incomplete = 4;
  health.cameras[1].missing = 1;
  health.pairs = 10;
  health.skew_ms = 0.25;
  metrics.SetCaptureHealth(health);
  const std::string line = FormatMetricsLine(metrics.Total());
  EXPECT_NE(line.find("left NIRL streaming"), std::string::npos) << line;
  EXPECT_NE(line.find("right NIRR LOST 1.2 s (stopped answering; reopening, attempt 3)"), std::string::npos) << line;
  EXPECT_NE(line.find("left 12 (0 incomplete, 0 missing, 12 unpaired)"), std::string::npos) << line;
  EXPECT_NE(line.find("right 5 (4 incomplete, 1 missing, 0 unpaired)"), std::string::npos) << line;
  EXPECT_NE(line.find("skew 0.25 ms"), std::string::npos) << line;
  const nlohmann::json j = MetricsToJson(metrics.Total());
  EXPECT_EQ(j["cameras"]["right"]["losses"], 5);
  EXPECT_EQ(j["cameras"]["right"]["state"], "lost");
  EXPECT_EQ(j["cameras"]["left"]["unpaired"], 12);
}

}  // namespace
}  // namespace nir
