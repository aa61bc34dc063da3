// The paper's recognizer (sec. 2.4-2.5) against synthetic truth through the paper's rig.
#include "Recognition/paper_recognizer.h"

#include <gtest/gtest.h>

#include <random>

#include "Testing/recognition_test_scenes.h"

namespace nir {
namespace {

using testing::CheckAgainstTruth;
using testing::FacingPose;

class PaperRecognizerTest : public ::testing::Test {
 protected:
  PaperRecognizerTest() : rig_(PaperRig()), tools_{PaperTool('A'), PaperTool('B'), PaperTool('C')} {}
  Eigen::Vector3d Centre(double x, double y, double z) const {
    return Eigen::Vector3d(0.5 * rig_.left_from_right().translation().x() + x, y, z);
  }
  SyntheticFrame Frame(std::vector<std::optional<Eigen::Isometry3d>> poses,
                       std::vector<Eigen::Vector3d> loose = {}) {
    SyntheticScene scene;
    scene.tracker_from_tool = std::move(poses);
    scene.tracker_from_tool.resize(3);
    scene.loose_spheres = std::move(loose);
    SyntheticOptions options;
    options.noise_px = 0.02;  // what rendered frames through the default detector give
    return MakeSyntheticFrame(rig_, tools_, scene, options, rng_);
  }
  StereoRig rig_;
  std::vector<ToolDefinition> tools_;
  std::mt19937 rng_{3};
};

TEST_F(PaperRecognizerTest, TypesOfThePaperToolsFromTheirDefinitions) {
  EXPECT_EQ(PaperToolType(tools_[0]), 'A');
  EXPECT_EQ(PaperToolType(tools_[1]), 'B');
  EXPECT_EQ(PaperToolType(tools_[2]), 'C');
  ToolDefinition other = tools_[0];
  other.markers[0].x() += 10.0;  // A1 no longer the hypotenuse midpoint
  EXPECT_EQ(PaperToolType(other), '?');
}

// Eq. (9)-(11): collinear image points give rays in one plane through the centre: S = 0. A right
// triangle with 1 mm legs on the image plane (f = 8.4 mm) is far from any plane of its rays.
TEST_F(PaperRecognizerTest, PlaneResidualOfCollinearAndNonCollinearPoints) {
  const double f_mm = 8.4;
  const std::array<Eigen::Vector2d, 3> collinear{Eigen::Vector2d(0.01, 0.02), Eigen::Vector2d(0.03, 0.05),
                                                 Eigen::Vector2d(0.07, 0.11)};
  EXPECT_LT(PaperPlaneResidual(collinear, f_mm), 1e-20);
  const std::array<Eigen::Vector2d, 3> corner{Eigen::Vector2d(0, 0), Eigen::Vector2d(1.0 / f_mm, 0),
                                              Eigen::Vector2d(0, 1.0 / f_mm)};
  EXPECT_GT(PaperPlaneResidual(corner, f_mm), 0.009);
}

TEST_F(PaperRecognizerTest, FindsAndOrdersEachToolFacingTheRig) {
  PaperRecognizer recognizer(rig_, tools_);
  for (int t = 0; t < 3; ++t) {
    std::vector<std::optional<Eigen::Isometry3d>> poses(3);
    poses[t] = FacingPose(Centre(-20.0 * t, 10.0, 1400.0 + 100.0 * t), 70.0 * t, 15.0, -20.0);
    const SyntheticFrame frame = Frame(poses);
    const PaperViewResult view = recognizer.RecognizeView(frame.left, true);
    EXPECT_GE(view.symmetric_sides, 1);
    EXPECT_GE(view.asymmetric_sides, 2);
    const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
    ASSERT_EQ(matches.tools.size(), 1u) << "tool " << t;
    EXPECT_EQ(matches.tools[0].tool, t);
    EXPECT_EQ(CheckAgainstTruth(matches.tools[0], frame, t), 6);
    for (int m = 0; m < 6; ++m)
      EXPECT_LT((*matches.tools[0].markers[m].point - *poses[t] * tools_[t].markers[m]).norm(), 2.0);
  }
}

TEST_F(PaperRecognizerTest, TwoToolsWithLooseSpheres) {
  PaperRecognizer recognizer(rig_, tools_);
  const SyntheticFrame frame =
      Frame({FacingPose(Centre(-170, 0, 1500), 20), std::nullopt, FacingPose(Centre(170, 30, 1600), -40)},
            {Centre(0, 250, 1500), Centre(-50, -260, 1400), Centre(300, -200, 1700), Centre(-300, 220, 1300)});
  const FrameMatches matches = recognizer.Recognize(frame.left, frame.right);
  ASSERT_EQ(matches.tools.size(), 2u);
  EXPECT_EQ(CheckAgainstTruth(matches.tools[0], frame, 0), 6);
  EXPECT_EQ(CheckAgainstTruth(matches.tools[1], frame, 2), 6);
}

// The paper's recognizer needs all six markers in each view.
TEST_F(PaperRecognizerTest, HiddenMarkerMeansNotFound) {
  PaperRecognizer recognizer(rig_, tools_);
  SyntheticScene scene;
  scene.tracker_from_tool = {FacingPose(Centre(0, 0, 1500)), std::nullopt, std::nullopt};
  scene.hidden = {{0, 2}};
  const SyntheticFrame frame = MakeSyntheticFrame(rig_, tools_, scene, {}, rng_);
  EXPECT_TRUE(recognizer.Recognize(frame.left, frame.right).tools.empty());
}

TEST_F(PaperRecognizerTest, RejectsTwoToolsOfOneType) {
  ToolDefinition a2 = tools_[0];
  a2.name = "ToolA2";
  EXPECT_THROW(PaperRecognizer(rig_, {tools_[0], a2}), std::invalid_argument);
}

}  // namespace
}  // namespace nir
