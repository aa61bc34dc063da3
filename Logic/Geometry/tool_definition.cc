// Tool definition files (docs/interfaces.md) and their validation. Name rules follow PLUS's coordinate
// frame naming (PlusTransformName: "<From>To<To>", frames start upper-case and may not contain "To"
// followed by an upper-case letter).
#include "Geometry/tool_definition.h"

#include "Geometry/axis_pose.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

namespace nir {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kMaxToolCoordinateMm = 10000.0;

Eigen::Vector3d ReadPoint(const json& value, const std::string& source, const std::string& key) {
  if (!value.is_array() || value.size() != 3) {
    throw ToolFileError(source, "'" + key + "' must be [x, y, z]");
  }
  Eigen::Vector3d p;
  for (int i = 0; i < 3; ++i) {
    if (!value[i].is_number()) throw ToolFileError(source, "'" + key + "' must hold numbers");
    p[i] = value[i].get<double>();
  }
  if (!p.allFinite()) throw ToolFileError(source, "'" + key + "' is not finite");
  // A tool is held in a hand: a coordinate beyond 10 m is a typo or a unit mistake, and at 1e19 mm the
  // geometry checks lose every digit (found by fuzz_tool_definition).
  if (p.cwiseAbs().maxCoeff() > kMaxToolCoordinateMm)
    throw ToolFileError(source, "'" + key + "' lies beyond " + std::to_string(static_cast<int>(kMaxToolCoordinateMm)) +
                                    " mm of the tool's origin");
  return p;
}

std::string PointKey(std::size_t i) { return "markers[" + std::to_string(i) + "]"; }

}  // namespace

bool IsValidToolName(const std::string& name) {
  if (name.empty() || !std::isalpha(static_cast<unsigned char>(name[0]))) return false;
  for (char c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) return false;
  }
  for (std::size_t i = 0; i + 1 < name.size(); ++i) {
    if (name[i] == 'T' && name[i + 1] == 'o') {
      if (i + 2 == name.size()) return false;
      const unsigned char next = name[i + 2];
      if (std::isupper(next) || std::isdigit(next)) return false;
    }
  }
  return true;
}

ToolDefinition ParseToolDefinition(const json& j, const std::string& source) {
  if (!j.is_object()) throw ToolFileError(source, "a tool definition must be a JSON object");
  ToolDefinition tool;
  tool.source_path = source;
  if (!j.contains("name") || !j["name"].is_string()) {
    throw ToolFileError(source, "'name' is missing or not a string");
  }
  tool.name = j["name"].get<std::string>();
  if (!IsValidToolName(tool.name)) {
    throw ToolFileError(source, "'name' \"" + tool.name +
                                    "\" is not a legal frame name (letters and digits, starting with a "
                                    "letter, no \"To\" followed by an upper-case letter or digit)");
  }
  if (tool.name.size() > 11) {
    throw ToolFileError(source, "'name' \"" + tool.name +
                                    "\" is longer than 11 characters: \"" + tool.name +
                                    "ToTracker\" would exceed OpenIGTLink's 20-character device name");
  }
  if (!j.contains("markers") || !j["markers"].is_array()) {
    throw ToolFileError(source, "'markers' is missing or not an array");
  }
  const json& markers = j["markers"];
  if (markers.size() < 3 || markers.size() > 100) {
    throw ToolFileError(source, "'markers' must hold 3 to 100 points, got " + std::to_string(markers.size()));
  }
  for (std::size_t i = 0; i < markers.size(); ++i) tool.markers.push_back(ReadPoint(markers[i], source, PointKey(i)));

  if (j.contains("marker_diameter")) {
    if (!j["marker_diameter"].is_number()) throw ToolFileError(source, "'marker_diameter' must be a number");
    tool.marker_diameter_mm = j["marker_diameter"].get<double>();
    if (!(tool.marker_diameter_mm > 0.0) || !std::isfinite(tool.marker_diameter_mm) ||
        tool.marker_diameter_mm > 100.0) {
      throw ToolFileError(source, "'marker_diameter' must be between 0 and 100 mm");
    }
  }
  for (std::size_t a = 0; a < tool.markers.size(); ++a) {
    for (std::size_t b = a + 1; b < tool.markers.size(); ++b) {
      const double d = (tool.markers[a] - tool.markers[b]).norm();
      if (d < tool.marker_diameter_mm) {
        throw ToolFileError(source, "markers " + std::to_string(a) + " and " + std::to_string(b) + " are " +
                                        std::to_string(d) + " mm apart, closer than one marker diameter (" +
                                        std::to_string(tool.marker_diameter_mm) + " mm)");
      }
    }
  }
  if (j.contains("dof")) {
    if (!j["dof"].is_number_integer() || (j["dof"].get<int>() != 5 && j["dof"].get<int>() != 6))
      throw ToolFileError(source, "'dof' must be 5 (markers on one axis, no roll) or 6");
    tool.dof = j["dof"].get<int>();
  }
  // Non-collinear: some marker must lie off the line through the two farthest-apart ones.
  const double off_line = OffLineDistance(tool.markers);
  if (tool.dof == 6 && off_line < kCollinearToleranceMm)
    throw ToolFileError(source, "'markers' are collinear: a tool needs a triangle (or \"dof\": 5, markers on its Z axis)");
  if (tool.dof == 5) {
    for (std::size_t i = 0; i < tool.markers.size(); ++i)
      if (tool.markers[i].head<2>().norm() > kCollinearToleranceMm)
        throw ToolFileError(source, "\"dof\": 5 needs every marker on the Z axis (x = y = 0 within " +
                                        std::to_string(kCollinearToleranceMm) + " mm); " + PointKey(i) + " is " +
                                        std::to_string(tool.markers[i].head<2>().norm()) + " mm off it");
  }
  if (j.contains("tip") && !j["tip"].is_null()) tool.tip = ReadPoint(j["tip"], source, "tip");
  if (tool.tip && tool.name.size() > 7) {
    throw ToolFileError(source, "'name' \"" + tool.name + "\" is longer than 7 characters: \"" + tool.name +
                                    "TipTo" + tool.name + "\" would exceed OpenIGTLink's 20-character device name");
  }
  if (j.contains("tip_orientation") && !j["tip_orientation"].is_null()) {
    const json& rows = j["tip_orientation"];
    if (!tool.tip) throw ToolFileError(source, "'tip_orientation' needs a 'tip'");
    if (!rows.is_array() || rows.size() != 3) {
      throw ToolFileError(source, "'tip_orientation' must be a 3x3 rotation [[r00,r01,r02],[...],[...]]");
    }
    Eigen::Matrix3d r;
    for (int i = 0; i < 3; ++i) r.row(i) = ReadPoint(rows[i], source, "tip_orientation").transpose();
    if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || r.determinant() < 0.0) {
      throw ToolFileError(source, "'tip_orientation' is not a rotation (orthonormal, determinant +1, within 1e-6)");
    }
    tool.tip_orientation = r;
  }
  if (tool.dof == 5 && tool.tip && tool.tip->head<2>().norm() > kCollinearToleranceMm)
    throw ToolFileError(source, "'tip' of a \"dof\": 5 tool must lie on its Z axis (its roll is unknown)");
  if (tool.dof == 5 && tool.tip_orientation)
    throw ToolFileError(source, "'tip_orientation' is undefined for a \"dof\": 5 tool (its roll is unknown)");
  if (j.contains("facing") && !j["facing"].is_null()) {
    Eigen::Vector3d f = ReadPoint(j["facing"], source, "facing");
    if (f.norm() < 1e-9) throw ToolFileError(source, "'facing' must not be the zero vector");
    tool.facing = f.normalized();
    if (tool.dof == 5 && std::abs(tool.facing->z()) < std::cos(M_PI / 180.0))
      throw ToolFileError(source, "'facing' of a \"dof\": 5 tool must run along its Z axis (its roll is unknown)");
  }
  const int count = static_cast<int>(tool.markers.size());
  tool.min_visible_markers = std::min(count, std::max(3, std::min(4, count)));
  if (j.contains("min_visible_markers")) {
    if (!j["min_visible_markers"].is_number_integer()) {
      throw ToolFileError(source, "'min_visible_markers' must be an integer");
    }
    const int m = j["min_visible_markers"].get<int>();
    if (m < 3 || m > count) {
      throw ToolFileError(source, "'min_visible_markers' must be between 3 and the number of markers (" +
                                      std::to_string(count) + ")");
    }
    tool.min_visible_markers = m;
  }
  return tool;
}

ToolDefinition LoadToolDefinition(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ToolFileError(path, "cannot open tool file");
  json j;
  try {
    in >> j;
  } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers beyond double
    throw ToolFileError(path, std::string("not valid JSON: ") + e.what());
  }
  return ParseToolDefinition(j, path);
}

json ToolDefinitionToJson(const ToolDefinition& tool) {
  json j;
  j["name"] = tool.name;
  j["markers"] = json::array();
  for (const auto& m : tool.markers) j["markers"].push_back({m.x(), m.y(), m.z()});
  if (tool.tip) j["tip"] = {tool.tip->x(), tool.tip->y(), tool.tip->z()};
  if (tool.tip && tool.tip_orientation) {
    j["tip_orientation"] = json::array();
    for (int i = 0; i < 3; ++i) {
      const Eigen::Matrix3d& r = *tool.tip_orientation;
      j["tip_orientation"].push_back({r(i, 0), r(i, 1), r(i, 2)});
    }
  }
  j["marker_diameter"] = tool.marker_diameter_mm;
  if (tool.facing) j["facing"] = {tool.facing->x(), tool.facing->y(), tool.facing->z()};
  if (tool.dof != 6) j["dof"] = tool.dof;
  const int count = static_cast<int>(tool.markers.size());
  if (tool.min_visible_markers != std::min(count, std::max(3, std::min(4, count)))) {
    j["min_visible_markers"] = tool.min_visible_markers;
  }
  return j;
}

void SaveToolDefinition(const ToolDefinition& tool, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw ToolFileError(path, "cannot write tool file");
  out << ToolDefinitionToJson(tool).dump(2) << "\n";
  if (!out) throw ToolFileError(path, "write failed");
}

std::vector<ToolDefinition> LoadToolDefinitions(const std::vector<std::string>& paths) {
  std::vector<ToolDefinition> tools;
  for (const auto& path : paths) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
      std::vector<std::string> files;
      for (const auto& entry : fs::directory_iterator(path)) {
        if (entry.is_regular_file() && entry.path().extension() == ".json") files.push_back(entry.path().string());
      }
      std::sort(files.begin(), files.end());
      if (files.empty()) throw ToolFileError(path, "folder holds no *.json tool definitions");
      for (const auto& f : files) tools.push_back(LoadToolDefinition(f));
    } else {
      tools.push_back(LoadToolDefinition(path));
    }
  }
  std::set<std::string> names;
  for (const auto& t : tools) {
    if (!names.insert(t.name).second) throw ToolFileError(t.source_path, "tool name \"" + t.name + "\" is used twice");
  }
  return tools;
}

ToolDefinition PaperTool(char type) {
  // Sec. 2.1 and 2.6: six spheres on an isosceles right triangle (legs 100 mm); A1 at the hypotenuse's
  // midpoint (origin), x toward A2, y toward the right-angle vertex A4. A3 and A5 split the legs at a third;
  // where they sit decides the type by L1/L2 = |A2A3|/|A3A4| and L3/L4 = |A4A5|/|A5A6| (Table 3).
  const double h = 70.71, near = 23.57, far = 47.14;
  ToolDefinition tool;
  const Eigen::Vector3d a1(0, 0, 0), a2(h, 0, 0), a4(0, h, 0), a6(-h, 0, 0);
  Eigen::Vector3d a3, a5;
  switch (type) {
    case 'A': a3 = {near, far, 0}; a5 = {-far, near, 0}; break;   // L1/L2 = 2, L3/L4 = 2
    case 'B': a3 = {far, near, 0}; a5 = {-near, far, 0}; break;   // 1/2, 1/2
    case 'C': a3 = {near, far, 0}; a5 = {-near, far, 0}; break;   // 2, 1/2
    default: throw std::invalid_argument(std::string("the paper has tools A, B, C, not ") + type);
  }
  tool.name = std::string("Tool") + type;
  tool.markers = {a1, a2, a3, a4, a5, a6};
  tool.tip = Eigen::Vector3d(0, 214.14, -13.77);
  tool.facing = Eigen::Vector3d::UnitZ();
  tool.min_visible_markers = 4;
  return tool;
}

}  // namespace nir
