// Tool-set check on the paper's tools: A and B are one rigid body turned over; C turned over is itself.
#include "Geometry/tool_symmetry.h"

#include <gtest/gtest.h>

namespace nir {
namespace {

TEST(ToolSymmetry, PaperToolsAAndBAreOneRigidBodyTurnedOver) {
  const ToolDefinition a = PaperTool('A'), b = PaperTool('B');
  const auto found = FindRigidCoincidences(a, b, 0.5, false);
  ASSERT_EQ(found.size(), 1u);
  const RigidCoincidence& c = found[0];
  // The motion is a half turn about the tool's y axis (A1 -> A4 direction).
  const Eigen::AngleAxisd rotation(c.second_from_first.linear());
  EXPECT_NEAR(rotation.angle(), M_PI, 1e-3);
  EXPECT_NEAR(std::abs(rotation.axis().y()), 1.0, 1e-3);
  // A's A2 lands on B's A6, A3 on A5, A4 stays.
  EXPECT_EQ(c.permutation, (std::vector<int>{0, 5, 4, 3, 2, 1}));
  EXPECT_NEAR(c.facing_angle_deg, 180.0, 1e-6);
  EXPECT_TRUE(c.facing_distinguishes);
  EXPECT_LT(c.rms_mm, 0.01);
}

TEST(ToolSymmetry, PaperToolCIsItsOwnMirrorAndAIsNot) {
  const auto c_self = FindRigidCoincidences(PaperTool('C'), PaperTool('C'), 0.5, true);
  ASSERT_EQ(c_self.size(), 1u);
  EXPECT_TRUE(c_self[0].facing_distinguishes);
  EXPECT_TRUE(FindRigidCoincidences(PaperTool('A'), PaperTool('A'), 0.5, true).empty());
  EXPECT_TRUE(FindRigidCoincidences(PaperTool('B'), PaperTool('B'), 0.5, true).empty());
}

TEST(ToolSymmetry, ToolSetReportCoversEveryPair) {
  const ToolSetReport report = CheckToolSet({PaperTool('A'), PaperTool('B'), PaperTool('C')});
  ASSERT_EQ(report.pairs.size(), 3u);
  EXPECT_EQ(report.coincidences.size(), 1u);
  EXPECT_EQ(report.self_symmetries.size(), 1u);
  for (const auto& pair : report.pairs) {
    if (pair.first == "ToolA" && pair.second == "ToolB") {
      EXPECT_TRUE(pair.congruent);
      EXPECT_LT(pair.smallest_distinguishing_difference_mm, 0.01);
    } else {
      EXPECT_FALSE(pair.congruent);
      // A (or B) and C differ in the A4-A5 / A5-A6 segments: 66.7 vs 33.3 mm legs, and the A1-A5 and
      // A3-A5 diagonals, by at least several millimetres.
      EXPECT_GT(pair.smallest_distinguishing_difference_mm, 5.0);
    }
  }
}

TEST(ToolSymmetry, AMovedCopyIsFoundWithTheMotion) {
  ToolDefinition a = PaperTool('A'), moved = PaperTool('A');
  moved.name = "Moved";
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  motion.translation() = Eigen::Vector3d(10, -20, 300);
  std::reverse(moved.markers.begin(), moved.markers.end());
  for (auto& m : moved.markers) m = motion * m;
  const auto found = FindRigidCoincidences(a, moved, 0.1, false);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_LT((found[0].second_from_first.matrix() - motion.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(found[0].permutation, (std::vector<int>{5, 4, 3, 2, 1, 0}));
}

}  // namespace
}  // namespace nir

namespace nir {
namespace {

ToolDefinition Line(const std::string& name, std::vector<double> z) {
  ToolDefinition tool;
  tool.name = name;
  tool.dof = 5;
  for (double v : z) tool.markers.push_back({0, 0, v});
  return tool;
}

TEST(ToolSymmetry, FiveDofToolsCompareAlongTheirAxis) {
  // Evenly spaced markers read the same from either end: the axis direction is ambiguous.
  const auto even = FindRigidCoincidences(Line("Even", {0, 50, 100}), Line("Even", {0, 50, 100}), 0.5, true);
  ASSERT_EQ(even.size(), 1u);
  EXPECT_EQ(even[0].permutation, (std::vector<int>{2, 1, 0}));
  EXPECT_NEAR(Eigen::AngleAxisd(even[0].second_from_first.linear()).angle(), M_PI, 1e-9);
  // NDI's 8700248 (0, 50, 105) is not: no self-symmetry, so its axis direction is known.
  EXPECT_TRUE(FindRigidCoincidences(Line("Ndi", {0, 50, 105}), Line("Ndi", {0, 50, 105}), 0.5, true).empty());
  // The same spacing shifted along the axis is the same rigid body.
  const auto shifted = FindRigidCoincidences(Line("Ndi", {0, 50, 105}), Line("Moved", {-20, 30, 85}), 0.5, false);
  ASSERT_EQ(shifted.size(), 1u);
  EXPECT_EQ(shifted[0].permutation, (std::vector<int>{0, 1, 2}));
  EXPECT_TRUE(FindRigidCoincidences(Line("Ndi", {0, 50, 105}), Line("Other", {0, 45, 105}), 0.5, false).empty());
}

TEST(ToolSymmetry, AFiveDofToolInALineOfALargerToolIsCaught) {
  // The paper tools' A6, A1, A2 lie on one line 70.71 mm apart (sec. 2.1).
  const ToolSetReport report = CheckToolSet({PaperTool('A'), Line("Guide", {0, 70.71, 141.42})});
  ASSERT_EQ(report.coincidences.size(), 2u);  // either end first: evenly spaced
  for (const auto& c : report.coincidences) {
    EXPECT_EQ(c.first, "Guide");
    EXPECT_EQ(c.second, "ToolA");
    EXPECT_EQ(c.permutation[1], 0);  // the middle marker on A1
    EXPECT_FALSE(c.facing_distinguishes);
  }
  EXPECT_TRUE(CheckToolSet({PaperTool('A'), Line("Guide", {0, 60, 141.42})}).coincidences.empty());
}

}  // namespace
}  // namespace nir
