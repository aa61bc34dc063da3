#include "Tracking/latest_pose_buffer.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

namespace nir {
namespace {

using Clock = LatestPoseBuffer::Clock;
using std::chrono::milliseconds;

TrackedFrame Frame(const std::string& name, bool a_visible, double ax, bool b_visible) {
  TrackedFrame frame;
  frame.frame = name;
  frame.timestamp = 1.5;
  ToolPose a;
  a.name = "ToolA";
  a.visible = a_visible;
  a.tracker_from_tool = Eigen::Translation3d(ax, 0, 1500) * Eigen::Isometry3d::Identity();
  a.fre_mm = 0.1;
  ToolPose b;
  b.name = "ToolB";
  b.visible = b_visible;
  frame.tools = {a, b};
  return frame;
}

TEST(LatestPoseBuffer, ListsConfiguredToolsBeforeAnyFrame) {
  LatestPoseBuffer buffer({"ToolB", "ToolA"});
  const PoseSnapshot snapshot = buffer.Latest();
  EXPECT_EQ(snapshot.sequence, 0u);
  ASSERT_EQ(snapshot.tools.size(), 2u);
  EXPECT_EQ(snapshot.tools[0].pose.name, "ToolB");
  EXPECT_FALSE(snapshot.tools[0].valid);
  EXPECT_LT(snapshot.tools[0].age_s, 0.0);
}

TEST(LatestPoseBuffer, KeepsTheNewestPoseInConfigurationOrder) {
  LatestPoseBuffer buffer({"ToolB", "ToolA"});
  const auto t0 = Clock::now();
  buffer.Put(Frame("0001", true, 10.0, false), t0);
  buffer.Put(Frame("0002", true, 20.0, false), t0 + milliseconds(10));
  const PoseSnapshot snapshot = buffer.Latest(t0 + milliseconds(20));
  EXPECT_EQ(snapshot.sequence, 2u);
  EXPECT_EQ(snapshot.frame, "0002");
  const ToolPoseStatus* a = snapshot.Find("ToolA");
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(&snapshot.tools[1], a);
  EXPECT_TRUE(a->valid);
  EXPECT_DOUBLE_EQ(a->pose.tracker_from_tool.translation().x(), 20.0);
  EXPECT_NEAR(a->age_s, 0.010, 1e-9);
  EXPECT_EQ(a->last_visible_sequence, 2u);
  const ToolPoseStatus* b = snapshot.Find("ToolB");
  ASSERT_NE(b, nullptr);
  EXPECT_FALSE(b->valid);  // reported, but not visible
  EXPECT_EQ(b->reports, 2u);
  EXPECT_EQ(b->visible_reports, 0u);
  EXPECT_EQ(snapshot.Find("ToolC"), nullptr);
}

TEST(LatestPoseBuffer, AStalePoseIsNotValid) {
  LatestPoseBuffer buffer({"ToolA"}, /*stale_after_s=*/0.25);
  const auto t0 = Clock::now();
  buffer.Put(Frame("0001", true, 0.0, false), t0);
  EXPECT_TRUE(buffer.Latest(t0 + milliseconds(250)).tools[0].valid);
  EXPECT_FALSE(buffer.Latest(t0 + milliseconds(251)).tools[0].valid);
}

TEST(LatestPoseBuffer, AnErrorInvalidatesEveryPose) {
  LatestPoseBuffer buffer({"ToolA"});
  const auto t0 = Clock::now();
  buffer.Put(Frame("0001", true, 0.0, false), t0);
  buffer.SetError("camera LEFT01 lost");
  const PoseSnapshot snapshot = buffer.Latest(t0);
  EXPECT_FALSE(snapshot.tools[0].valid);
  ASSERT_TRUE(snapshot.error);
  EXPECT_EQ(*snapshot.error, "camera LEFT01 lost");
  buffer.ClearError();
  EXPECT_TRUE(buffer.Latest(t0).tools[0].valid);
}

TEST(LatestPoseBuffer, VisibleRateCountsVisiblePosesInTheWindow) {
  LatestPoseBuffer buffer({"ToolA", "ToolB"}, 0.25, /*rate_window_s=*/1.0);
  const auto t0 = Clock::now();
  // 2 s at 50 Hz; ToolA visible in every other frame (25 Hz).
  for (int i = 0; i < 100; ++i)
    buffer.Put(Frame("f", i % 2 == 0, 0.0, false), t0 + milliseconds(20 * i));
  const PoseSnapshot snapshot = buffer.Latest(t0 + milliseconds(20 * 99));
  EXPECT_NEAR(snapshot.Find("ToolA")->visible_rate_hz, 25.0, 1.0);
  EXPECT_EQ(snapshot.Find("ToolB")->visible_rate_hz, 0.0);
  // A second later without frames, nothing is in the window.
  EXPECT_EQ(buffer.Latest(t0 + milliseconds(20 * 99 + 1100)).Find("ToolA")->visible_rate_hz, 0.0);
}

TEST(LatestPoseBuffer, ResetStartsANewSession) {
  LatestPoseBuffer buffer({"ToolA"});
  buffer.Put(Frame("0001", true, 0.0, true));
  buffer.SetError("stopped");
  buffer.Reset({"ToolC"});
  const PoseSnapshot snapshot = buffer.Latest();
  EXPECT_EQ(snapshot.sequence, 0u);
  EXPECT_FALSE(snapshot.error);
  ASSERT_EQ(snapshot.tools.size(), 1u);
  EXPECT_EQ(snapshot.tools[0].pose.name, "ToolC");
  EXPECT_EQ(snapshot.tools[0].reports, 0u);
}

TEST(LatestPoseBuffer, AppendsToolsNotConfigured) {
  LatestPoseBuffer buffer;
  buffer.Put(Frame("0001", true, 0.0, true));
  const PoseSnapshot snapshot = buffer.Latest();
  ASSERT_EQ(snapshot.tools.size(), 2u);
  EXPECT_EQ(snapshot.tools[0].pose.name, "ToolA");
  EXPECT_EQ(snapshot.tools[1].pose.name, "ToolB");
}

TEST(LatestPoseBuffer, ConsumerSeesConsistentFramesWhileTheProducerRuns) {
  LatestPoseBuffer buffer({"ToolA", "ToolB"});
  std::atomic<bool> stop{false};
  // Both tools carry the frame number, so a torn snapshot would mix two frames.
  std::thread producer([&] {
    for (int i = 1; !stop.load(); ++i) {
      TrackedFrame frame = Frame(std::to_string(i), true, double(i), true);
      frame.tools[1].tracker_from_tool = frame.tools[0].tracker_from_tool;
      buffer.Put(frame);
    }
  });
  std::uint64_t last_sequence = 0;
  int torn = 0;
  // Read until the producer has put a few thousand frames (it may start late on a loaded machine).
  const auto deadline = Clock::now() + std::chrono::seconds(20);
  for (int k = 0; (k < 20000 || last_sequence < 2000) && Clock::now() < deadline; ++k) {
    const PoseSnapshot s = buffer.Latest();
    EXPECT_GE(s.sequence, last_sequence);
    last_sequence = s.sequence;
    if (s.sequence == 0) continue;
    const double a = s.tools[0].pose.tracker_from_tool.translation().x();
    const double b = s.tools[1].pose.tracker_from_tool.translation().x();
    torn += a != b || std::to_string(int(a)) != s.frame;
  }
  stop.store(true);
  producer.join();
  EXPECT_EQ(torn, 0);
  EXPECT_GE(last_sequence, 2000u);
}

}  // namespace
}  // namespace nir
