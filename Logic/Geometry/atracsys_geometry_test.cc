#include "Geometry/atracsys_geometry.h"

#include <gtest/gtest.h>

namespace nir {
namespace {

const std::string kIni = std::string(NIR_TEST_DATA_DIR) + "/atracsys/";

std::string ErrorOf(const std::string& text) {
  try {
    ParseAtracsysGeometry(text, "tool.ini");
  } catch (const ToolFileError& e) {
    return e.what();
  }
  return "";
}

TEST(AtracsysGeometry, StylusWithPivotBecomesAToolWithATip) {
  const AtracsysGeometry geometry = LoadAtracsysGeometry(kIni + "stylus.ini");
  EXPECT_EQ(geometry.id, 101);
  ASSERT_EQ(geometry.fiducials.size(), 4u);
  // As printed in the file.
  EXPECT_EQ(geometry.fiducials[0], Eigen::Vector3d(-24.3012, -29.5377, 0.14917));
  EXPECT_EQ(geometry.fiducials[3], Eigen::Vector3d(70.131, 11.9294, 5.21875));
  ASSERT_TRUE(geometry.tip);
  EXPECT_EQ(*geometry.tip, Eigen::Vector3d::Zero());
  const ToolDefinition tool = AtracsysGeometryToTool(geometry, "Stylus");
  EXPECT_EQ(tool.markers, geometry.fiducials);
  ASSERT_TRUE(tool.tip);
  EXPECT_FALSE(tool.facing);  // no normals in this file
}

TEST(AtracsysGeometry, NamesFromFileNamesFitTheNameRules) {
  // A tool with a tip: at most 7 characters ("<Tool>TipTo<Tool>" in 20).
  EXPECT_EQ(AtracsysToolName("/x/atracsys-stylus.ini", true), "stylus");
  EXPECT_EQ(AtracsysToolName("/x/atracsys-stylus.ini", false), "stylus");  // 14 letters joined: too long
  EXPECT_EQ(AtracsysToolName("/x/geometry101.ini", false), "geometry101");
  EXPECT_EQ(AtracsysToolName("/x/geometry101.ini", true), "geometr");
  EXPECT_EQ(AtracsysToolName("/x/my_probe.ini", true), "myprobe");
  for (const char* path : {"/x/2024.ini", "/x/---.ini"}) {
    try {
      AtracsysToolName(path, true);
      ADD_FAILURE() << path << " made a name";
    } catch (const ToolFileError& e) {
      EXPECT_NE(std::string(e.what()).find("give --name"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("at most 7"), std::string::npos) << e.what();
    }
  }
  // The derived name is accepted by the tool definition it names.
  const AtracsysGeometry geometry = LoadAtracsysGeometry(kIni + "stylus.ini");
  EXPECT_EQ(AtracsysGeometryToTool(geometry, AtracsysToolName("atracsys-stylus.ini", true)).name, "stylus");
}

TEST(AtracsysGeometry, NormalsGiveTheFacingSideAndDivotsAreNotTips) {
  const AtracsysGeometry geometry = LoadAtracsysGeometry(kIni + "geometry101.ini");
  ASSERT_EQ(geometry.fiducials.size(), 3u);
  EXPECT_EQ(geometry.fiducials[2], Eigen::Vector3d(16.59, -13.95, -1.3));
  EXPECT_FALSE(geometry.tip);  // [divot0] is a calibration divot, not the tool's tip
  const ToolDefinition tool = AtracsysGeometryToTool(geometry, "geometry101");
  ASSERT_TRUE(tool.facing);
  EXPECT_EQ(*tool.facing, Eigen::Vector3d(0, 0, 1));
  // [tip] with only a normal (geometry020, a pointer): no tip position to take.
  const AtracsysGeometry pointer = LoadAtracsysGeometry(kIni + "geometry020.ini");
  EXPECT_EQ(pointer.fiducials.size(), 4u);
  EXPECT_FALSE(pointer.tip);
}

TEST(AtracsysGeometry, BadFilesNameSectionAndKey) {
  const std::string good = "[geometry]\ncount=3\nid=7\n[fiducial0]\nx=0\ny=0\nz=0\n[fiducial1]\nx=50\ny=0\nz=0\n"
                           "[fiducial2]\nx=0\ny=40\nz=0\n";
  EXPECT_EQ(ErrorOf(good), "");
  EXPECT_NE(ErrorOf("[fiducial0]\nx=0\n").find("[geometry]: missing"), std::string::npos);
  std::string text = good;
  text.replace(text.find("y=40"), 4, "");
  EXPECT_NE(ErrorOf(text).find("tool.ini: [fiducial2] y: missing"), std::string::npos) << ErrorOf(text);
  text = good;
  text.replace(text.find("x=50"), 4, "x=5O");
  EXPECT_NE(ErrorOf(text).find("[fiducial1] x: '5O' is not a number"), std::string::npos) << ErrorOf(text);
  text = good;
  text.replace(text.find("count=3"), 7, "count=4");
  EXPECT_NE(ErrorOf(text).find("[fiducial3]: missing"), std::string::npos) << ErrorOf(text);
  EXPECT_NE(ErrorOf("[geometry]\ncount=3\njunk line\n").find("line 3"), std::string::npos);
  EXPECT_THROW(LoadAtracsysGeometry(kIni + "absent.ini"), ToolFileError);
}

}  // namespace
}  // namespace nir
