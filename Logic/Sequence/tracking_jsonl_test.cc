#include "Sequence/tracking_jsonl.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace nir {
namespace {

TrackedFrame Example() {
  TrackedFrame frame;
  frame.frame = "0007";
  frame.timestamp = 0.0333;
  ToolPose a;
  a.name = "ToolA";
  a.visible = true;
  a.tracker_from_tool =
      Eigen::Translation3d(215, -12.5, 1480) * Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized());
  a.tip = Eigen::Vector3d(210, 200, 1470);
  a.fre_mm = 0.05;
  a.markers = {Eigen::Vector3d(1, 2, 3), std::nullopt, Eigen::Vector3d(-4, 5.5, 1e3)};
  ToolPose b;
  b.name = "ToolB";
  b.visible = false;
  b.markers = {std::nullopt, std::nullopt};
  frame.tools = {a, b};
  frame.stray_markers = {Eigen::Vector3d(9, 8, 7)};
  return frame;
}

TEST(TrackingJsonl, MatchesTheInterfaceShape) {
  const nlohmann::json json = TrackedFrameToJson(Example());
  EXPECT_EQ(json["frame"], "0007");
  ASSERT_EQ(json["tools"].size(), 2u);
  const auto& a = json["tools"][0];
  ASSERT_EQ(a["matrix"].size(), 4u);
  // Row-major ToolToTracker: p_tracker = M p_tool, so the last column is the translation.
  EXPECT_DOUBLE_EQ(a["matrix"][0][3].get<double>(), 215.0);
  EXPECT_DOUBLE_EQ(a["matrix"][2][3].get<double>(), 1480.0);
  EXPECT_EQ(a["matrix"][3], nlohmann::json::array({0.0, 0.0, 0.0, 1.0}));
  EXPECT_TRUE(a["markers"][1].is_null());
  const auto& b = json["tools"][1];
  EXPECT_FALSE(b["visible"].get<bool>());
  EXPECT_FALSE(b.contains("matrix"));
  EXPECT_EQ(json["stray_markers"][0][2], 7.0);
  EXPECT_EQ(TrackedFrameToJsonLine(Example()).find('\n'), std::string::npos);
}

TEST(TrackingJsonl, RigHealthAndReasonAreWrittenOnlyWhenSetAndReadBack) {
  EXPECT_FALSE(TrackedFrameToJson(Example()).contains("rig_health"));
  EXPECT_FALSE(TrackedFrameToJson(Example())["tools"][1].contains("reason"));
  TrackedFrame frame = Example();
  frame.rig_health = "BUMPED";
  frame.tools[1].reason = "rig BUMPED: the tools disagree with the rig file";
  const nlohmann::json json = TrackedFrameToJson(frame);
  EXPECT_EQ(json["rig_health"], "BUMPED");
  EXPECT_EQ(json["tools"][1]["reason"], frame.tools[1].reason);
  const TrackedFrame back = TrackedFrameFromJson(json);
  EXPECT_EQ(back.rig_health, "BUMPED");
  EXPECT_EQ(back.tools[1].reason, frame.tools[1].reason);
  nlohmann::json bad = json;
  bad["rig_health"] = 3;
  EXPECT_THROW(TrackedFrameFromJson(bad), std::exception);
  bad = json;
  bad["tools"][1]["reason"] = nlohmann::json::array();
  EXPECT_THROW(TrackedFrameFromJson(bad), std::exception);
}

TEST(TrackingJsonl, RoundTripsThroughAFile) {
  const auto path = std::filesystem::path(NIR_TEST_TMP_DIR) / "tracking_roundtrip.jsonl";
  std::filesystem::create_directories(path.parent_path());
  {
    std::ofstream out(path);
    out << TrackedFrameToJsonLine(Example()) << "\n\n" << TrackedFrameToJsonLine(Example()) << "\n";
  }
  const auto frames = ReadTrackedFrames(path.string());
  ASSERT_EQ(frames.size(), 2u);
  const TrackedFrame expected = Example();
  const TrackedFrame& got = frames[1];
  EXPECT_EQ(got.frame, expected.frame);
  EXPECT_DOUBLE_EQ(got.timestamp, expected.timestamp);
  ASSERT_EQ(got.tools.size(), 2u);
  EXPECT_TRUE(got.tools[0].visible);
  EXPECT_LT((got.tools[0].tracker_from_tool.matrix() - expected.tools[0].tracker_from_tool.matrix())
                .cwiseAbs()
                .maxCoeff(),
            1e-12);
  ASSERT_TRUE(got.tools[0].tip.has_value());
  EXPECT_EQ(*got.tools[0].tip, *expected.tools[0].tip);
  EXPECT_DOUBLE_EQ(got.tools[0].fre_mm, 0.05);
  ASSERT_EQ(got.tools[0].markers.size(), 3u);
  EXPECT_FALSE(got.tools[0].markers[1].has_value());
  EXPECT_EQ(*got.tools[0].markers[2], *expected.tools[0].markers[2]);
  EXPECT_FALSE(got.tools[1].visible);
  EXPECT_EQ(got.tools[1].markers.size(), 2u);
  ASSERT_EQ(got.stray_markers.size(), 1u);
}

std::string ErrorOfLine(const std::string& line) {
  try {
    TrackedFrameFromJson(nlohmann::json::parse(line));
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(TrackingJsonl, ErrorsNameTheKey) {
  EXPECT_NE(ErrorOfLine(R"({"tools": []})").find("frame"), std::string::npos);
  EXPECT_NE(ErrorOfLine(R"({"frame": "1"})").find("tools"), std::string::npos);
  EXPECT_NE(ErrorOfLine(R"({"frame": "1", "tools": [{"name": "A"}]})").find("tools[0].visible"),
            std::string::npos);
  EXPECT_NE(ErrorOfLine(R"({"frame": "1", "tools": [{"name": "A", "visible": true}]})").find("tools[0].matrix"),
            std::string::npos);
  EXPECT_NE(ErrorOfLine(R"({"frame": "1", "tools": [{"name": "A", "visible": true,
      "matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0]]}]})")
                .find("4x4"),
            std::string::npos);
  EXPECT_NE(ErrorOfLine(R"({"frame": "1", "tools": [{"name": "A", "visible": true,
      "matrix": [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]})")
                .find("rotation"),
            std::string::npos);
  EXPECT_NE(ErrorOfLine(R"({"frame": "1", "tools": [{"name": "A", "visible": false,
      "markers": [[1, 2]]}]})")
                .find("tools[0].markers[0]"),
            std::string::npos);
  EXPECT_EQ(ErrorOfLine(R"({"frame": "1", "tools": []})"), "");
}

TEST(TrackingJsonl, FileErrorsNameFileAndLine) {
  const auto path = std::filesystem::path(NIR_TEST_TMP_DIR) / "tracking_bad.jsonl";
  std::filesystem::create_directories(path.parent_path());
  {
    std::ofstream out(path);
    out << TrackedFrameToJsonLine(Example()) << "\n{\"frame\": 3, \"tools\": []}\n";
  }
  try {
    ReadTrackedFrames(path.string());
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("tracking_bad.jsonl:2"), std::string::npos) << e.what();
  }
  {
    std::ofstream out(path);
    out << "{not json\n";
  }
  EXPECT_THROW(ReadTrackedFrames(path.string()), std::runtime_error);
  EXPECT_THROW(ReadTrackedFrames(path.string() + ".missing"), std::runtime_error);
}

}  // namespace
}  // namespace nir
