// Tool definitions: the shipped paper tools, and malformed files rejected naming the problem.
#include "Geometry/tool_definition.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace nir {
namespace {

namespace fs = std::filesystem;

std::string ToolsDir() { return NIR_RESOURCES_DIR "/Tools"; }

void ExpectRejected(const std::string& text, const std::string& needle) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (...) {
    FAIL() << "test text is not JSON: " << text;
  }
  try {
    ParseToolDefinition(j, "test.json");
    FAIL() << "accepted: " << text;
  } catch (const ToolFileError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("test.json"), std::string::npos) << e.what();
  }
}

TEST(ToolDefinition, ShippedPaperToolsMatchThePaper) {
  const auto tools = LoadToolDefinitions({ToolsDir()});
  ASSERT_EQ(tools.size(), 3u);
  for (const auto& tool : tools) {
    const ToolDefinition built_in = PaperTool(tool.name.back());
    ASSERT_EQ(tool.markers.size(), 6u);
    for (int i = 0; i < 6; ++i) EXPECT_LT((tool.markers[i] - built_in.markers[i]).norm(), 1e-9);
    // Table 6: D16 = 70.5-70.7, D14 = 70.7, D24 = 100 mm; legs 100 mm, hypotenuse 141.4 mm.
    EXPECT_NEAR((tool.markers[0] - tool.markers[5]).norm(), 70.71, 0.01);
    EXPECT_NEAR((tool.markers[0] - tool.markers[3]).norm(), 70.71, 0.01);
    EXPECT_NEAR((tool.markers[1] - tool.markers[3]).norm(), 100.0, 0.01);
    EXPECT_NEAR((tool.markers[1] - tool.markers[5]).norm(), 141.42, 0.01);
    // A3 and A5 lie on the legs.
    const Eigen::Vector3d a2 = tool.markers[1], a4 = tool.markers[3], a6 = tool.markers[5];
    EXPECT_LT((tool.markers[2] - a2).cross(a4 - a2).norm() / (a4 - a2).norm(), 0.01);
    EXPECT_LT((tool.markers[4] - a4).cross(a6 - a4).norm() / (a6 - a4).norm(), 0.01);
    ASSERT_TRUE(tool.tip.has_value());
    EXPECT_LT((*tool.tip - Eigen::Vector3d(0, 214.14, -13.77)).norm(), 1e-9);
    EXPECT_EQ(tool.min_visible_markers, 4);
  }
  // Table 3: types by L1/L2 = |A2A3|/|A3A4| and L3/L4 = |A4A5|/|A5A6|.
  auto ratios = [](const ToolDefinition& t) {
    const auto& m = t.markers;
    return std::make_pair((m[1] - m[2]).norm() / (m[2] - m[3]).norm(), (m[3] - m[4]).norm() / (m[4] - m[5]).norm());
  };
  EXPECT_GT(ratios(tools[0]).first, 1.0);
  EXPECT_GT(ratios(tools[0]).second, 1.0);
  EXPECT_LT(ratios(tools[1]).first, 1.0);
  EXPECT_LT(ratios(tools[1]).second, 1.0);
  EXPECT_GT(ratios(tools[2]).first, 1.0);
  EXPECT_LT(ratios(tools[2]).second, 1.0);
}

TEST(ToolDefinition, RoundTripsThroughJson) {
  ToolDefinition tool = PaperTool('C');
  tool.name = "Stylus";
  tool.min_visible_markers = 5;
  const ToolDefinition back = ParseToolDefinition(ToolDefinitionToJson(tool), "x");
  EXPECT_EQ(back.name, "Stylus");
  EXPECT_EQ(back.min_visible_markers, 5);
  EXPECT_EQ(back.markers.size(), 6u);
  EXPECT_TRUE(back.facing.has_value());
}

TEST(ToolDefinition, TipOrientationRoundTripsAndIsOptional) {
  ToolDefinition tool = PaperTool('A');
  EXPECT_FALSE(ParseToolDefinition(ToolDefinitionToJson(tool), "x").tip_orientation.has_value());
  EXPECT_FALSE(ToolDefinitionToJson(tool).contains("tip_orientation"));
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 3).normalized()).toRotationMatrix();
  tool.tip_orientation = r;
  const nlohmann::json j = ToolDefinitionToJson(tool);
  EXPECT_DOUBLE_EQ(j["tip_orientation"][0][1].get<double>(), r(0, 1));  // row-major
  const ToolDefinition back = ParseToolDefinition(j, "x");
  ASSERT_TRUE(back.tip_orientation.has_value());
  EXPECT_EQ(*back.tip_orientation, r);
}

TEST(ToolDefinition, NamesFollowPlusRules) {
  EXPECT_TRUE(IsValidToolName("ToolA"));
  EXPECT_TRUE(IsValidToolName("Stylus"));
  EXPECT_TRUE(IsValidToolName("Probe2"));
  EXPECT_FALSE(IsValidToolName("StylusToTracker"));
  EXPECT_FALSE(IsValidToolName("AutoTo"));
  EXPECT_FALSE(IsValidToolName("Tool A"));
  EXPECT_FALSE(IsValidToolName("2Tool"));
  EXPECT_FALSE(IsValidToolName(""));
  EXPECT_FALSE(IsValidToolName("Tool_A"));
}

TEST(ToolDefinition, RejectsMalformedDefinitions) {
  const std::string markers = R"("markers": [[0,0,0],[50,0,0],[0,50,0],[30,30,10]])";
  ExpectRejected("[1, 2]", "JSON object");
  ExpectRejected("{" + markers + "}", "'name'");
  ExpectRejected(R"({"name": 7, )" + markers + "}", "'name'");
  ExpectRejected(R"({"name": "ProbeToTracker", )" + markers + "}", "legal frame name");
  ExpectRejected(R"({"name": "AVeryLongToolName", )" + markers + "}", "longer than 11");
  ExpectRejected(R"({"name": "LongName", "tip": [0,0,100], )" + markers + "}", "longer than 7");
  ExpectRejected(R"({"name": "Probe"})", "'markers'");
  ExpectRejected(R"({"name": "Probe", "markers": [[0,0,0],[50,0,0]]})", "3 to 100");
  ExpectRejected(R"({"name": "Probe", "markers": [[0,0,0],[50,0,0],[100,0,0]]})", "collinear");
  ExpectRejected(R"({"name": "Probe", "markers": [[0,0,0],[5,0,0],[0,50,0]]})", "closer than one marker diameter");
  ExpectRejected(R"({"name": "Probe", "markers": [[0,0,0],[50,0],[0,50,0]]})", "markers[1]");
  ExpectRejected(R"({"name": "Probe", "markers": [[0,0,0],[50,"x",0],[0,50,0]]})", "markers[1]");
  ExpectRejected(R"({"name": "Probe", "tip": [1,2], )" + markers + "}", "'tip'");
  ExpectRejected(R"({"name": "Probe", "facing": [0,0,0], )" + markers + "}", "'facing'");
  ExpectRejected(R"({"name": "Probe", "tip_orientation": [[1,0,0],[0,1,0],[0,0,1]], )" + markers + "}",
                 "needs a 'tip'");
  ExpectRejected(R"({"name": "Probe", "tip": [0,0,100], "tip_orientation": [[1,0,0],[0,1,0]], )" + markers + "}",
                 "'tip_orientation'");
  ExpectRejected(R"({"name": "Probe", "tip": [0,0,100], "tip_orientation": [[1,0,0],[0,1,0],[0,0,-1]], )" +
                     markers + "}",
                 "not a rotation");
  ExpectRejected(R"({"name": "Probe", "marker_diameter": -1, )" + markers + "}", "'marker_diameter'");
  ExpectRejected(R"({"name": "Probe", "min_visible_markers": 2, )" + markers + "}", "'min_visible_markers'");
  ExpectRejected(R"({"name": "Probe", "min_visible_markers": 9, )" + markers + "}", "'min_visible_markers'");
}

TEST(ToolDefinition, FiveDofToolsHaveTheirMarkersOnZ) {
  const ToolDefinition needle = ParseToolDefinition(nlohmann::json::parse(
      R"({"name": "Guide", "dof": 5, "markers": [[0,0,0],[0,0,50],[0,0,105]], "tip": [0,0,-120], "facing": [0,0,1]})"));
  EXPECT_EQ(needle.dof, 5);
  EXPECT_EQ(ParseToolDefinition(ToolDefinitionToJson(needle)).dof, 5);
  EXPECT_EQ(ToolDefinitionToJson(needle)["dof"], 5);
  EXPECT_FALSE(ToolDefinitionToJson(PaperTool('A')).contains("dof"));  // 6 is the default, not written
  ExpectRejected(R"({"name": "Guide", "markers": [[0,0,0],[0,0,50],[0,0,105]]})", "\"dof\": 5");
  ExpectRejected(R"({"name": "Guide", "dof": 5, "markers": [[0,0,0],[50,0,0],[105,0,0]]})", "on the Z axis");
  ExpectRejected(R"({"name": "Guide", "dof": 5, "markers": [[0,0,0],[0,0,50],[0,40,105]]})", "markers[2]");
  ExpectRejected(R"({"name": "Guide", "dof": 4, "markers": [[0,0,0],[0,0,50],[0,0,105]]})", "'dof'");
  ExpectRejected(R"({"name": "Guide", "dof": "5", "markers": [[0,0,0],[0,0,50],[0,0,105]]})", "'dof'");
  ExpectRejected(R"({"name": "Guide", "dof": 5, "tip": [10,0,-50], "markers": [[0,0,0],[0,0,50],[0,0,105]]})",
                 "'tip'");
  ExpectRejected(R"({"name": "Guide", "dof": 5, "facing": [1,0,0], "markers": [[0,0,0],[0,0,50],[0,0,105]]})",
                 "'facing'");
  ExpectRejected(R"({"name": "Guide", "dof": 5, "tip": [0,0,-50], "tip_orientation": [[1,0,0],[0,1,0],[0,0,1]],
                     "markers": [[0,0,0],[0,0,50],[0,0,105]]})", "'tip_orientation'");
}

TEST(ToolDefinition, FileErrorsNameTheFile) {
  fs::create_directories(NIR_TEST_TMP_DIR "/tools");
  const std::string broken = NIR_TEST_TMP_DIR "/tools/broken.json";
  std::ofstream(broken) << "{\"name\": \"Probe\", \"markers\": [[0,0,0],";
  try {
    LoadToolDefinition(broken);
    FAIL();
  } catch (const ToolFileError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("not valid JSON"), std::string::npos);
  }
  EXPECT_THROW(LoadToolDefinition(NIR_TEST_TMP_DIR "/tools/missing.json"), ToolFileError);
  const std::string empty_dir = NIR_TEST_TMP_DIR "/tools/empty";
  fs::create_directories(empty_dir);
  EXPECT_THROW(LoadToolDefinitions({empty_dir}), ToolFileError);
  const std::string a = ToolsDir() + "/ToolA.json";
  EXPECT_THROW(LoadToolDefinitions({a, a}), ToolFileError);  // same name twice
}

// Found by fuzz_tool_definition (Testing/Fuzz/regressions/fuzz_tool_definition/number_overflow.json):
// a number beyond double range is nlohmann's out_of_range, not a parse_error, and escaped as an
// exception that named no file.
TEST(ToolDefinition, ANumberBeyondDoubleRangeIsAFileError) {
  fs::create_directories(NIR_TEST_TMP_DIR "/tools");
  const std::string path = NIR_TEST_TMP_DIR "/tools/overflow.json";
  std::ofstream(path) << R"({"name": "Probe", "markers": [[0,0,0],[70.71,0,0],[-70.71e308,0,0]]})";
  try {
    LoadToolDefinition(path);
    FAIL();
  } catch (const ToolFileError& e) {
    EXPECT_NE(std::string(e.what()).find("overflow.json"), std::string::npos) << e.what();
  }
}

// Found by fuzz_tool_definition (regressions/fuzz_tool_definition/coordinate_beyond_10_m.json): a
// marker at z = 1.1e19 mm loaded, then the symmetry check's rigid fit threw "collinear or coincident"
// out of CheckToolSet. Coordinates beyond 10 m are the file's error; the symmetry check also skips a
// triple that rounding has made degenerate instead of throwing.
TEST(ToolDefinition, ACoordinateBeyondTenMetresIsAFileError) {
  const std::string path = std::string(NIR_RESOURCES_DIR) +
                           "/../Testing/Fuzz/regressions/fuzz_tool_definition/coordinate_beyond_10_m.json";
  try {
    LoadToolDefinition(path);
    FAIL() << "accepted " << path;
  } catch (const ToolFileError& e) {
    EXPECT_NE(std::string(e.what()).find("markers[0]' lies beyond 10000 mm"), std::string::npos) << e.what();
  }
  fs::create_directories(NIR_TEST_TMP_DIR "/tools");
  const std::string ok = NIR_TEST_TMP_DIR "/tools/far_but_fine.json";
  std::ofstream(ok) << R"({"name": "Probe", "markers": [[0,0,9999],[50,0,9999],[5,60,9999],[30,30,9959]]})";
  EXPECT_NO_THROW(LoadToolDefinition(ok));
}

}  // namespace
}  // namespace nir
