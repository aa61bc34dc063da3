// DescribeToolStatus: each status and reason from a real LatestPoseBuffer fed hand-built frames at
// chosen clock times (no sleeping), against the rules written in tool_status.h.
#include "Tracking/tool_status.h"

#include <gtest/gtest.h>

namespace nir {
namespace {

using Clock = LatestPoseBuffer::Clock;

TrackedFrame Frame(bool visible, int markers_seen) {
  TrackedFrame frame;
  frame.frame = "000001";
  ToolPose pose;
  pose.name = "ToolA";
  pose.visible = visible;
  pose.fre_mm = 0.25;
  pose.tip_error_mm = 0.5;
  pose.markers.assign(6, std::nullopt);
  for (int i = 0; i < markers_seen; ++i) pose.markers[i] = Eigen::Vector3d(i, 0, 0);
  frame.tools.push_back(pose);
  return frame;
}

std::vector<ToolDefinition> Tools() { return {PaperTool('A')}; }  // named ToolA, 6 markers

TEST(ToolStatus, NoFrameYetIsMissing) {
  LatestPoseBuffer buffer({"ToolA"});
  const auto rows = DescribeToolStatus(buffer.Latest(), Tools(), buffer.stale_after_s());
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].status, "MISSING");
  EXPECT_FALSE(rows[0].valid);
  EXPECT_EQ(rows[0].reason, "no frame yet");
}

TEST(ToolStatus, VisibleAndFreshIsOkWithItsFigures) {
  LatestPoseBuffer buffer({"ToolA"});
  const Clock::time_point t0 = Clock::now();
  buffer.Put(Frame(true, 6), t0);
  const auto rows = DescribeToolStatus(buffer.Latest(t0), Tools(), buffer.stale_after_s());
  EXPECT_EQ(rows[0].status, "OK");
  EXPECT_TRUE(rows[0].valid);
  EXPECT_TRUE(rows[0].reason.empty());
  EXPECT_EQ(rows[0].fre_mm, 0.25);
  EXPECT_EQ(rows[0].tip_error_mm, 0.5);
  EXPECT_EQ(rows[0].markers_seen, 6);
  EXPECT_EQ(rows[0].markers_total, 6);
}

TEST(ToolStatus, ReportedButHiddenIsOutOfViewWithMarkerCounts) {
  LatestPoseBuffer buffer({"ToolA"});
  const Clock::time_point t0 = Clock::now();
  buffer.Put(Frame(false, 2), t0);
  const auto rows = DescribeToolStatus(buffer.Latest(t0), Tools(), buffer.stale_after_s());
  EXPECT_EQ(rows[0].status, "OUT_OF_VIEW");
  EXPECT_EQ(rows[0].reason, "2 of 6 markers located (needs " + std::to_string(PaperTool('A').min_visible_markers) + ")");
  EXPECT_EQ(rows[0].fre_mm, 0.0);  // a hidden pose's figures are not shown
  // Without the tool's definition: the report's marker count, no "needs".
  const auto bare = DescribeToolStatus(buffer.Latest(t0), {}, buffer.stale_after_s());
  EXPECT_EQ(bare[0].reason, "2 of 6 markers located");
}

TEST(ToolStatus, StaleIsMissingWithTheAge) {
  LatestPoseBuffer buffer({"ToolA"}, 0.25);
  const Clock::time_point t0 = Clock::now();
  buffer.Put(Frame(true, 6), t0);
  const auto at = [&](double s) {
    return DescribeToolStatus(buffer.Latest(t0 + std::chrono::microseconds(static_cast<long>(s * 1e6))), Tools(), 0.25)[0];
  };
  EXPECT_EQ(at(0.25).status, "OK");  // at the limit: still fresh
  EXPECT_EQ(at(0.40).status, "MISSING");
  EXPECT_EQ(at(0.40).reason, "no frame for 0.40 s");
  // A hidden tool goes MISSING too when frames stop.
  buffer.Put(Frame(false, 0), t0);
  EXPECT_EQ(at(0.10).status, "OUT_OF_VIEW");
  EXPECT_EQ(at(1.00).status, "MISSING");
}

TEST(ToolStatus, ProducerFailureMakesEveryToolMissingWithItsMessage) {
  LatestPoseBuffer buffer({"ToolA"});
  const Clock::time_point t0 = Clock::now();
  buffer.Put(Frame(true, 6), t0);
  buffer.SetError("left camera lost");
  const auto rows = DescribeToolStatus(buffer.Latest(t0), Tools(), buffer.stale_after_s());
  EXPECT_EQ(rows[0].status, "MISSING");
  EXPECT_EQ(rows[0].reason, "left camera lost");
}

}  // namespace
}  // namespace nir
