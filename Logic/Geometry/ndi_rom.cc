// NDI .rom reader: byte layout of jhu-saw/sawNDITracker's ROM format notes (see ndi_rom.h).
#include "Geometry/ndi_rom.h"

#include <Eigen/Geometry>

#include "Geometry/axis_pose.h"

#include <cctype>
#include <charconv>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

namespace nir {
namespace {

std::uint32_t U8(const std::vector<unsigned char>& b, std::size_t at) { return b[at]; }

// A float32 field as the shortest decimal that reads back to the same float ("28.59", not
// 28.590000152587891): the value NDI's tool editor was typed with.
double F32(const std::vector<unsigned char>& b, std::size_t at) {
  std::uint32_t bits = static_cast<std::uint32_t>(b[at]) | static_cast<std::uint32_t>(b[at + 1]) << 8 |
                       static_cast<std::uint32_t>(b[at + 2]) << 16 | static_cast<std::uint32_t>(b[at + 3]) << 24;
  float value;
  std::memcpy(&value, &bits, sizeof value);
  if (!std::isfinite(value)) return value;
  char text[32];
  const auto result = std::to_chars(text, text + sizeof text, value);
  double decimal = 0.0;
  std::from_chars(text, result.ptr, decimal);
  return decimal;
}

std::string Text(const std::vector<unsigned char>& b, std::size_t at, std::size_t length) {
  std::string text;
  for (std::size_t i = at; i < at + length && b[i] != 0; ++i) text += static_cast<char>(b[i]);
  return text;
}

std::string Alnum(const std::string& text) {
  std::string out;
  for (char c : text)
    if (std::isalnum(static_cast<unsigned char>(c))) out += c;
  return out;
}

}  // namespace

std::uint16_t NdiRomChecksum(const std::vector<unsigned char>& bytes) {
  std::uint32_t sum = 0;
  for (std::size_t i = 6; i < bytes.size(); ++i) sum += bytes[i];
  return static_cast<std::uint16_t>(sum & 0xffff);
}

std::string NdiMarkerTypeName(int type) {
  switch (type) {
    case 41: return "passive sphere";
    case 49: return "passive disc";
    case 57: return "Radix lens";
    default: return "type " + std::to_string(type);
  }
}

NdiRom ParseNdiRom(const std::vector<unsigned char>& bytes, const std::string& source) {
  if (bytes.size() != kNdiRomSize)
    throw ToolFileError(source, "NDI .rom: " + std::to_string(bytes.size()) + " bytes, expected " +
                                    std::to_string(kNdiRomSize));
  if (bytes[0] != 'N' || bytes[1] != 'D' || bytes[2] != 'I')
    throw ToolFileError(source, "NDI .rom: magic (bytes 0-2) is not \"NDI\"");
  NdiRom rom;
  rom.checksum = static_cast<std::uint16_t>(bytes[4] | bytes[5] << 8);
  const std::uint16_t computed = NdiRomChecksum(bytes);
  if (computed != rom.checksum) {
    char text[96];
    std::snprintf(text, sizeof text, "NDI .rom: checksum (byte 4) is 0x%04x, the bytes sum to 0x%04x", rom.checksum,
                  computed);
    throw ToolFileError(source, text);
  }
  rom.max_marker_angle_deg = static_cast<int>(U8(bytes, 24));
  rom.marker_count = static_cast<int>(U8(bytes, 28));
  rom.min_marker_count = static_cast<int>(U8(bytes, 32));
  rom.max_marker_error_mm = F32(bytes, 36);
  if (rom.marker_count < 3 || rom.marker_count > 20)
    throw ToolFileError(source, "NDI .rom: marker count (byte 28) is " + std::to_string(rom.marker_count) +
                                    ", expected 3 to 20");
  if (rom.min_marker_count < 3 || rom.min_marker_count > rom.marker_count)
    throw ToolFileError(source, "NDI .rom: minimum marker count (byte 32) is " + std::to_string(rom.min_marker_count) +
                                    ", expected 3 to the marker count (" + std::to_string(rom.marker_count) + ")");
  for (int i = 0; i < rom.marker_count; ++i) {
    const Eigen::Vector3d p(F32(bytes, 72 + 12 * i), F32(bytes, 76 + 12 * i), F32(bytes, 80 + 12 * i));
    const Eigen::Vector3d n(F32(bytes, 312 + 12 * i), F32(bytes, 316 + 12 * i), F32(bytes, 320 + 12 * i));
    if (!p.allFinite()) throw ToolFileError(source, "NDI .rom: marker " + std::to_string(i) + " position is not finite");
    if (!n.allFinite()) throw ToolFileError(source, "NDI .rom: marker " + std::to_string(i) + " normal is not finite");
    rom.markers.push_back(p);
    rom.normals.push_back(n);
  }
  rom.manufacturer = Text(bytes, 580, 12);
  rom.part_number = Text(bytes, 592, 20);
  rom.marker_type = static_cast<int>(U8(bytes, 655));
  return rom;
}

NdiRom LoadNdiRom(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ToolFileError(path, "cannot open NDI .rom file");
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return ParseNdiRom(bytes, path);
}

bool IsPassiveNdiMarkerType(int type) { return type == 41 || type == 49 || type == 57; }

ToolDefinition NdiRomToTool(const NdiRom& rom, const std::string& name, const std::string& source) {
  if (!IsPassiveNdiMarkerType(rom.marker_type))
    throw ToolFileError(source, "NDI .rom: marker type (byte 655) is " + std::to_string(rom.marker_type) +
                                    ", not a passive type (41 sphere, 49 disc, 57 Radix lens): an active-marker "
                                    "(IRED) tool is lit by NDI's system in its firing sequence and cannot be "
                                    "tracked here as retro-reflective spheres; refused");
  std::string tool_name = name;
  if (tool_name.empty()) {
    tool_name = Alnum(rom.part_number);
    if (tool_name.empty() || !std::isalpha(static_cast<unsigned char>(tool_name[0])))
      tool_name = Alnum(rom.manufacturer) + tool_name;
    if (tool_name.size() > 11) tool_name.resize(11);
    if (!IsValidToolName(tool_name))
      throw ToolFileError(source, "part number \"" + rom.part_number + "\" makes no tool name: give one (--name)");
  }
  // Markers on one line: a 5-DOF tool, brought into the frame with the line as Z (axis_pose.h).
  const std::optional<Eigen::Isometry3d> file_from_axis = AxisFrameOfCollinear(rom.markers);
  const Eigen::Isometry3d axis_from_file = file_from_axis ? file_from_axis->inverse() : Eigen::Isometry3d::Identity();
  nlohmann::json j;
  j["name"] = tool_name;
  if (file_from_axis) j["dof"] = 5;
  j["markers"] = nlohmann::json::array();
  for (const auto& m : rom.markers) {
    Eigen::Vector3d p = axis_from_file * m;
    if (file_from_axis) p.head<2>().setZero();  // on the axis by construction; float32 noise removed
    j["markers"].push_back({p.x(), p.y(), p.z()});
  }
  // The facing side: the mean of the given normals, if they agree (for a 5-DOF tool, only along its axis).
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> given;
  for (const auto& n : rom.normals)
    if (n.norm() > 1e-6) given.push_back(n.normalized()), sum += n.normalized();
  if (!given.empty() && sum.norm() > 1e-6) {
    const Eigen::Vector3d mean = axis_from_file.linear() * sum.normalized();
    bool agree = true;
    for (const auto& n : given) agree = agree && (axis_from_file.linear() * n).dot(mean) > 0.0;
    if (file_from_axis) agree = agree && std::abs(mean.z()) >= std::cos(M_PI / 180.0);
    if (agree) j["facing"] = {mean.x(), mean.y(), mean.z()};
  }
  j["min_visible_markers"] = std::max(3, rom.min_marker_count);
  return ParseToolDefinition(j, source);
}

}  // namespace nir
