#include "Simulation/rig_motion.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "Simulation/scene.h"
#include "Simulation/stereo_simulator.h"
#include "Testing/blob_centroid.h"

namespace nir {
namespace {

using nlohmann::json;

std::string RigMotionErrorOf(const std::string& text) {
  try {
    ParseScene(json::parse(text), "", "bumped.json");
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

TEST(RigMotion, MalformedKeysAreRejectedNamingTheField) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"rig_bumps": {}})", "rig_bumps: expected an array"},
      {R"({"rig_bumps": [{"rotation_deg": [0, 0.1, 0]}]})", "rig_bumps[0].time_s: missing"},
      {R"({"rig_bumps": [{"time_s": 1, "rotation_deg": [0, 0.1]}]})", "rig_bumps[0].rotation_deg"},
      {R"({"rig_bumps": [{"time_s": 1, "turn": [0, 0.1, 0]}]})", "rig_bumps[0].turn: unknown key"},
      {R"({"rig_bumps": [{"time_s": 2}, {"time_s": 1}]})", "rig_bumps[1].time_s"},
      {R"({"rig_bumps": [{"time_s": 1, "translation_mm": [0, 1e9, 0]}]})", "rig_bumps[0].translation_mm"},
      {R"({"rig_drift": {"time_constant_s": 0}})", "rig_drift.time_constant_s"},
      {R"({"rig_drift": [{"rotation_deg": ["a", 0, 0]}]})", "rig_drift[0].rotation_deg"},
      {R"({"rig_drift": 3})", "rig_drift: expected an object"},
  };
  for (const auto& [text, field] : cases) {
    const std::string error = RigMotionErrorOf(text);
    EXPECT_NE(error.find("bumped.json: " + field), std::string::npos) << text << "\n-> " << error;
  }
}

double AngleDeg(const Eigen::Matrix3d& r) { return Eigen::AngleAxisd(r).angle() * 180.0 / M_PI; }

TEST(RigMotion, BumpsApplyFromTheirTimeAndDriftApproachesItsOffset) {
  const Scene scene = ParseScene(json::parse(R"({"frame_rate_hz": 10,
      "rig_bumps": [{"time_s": 1.0, "rotation_deg": [0, 0.2, 0], "translation_mm": [0.5, 0, 0]}],
      "rig_drift": {"start_s": 2.0, "time_constant_s": 60, "rotation_deg": [0.3, 0, 0]}})"),
                                 "", "test");
  const Eigen::Isometry3d calibrated = scene.rig.right_from_left;
  EXPECT_TRUE(TrueRightFromLeft(scene, 9).isApprox(calibrated, 1e-12));
  // From frame 10 (1 s) on: turned 0.2 deg about its own y; its centre (in the left frame) moved by
  // 0.5 mm along its own x axis.
  const Eigen::Isometry3d bumped = TrueRightFromLeft(scene, 10);
  EXPECT_NEAR(AngleDeg(bumped.linear() * calibrated.linear().transpose()), 0.2, 1e-9);
  const Eigen::Vector3d centre_moved =
      bumped.inverse().translation() - calibrated.inverse().translation();
  EXPECT_LT((calibrated.linear() * centre_moved - Eigen::Vector3d(0.5, 0, 0)).norm(), 1e-9);
  // One time constant after the drift starts: 1 - 1/e of its 0.3 deg, after the bump.
  const Eigen::Isometry3d drifted = TrueRightFromLeft(scene, 620);
  const Eigen::Matrix3d drift_only = bumped.linear().transpose() * drifted.linear();
  EXPECT_NEAR(AngleDeg(drift_only), 0.3 * (1.0 - std::exp(-1.0)), 1e-6);
  // The scene's rig (what the sequence's rig.yml holds) is the calibrated one.
  EXPECT_TRUE(scene.rig.right_from_left.isApprox(calibrated, 0.0));
}

TEST(RigMotion, TheRendererUsesTheMovedRightCamera) {
  // A still tool near the right camera's optical axis; at frame 1 the right camera turns 0.1 deg
  // about its vertical (y) axis. Turned by +w about y, a camera sees a point on its axis at
  // u - fx tan(w): a shift of -fx w in the right image, none in the left.
  Scene scene = ParseScene(json::parse(R"({"frames": 2, "sensor": {"noise": false},
      "tools": [{"definition": "ToolA", "motion": {"type": "static", "position": [400, 0, 1500]}}],
      "rig_bumps": [{"time_s": 0.02, "rotation_deg": [0, 0.1, 0]}]})"),
                           "", "test");
  StereoSimulator simulator(scene);
  const SimulatedFrame before = simulator.Render(0), after = simulator.Render(1);
  const double expected_du = -scene.rig.right.fx() * 0.1 * M_PI / 180.0;
  int checked = 0;
  for (std::size_t s = 0; s < before.state.spheres.size(); ++s) {
    if (!before.right[s].visible || !after.right[s].visible) continue;
    const Eigen::Vector2d truth_shift = *after.right[s].centre_px - *before.right[s].centre_px;
    EXPECT_NEAR(truth_shift.x(), expected_du, 0.1 * std::abs(expected_du)) << s;
    EXPECT_NEAR(truth_shift.y(), 0.0, 0.1 * std::abs(expected_du)) << s;
    const Eigen::Vector2d image_shift = testing::WindowCentroid(after.frame.right, *after.right[s].centre_px, 14, 2.0) -
                                        testing::WindowCentroid(before.frame.right, *before.right[s].centre_px, 14, 2.0);
    EXPECT_LT((image_shift - truth_shift).norm() - 0.0, 0.6) << s;  // centroids follow the projections
    const Eigen::Vector2d measured = testing::WindowCentroid(after.frame.right, *before.right[s].centre_px, 14, 2.0) -
                                     testing::WindowCentroid(before.frame.right, *before.right[s].centre_px, 14, 2.0);
    EXPECT_NEAR(measured.x(), expected_du, 0.15 * std::abs(expected_du)) << s;
    EXPECT_EQ(*after.left[s].centre_px, *before.left[s].centre_px);
    ++checked;
  }
  EXPECT_GE(checked, 5);
  EXPECT_FALSE(after.right_from_left.isApprox(scene.rig.right_from_left, 1e-9));
  EXPECT_TRUE(before.right_from_left.isApprox(scene.rig.right_from_left, 1e-12));
}

}  // namespace
}  // namespace nir
