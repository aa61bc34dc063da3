#include "Geometry/ndi_rom.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

namespace nir {
namespace {

const std::string kRoms = std::string(NIR_TEST_DATA_DIR) + "/ndi-rom/";

std::vector<unsigned char> Bytes(const std::string& name) {
  std::ifstream in(kRoms + name, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string ErrorOf(const std::vector<unsigned char>& bytes) {
  try {
    ParseNdiRom(bytes, "edited.rom");
  } catch (const ToolFileError& e) {
    return e.what();
  }
  return "";
}

void FixChecksum(std::vector<unsigned char>* bytes) {
  const std::uint16_t sum = NdiRomChecksum(*bytes);
  (*bytes)[4] = sum & 0xff;
  (*bytes)[5] = sum >> 8;
}

// NDI's published geometry of its passive 4-marker probe 8700339 (mm), typed by hand.
ToolDefinition HandTyped8700339() {
  return ParseToolDefinition(nlohmann::json::parse(R"({"name": "NDI8700339",
      "markers": [[0, 0, 0], [0, 28.59, 41.02], [0, 0, 88], [0, -44.32, 40.45]],
      "facing": [1, 0, 0], "min_visible_markers": 4})"));
}

TEST(NdiRom, ProbeMatchesNdisPublishedGeometryAndTheHandTypedTool) {
  const NdiRom rom = LoadNdiRom(kRoms + "8700339.rom");
  EXPECT_EQ(rom.manufacturer, "NDI");
  EXPECT_EQ(rom.part_number, "8700339");
  EXPECT_EQ(rom.marker_count, 4);
  EXPECT_EQ(rom.min_marker_count, 4);
  EXPECT_EQ(NdiMarkerTypeName(rom.marker_type), "passive sphere");
  for (const auto& n : rom.normals) EXPECT_EQ(n, Eigen::Vector3d(1, 0, 0));
  const ToolDefinition imported = NdiRomToTool(rom, "", kRoms + "8700339.rom");
  const ToolDefinition typed = HandTyped8700339();
  EXPECT_EQ(imported.name, typed.name);
  ASSERT_EQ(imported.markers.size(), typed.markers.size());
  for (std::size_t i = 0; i < typed.markers.size(); ++i) EXPECT_EQ(imported.markers[i], typed.markers[i]) << i;
  ASSERT_TRUE(imported.facing);
  EXPECT_EQ(*imported.facing, *typed.facing);
  EXPECT_EQ(imported.min_visible_markers, typed.min_visible_markers);
  EXPECT_EQ(ToolDefinitionToJson(imported), ToolDefinitionToJson(typed));
}

TEST(NdiRom, CollinearToolImportsAsFiveDof) {
  const NdiRom rom = LoadNdiRom(kRoms + "8700248.rom");
  ASSERT_EQ(rom.marker_count, 3);
  EXPECT_EQ(rom.min_marker_count, 3);
  // The README's geometry: 0, 50 and 105 mm along one axis; no normals given.
  EXPECT_EQ(rom.markers[0], Eigen::Vector3d(0, 0, 0));
  EXPECT_EQ(rom.markers[1], Eigen::Vector3d(0, 0, 50));
  EXPECT_EQ(rom.markers[2], Eigen::Vector3d(0, 0, 105));
  for (const auto& n : rom.normals) EXPECT_EQ(n, Eigen::Vector3d::Zero());
  const ToolDefinition tool = NdiRomToTool(rom, "", "8700248.rom");
  EXPECT_EQ(tool.dof, 5);
  EXPECT_EQ(tool.name, "NDI8700248");
  EXPECT_EQ(tool.markers, rom.markers);  // already on Z: kept as they are
  EXPECT_FALSE(tool.facing);
  // The same markers along a tilted line: brought onto Z with their spacing kept.
  auto bytes = Bytes("8700248.rom");
  const float tilted[3][3] = {{10, 0, 0}, {10 + 30, 40, 0}, {10 + 63, 84, 0}};  // 50 and 105 mm along (0.6, 0.8, 0)
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) std::memcpy(&bytes[72 + 12 * i + 4 * k], &tilted[i][k], 4);
  FixChecksum(&bytes);
  const ToolDefinition moved = NdiRomToTool(ParseNdiRom(bytes), "Tilted");
  ASSERT_EQ(moved.dof, 5);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(moved.markers[i].head<2>().norm(), 0.0, 1e-6) << i;
  EXPECT_NEAR(moved.markers[1].z() - moved.markers[0].z(), 50.0, 1e-4);
  EXPECT_NEAR(moved.markers[2].z() - moved.markers[0].z(), 105.0, 1e-4);
}

TEST(NdiRom, ActiveMarkerToolsAreRefusedWithTheReason) {
  for (const char* name : {"8700339.rom", "8700248.rom", "P4_001.rom"})
    EXPECT_TRUE(IsPassiveNdiMarkerType(LoadNdiRom(kRoms + name).marker_type)) << name;
  auto bytes = Bytes("8700339.rom");
  bytes[655] = 1;  // not one of the passive types
  FixChecksum(&bytes);
  const NdiRom rom = ParseNdiRom(bytes, "active.rom");  // still read: the file is well formed
  try {
    NdiRomToTool(rom, "", "active.rom");
    FAIL() << "an active-marker tool was imported";
  } catch (const ToolFileError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("active.rom: NDI .rom: marker type (byte 655) is 1"), std::string::npos) << what;
    EXPECT_NE(what.find("active-marker"), std::string::npos) << what;
  }
}

TEST(NdiRom, UserMadeToolKeepsItsMinimumAndFacing) {
  const NdiRom rom = LoadNdiRom(kRoms + "P4_001.rom");
  EXPECT_EQ(rom.manufacturer, "Robarts");
  EXPECT_EQ(rom.part_number, "HoloLens");
  EXPECT_EQ(rom.marker_count, 4);
  EXPECT_EQ(rom.min_marker_count, 3);
  const ToolDefinition tool = NdiRomToTool(rom);
  EXPECT_EQ(tool.name, "HoloLens");
  EXPECT_EQ(tool.min_visible_markers, 3);
  ASSERT_TRUE(tool.facing);
  // A flat tool: every marker within 0.2 mm of the plane z = 0, every normal nearly +z.
  for (const auto& m : tool.markers) EXPECT_LT(std::abs(m.z()), 0.2);
  EXPECT_GT(tool.facing->z(), 0.9999);
  EXPECT_NEAR(tool.facing->norm(), 1.0, 1e-12);
  // The four markers are a proper tool: segment lengths as the file gives them (float32 precision).
  EXPECT_NEAR((tool.markers[0] - tool.markers[2]).norm(), (rom.markers[0] - rom.markers[2]).norm(), 1e-9);
}

TEST(NdiRom, ChecksumIsTheSumOfBytesSixToTheEnd) {
  for (const char* name : {"8700339.rom", "8700248.rom", "P4_001.rom"}) {
    const auto bytes = Bytes(name);
    EXPECT_EQ(NdiRomChecksum(bytes), bytes[4] | bytes[5] << 8) << name;
  }
  auto edited = Bytes("8700339.rom");
  edited[90] ^= 0x01;  // one bit of a marker coordinate
  EXPECT_NE(ErrorOf(edited).find("edited.rom: NDI .rom: checksum (byte 4) is 0x11d2"), std::string::npos)
      << ErrorOf(edited);
  FixChecksum(&edited);
  EXPECT_EQ(ErrorOf(edited), "");  // the same edit with its checksum is read
}

TEST(NdiRom, BadFieldsAreNamed) {
  auto bytes = Bytes("8700339.rom");
  auto with = [&](std::size_t at, unsigned char value) {
    auto edited = bytes;
    edited[at] = value;
    FixChecksum(&edited);
    return ErrorOf(edited);
  };
  EXPECT_NE(with(28, 2).find("marker count (byte 28) is 2"), std::string::npos);
  EXPECT_NE(with(28, 21).find("marker count (byte 28) is 21"), std::string::npos);
  EXPECT_NE(with(32, 5).find("minimum marker count (byte 32) is 5"), std::string::npos);
  EXPECT_NE(with(0, 'X').find("magic"), std::string::npos);
  auto nan = bytes;
  nan[72 + 12 + 4 + 3] = 0x7f, nan[72 + 12 + 4 + 2] = 0xc0;  // marker 1 y = NaN
  FixChecksum(&nan);
  EXPECT_NE(ErrorOf(nan).find("marker 1 position is not finite"), std::string::npos) << ErrorOf(nan);
  bytes.resize(700);
  EXPECT_NE(ErrorOf(bytes).find("700 bytes, expected 752"), std::string::npos);
  EXPECT_THROW(LoadNdiRom(kRoms + "absent.rom"), ToolFileError);
}

}  // namespace
}  // namespace nir
