#include "Simulation/scene.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace nir {
namespace {

using nlohmann::json;

std::string SceneErrorOf(const std::string& text) {
  try {
    ParseScene(json::parse(text), "", "bad.json");
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

TEST(Scene, MalformedScenesAreRejectedNamingTheField) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"framez": 3})", "framez: unknown key"},
      {R"({"frames": -1})", "frames"},
      {R"({"frames": 2.5})", "frames"},
      {R"({"seed": "x"})", "seed"},
      {R"({"rig": "no-such-rig.yml"})", "rig"},
      {R"({"tools": {}})", "tools"},
      {R"({"tools": [{"motion": {"type": "static", "position": [0,0,1500]}}]})", "tools[0].definition"},
      {R"({"tools": [{"definition": "NoSuchTool", "motion": {"type": "static", "position": [0,0,1500]}}]})",
       "tools[0].definition"},
      {R"({"tools": [{"definition": "ToolA"}]})", "tools[0].motion"},
      {R"({"tools": [{"definition": "ToolA", "motion": {"type": "teleport"}}]})", "tools[0].motion.type"},
      {R"({"tools": [{"definition": "ToolA", "motion": {"type": "static"}}]})", "tools[0].motion"},
      {R"({"tools": [{"definition": "ToolA", "motion": {"type": "static", "position": [0,0]}}]})",
       "tools[0].motion.position"},
      {R"({"tools": [{"definition": "ToolA", "motion": {"type": "random_facing", "centre": [0,0,1500],
          "extent": [1,1,1], "max_angle_deg": 120}}]})", "tools[0].motion.max_angle_deg"},
      {R"({"tools": [{"definition": "ToolA", "motion": {"type": "cmm_steps", "start": {"position": [0,0,1500]},
          "axis": [0,0,0], "step_mm": 5, "steps": 4}}]})", "tools[0].motion.axis"},
      {R"({"tools": [{"definition": "ToolA", "motion": {"type": "keyframes", "keyframes": [
          {"time_s": 1, "position": [0,0,1500]}, {"time_s": 0.5, "position": [0,0,1500]}]}}]})",
       "tools[0].motion.keyframes[1].time_s"},
      {R"({"tools": [{"definition": {"name": "Bad", "markers": [[0,0,0],[1,0,0]]},
          "motion": {"type": "static", "position": [0,0,1500]}}]})", "tools[0].definition"},
      {R"({"tools": [{"definition": "ToolA", "motion": {"type": "static", "position": [0,0,1500]}},
                     {"definition": "ToolA", "motion": {"type": "static", "position": [0,0,1500]}}]})",
       "tools[1].definition"},
      {R"({"tools": [{"definition": {"name": "NoTip", "markers": [[0,0,0],[50,0,0],[0,60,0],[30,30,0]]},
          "motion": {"type": "pivot", "tip": [0,0,1500]}}]})", "tools[0].motion.type"},
      {R"({"loose_spheres": [{"position": [0,0,1500], "diameter_mm": 0}]})", "loose_spheres[0].diameter_mm"},
      {R"({"loose_spheres": [{}]})", "loose_spheres[0]"},
      {R"({"glints": [{"start": [0,0,1500]}]})", "glints[0].end"},
      {R"({"glints": [{"tool": "ToolZ", "start": [0,0,0], "end": [0,1,0]}]})", "glints[0].tool"},
      {R"({"sensor": {"bit_depth": 7}})", "sensor.bit_depth"},
      {R"({"sensor": {"full_well": 7}})", "sensor.full_well"},
      {R"({"render": {"supersampling": 0}})", "render.supersampling"},
  };
  for (const auto& [text, field] : cases) {
    const std::string error = SceneErrorOf(text);
    EXPECT_NE(error.find("bad.json: " + field), std::string::npos) << text << "\n-> " << error;
  }
  EXPECT_EQ(SceneErrorOf("{}"), "");
}

TEST(Scene, LoadReportsFileAndJsonErrors) {
  const auto path = std::filesystem::path(NIR_TEST_TMP_DIR) / "scene_broken.json";
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path) << "{\"frames\": ";
  try {
    LoadScene(path.string());
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("scene_broken.json"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadScene(path.string() + ".missing"), SceneError);
  std::ofstream(path) << "{\"frames\": 1e400}";  // beyond double: nlohmann's out_of_range
  EXPECT_THROW(LoadScene(path.string()), SceneError);
}

TEST(Scene, ResourceScenesLoadAndDefaultMatchesBuiltIn) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(NIR_RESOURCES_DIR) + "/Scenes")) {
    if (entry.path().extension() != ".json") continue;
    EXPECT_NO_THROW(LoadScene(entry.path().string())) << entry.path();
    ++count;
  }
  EXPECT_GE(count, 8);
  std::ifstream in(std::string(NIR_RESOURCES_DIR) + "/Scenes/default.json");
  EXPECT_EQ(json::parse(in), json::parse(DefaultSceneJson()));
  const Scene scene = DefaultScene();
  ASSERT_EQ(scene.tools.size(), 2u);
  EXPECT_EQ(scene.loose_spheres.size(), 1u);
  EXPECT_EQ(scene.glints.size(), 1u);
}

Scene OneToolScene(const std::string& motion, const char* tool = "ToolA") {
  return ParseScene(json::parse(std::string(R"({"tools": [{"definition": ")") + tool + R"(", "motion": )" + motion + "}]}"),
                    "", "test");
}

TEST(SceneMotion, StaticTipPlacesTheTipAndFacesTheRig) {
  const Scene scene = OneToolScene(R"({"type": "static", "tip": [215, 120, 1400]})");
  const Eigen::Isometry3d pose = SceneStateAt(scene, 5).tracker_from_tool[0];
  EXPECT_LT((pose * *scene.tools[0].definition.tip - Eigen::Vector3d(215, 120, 1400)).norm(), 1e-9);
  const Eigen::Vector3d to_rig = (RigCentre(scene.rig) - Eigen::Vector3d(215, 120, 1400)).normalized();
  EXPECT_NEAR((pose.linear() * Eigen::Vector3d::UnitZ()).dot(to_rig), 1.0, 1e-9);
  // The paper's stylus hangs tip down: tool +y toward tracker +y.
  EXPECT_GT((pose.linear() * Eigen::Vector3d::UnitY()).y(), 0.9);
}

TEST(SceneMotion, CmmStepsMoveByExactSteps) {
  const Scene scene = OneToolScene(R"({"type": "cmm_steps", "start": {"position": [200, 0, 1400]},
      "axis": [0, 0, 2], "step_mm": 5, "steps": 4, "frames_per_step": 10})");
  const Eigen::Isometry3d p0 = SceneStateAt(scene, 0).tracker_from_tool[0];
  for (int k = 0; k <= 5; ++k) {
    const Eigen::Isometry3d p = SceneStateAt(scene, 10 * k + 3).tracker_from_tool[0];
    EXPECT_LT((p.translation() - p0.translation() - Eigen::Vector3d(0, 0, 5.0 * (k % 5))).norm(), 1e-9) << k;
    EXPECT_LT((p.linear() - p0.linear()).norm(), 1e-12);
  }
}

TEST(SceneMotion, PivotKeepsTheTipFixedWhileRotating) {
  const Scene scene = OneToolScene(R"({"type": "pivot", "tip": [215, 150, 1450], "max_angle_deg": 30})");
  double largest_rotation = 0;
  const Eigen::Isometry3d first = SceneStateAt(scene, 0).tracker_from_tool[0];
  const Eigen::Vector3d to_rig = (RigCentre(scene.rig) - Eigen::Vector3d(215, 150, 1450)).normalized();
  for (int i = 0; i < 120; i += 7) {
    const Eigen::Isometry3d p = SceneStateAt(scene, i).tracker_from_tool[0];
    EXPECT_LT((p * *scene.tools[0].definition.tip - Eigen::Vector3d(215, 150, 1450)).norm(), 1e-9);
    const double tilt = std::acos(std::min(1.0, (p.linear() * Eigen::Vector3d::UnitZ()).dot(to_rig)));
    EXPECT_LE(tilt, 30.0 * M_PI / 180 + 1e-9);
    largest_rotation = std::max(largest_rotation, Eigen::AngleAxisd(first.linear().transpose() * p.linear()).angle());
  }
  EXPECT_GT(largest_rotation, 20.0 * M_PI / 180);
}

TEST(SceneMotion, RandomFacingStaysInTheBoxAndCone) {
  const Scene scene = OneToolScene(R"({"type": "random_facing", "centre": [215, 0, 1500],
      "extent": [300, 200, 600], "max_angle_deg": 30})");
  double largest_tilt = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Isometry3d p = SceneStateAt(scene, i).tracker_from_tool[0];
    const Eigen::Vector3d offset = p.translation() - Eigen::Vector3d(215, 0, 1500);
    EXPECT_LE(std::abs(offset.x()), 150.0);
    EXPECT_LE(std::abs(offset.y()), 100.0);
    EXPECT_LE(std::abs(offset.z()), 300.0);
    const Eigen::Vector3d to_rig = (RigCentre(scene.rig) - p.translation()).normalized();
    const double tilt = std::acos(std::min(1.0, (p.linear() * Eigen::Vector3d::UnitZ()).dot(to_rig)));
    EXPECT_LE(tilt, 30.0 * M_PI / 180 + 1e-9);
    largest_tilt = std::max(largest_tilt, tilt);
  }
  EXPECT_GT(largest_tilt, 25.0 * M_PI / 180);  // the whole cone is used
  // Different frames, different placements; same frame, same placement.
  EXPECT_GT((SceneStateAt(scene, 1).tracker_from_tool[0].translation() -
             SceneStateAt(scene, 2).tracker_from_tool[0].translation()).norm(), 1.0);
  EXPECT_EQ(SceneStateAt(scene, 3).tracker_from_tool[0].matrix(), SceneStateAt(scene, 3).tracker_from_tool[0].matrix());
}

TEST(SceneMotion, SmoothRandomIsSmoothAndBounded) {
  const Scene scene = OneToolScene(R"({"type": "smooth_random", "centre": [215, 0, 1500],
      "extent": [250, 250, 600], "max_angle_deg": 30, "period_s": 3})");
  Eigen::Vector3d previous = SceneStateAt(scene, 0).tracker_from_tool[0].translation();
  for (int i = 1; i < 300; ++i) {
    const Eigen::Vector3d p = SceneStateAt(scene, i).tracker_from_tool[0].translation();
    EXPECT_LT((p - previous).norm(), 40.0);  // at 30 Hz: well under the box size per frame
    EXPECT_LE(std::abs(p.z() - 1500), 300.0 + 1e-9);
    previous = p;
  }
}

TEST(SceneMotion, KeyframesInterpolate) {
  const Scene scene = ParseScene(json::parse(R"({"frame_rate_hz": 10, "tools": [{"definition": "ToolB",
      "motion": {"type": "keyframes", "keyframes": [
        {"time_s": 0, "position": [0, 0, 1300], "rotation": [[1,0,0],[0,1,0],[0,0,1]]},
        {"time_s": 2, "position": [100, 0, 1500], "axis_angle_deg": [0, 0, 1, 90]}]}}]})"),
                                 "", "test");
  const Eigen::Isometry3d mid = SceneStateAt(scene, 10).tracker_from_tool[0];  // t = 1 s
  EXPECT_LT((mid.translation() - Eigen::Vector3d(50, 0, 1400)).norm(), 1e-9);
  EXPECT_NEAR(Eigen::AngleAxisd(mid.linear()).angle(), M_PI / 4, 1e-9);
  EXPECT_LT((SceneStateAt(scene, 50).tracker_from_tool[0].translation() - Eigen::Vector3d(100, 0, 1500)).norm(), 1e-9);
}

}  // namespace
}  // namespace nir
