// JSON Lines tracking output of docs/interfaces.md ("Tracking output"), via nlohmann-json.
#include "Sequence/tracking_jsonl.h"

#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>

namespace nir {
namespace {

using nlohmann::json;

json PointToJson(const Eigen::Vector3d& p) { return json::array({p.x(), p.y(), p.z()}); }

[[noreturn]] void Fail(const std::string& key, const std::string& what) {
  throw std::runtime_error(key + ": " + what);
}

double NumberAt(const json& value, const std::string& key) {
  if (!value.is_number()) Fail(key, "expected a number, got " + std::string(value.type_name()));
  const double x = value.get<double>();
  if (!std::isfinite(x)) Fail(key, "not finite");
  return x;
}

Eigen::Vector3d PointFromJson(const json& value, const std::string& key) {
  if (!value.is_array() || value.size() != 3) Fail(key, "expected [x, y, z]");
  return {NumberAt(value[0], key + "[0]"), NumberAt(value[1], key + "[1]"),
          NumberAt(value[2], key + "[2]")};
}

const json& Require(const json& object, const char* name, const std::string& prefix) {
  auto it = object.find(name);
  if (it == object.end()) Fail(prefix + name, "missing");
  return *it;
}

ToolPose ToolPoseFromJson(const json& value, const std::string& key) {
  if (!value.is_object()) Fail(key, "expected an object");
  ToolPose pose;
  const json& name = Require(value, "name", key + ".");
  if (!name.is_string()) Fail(key + ".name", "expected a string");
  pose.name = name.get<std::string>();
  const json& visible = Require(value, "visible", key + ".");
  if (!visible.is_boolean()) Fail(key + ".visible", "expected true or false");
  pose.visible = visible.get<bool>();
  if (pose.visible) {
    const json& matrix = Require(value, "matrix", key + ".");
    const std::string mkey = key + ".matrix";
    if (!matrix.is_array() || matrix.size() != 4) Fail(mkey, "expected a 4x4 array of rows");
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) {
      const json& row = matrix[r];
      if (!row.is_array() || row.size() != 4) Fail(mkey, "expected a 4x4 array of rows");
      for (int c = 0; c < 4; ++c)
        m(r, c) = NumberAt(row[c], mkey + "[" + std::to_string(r) + "][" + std::to_string(c) + "]");
    }
    if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
      Fail(mkey, "last row must be [0, 0, 0, 1]");
    const Eigen::Matrix3d rotation = m.topLeftCorner<3, 3>();
    if ((rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-4 ||
        rotation.determinant() < 0)
      Fail(mkey, "upper-left 3x3 is not a rotation");
    pose.tracker_from_tool.linear() = rotation;
    pose.tracker_from_tool.translation() = m.block<3, 1>(0, 3);
  }
  if (auto it = value.find("tip"); it != value.end() && !it->is_null())
    pose.tip = PointFromJson(*it, key + ".tip");
  if (auto it = value.find("fre"); it != value.end() && !it->is_null())
    pose.fre_mm = NumberAt(*it, key + ".fre");
  if (auto it = value.find("tip_error"); it != value.end() && !it->is_null())
    pose.tip_error_mm = NumberAt(*it, key + ".tip_error");
  if (auto it = value.find("dof"); it != value.end() && !it->is_null()) {
    if (!it->is_number_integer() || (*it != 5 && *it != 6)) Fail(key + ".dof", "expected 5 or 6");
    pose.dof = it->get<int>();
  }
  if (auto it = value.find("markers"); it != value.end() && !it->is_null()) {
    if (!it->is_array()) Fail(key + ".markers", "expected an array");
    for (std::size_t i = 0; i < it->size(); ++i) {
      const json& marker = (*it)[i];
      if (marker.is_null())
        pose.markers.emplace_back(std::nullopt);
      else
        pose.markers.emplace_back(PointFromJson(marker, key + ".markers[" + std::to_string(i) + "]"));
    }
  }
  return pose;
}

}  // namespace

nlohmann::json TrackedFrameToJson(const TrackedFrame& frame) {
  json tools = json::array();
  for (const ToolPose& pose : frame.tools) {
    json tool = {{"name", pose.name}, {"visible", pose.visible}};
    if (pose.dof == 5) tool["dof"] = 5;  // the matrix's Z is the axis, its roll a convention (axis_pose.h)
    if (pose.visible) {
      const Eigen::Matrix4d m = pose.tracker_from_tool.matrix();
      json matrix = json::array();
      for (int r = 0; r < 4; ++r) matrix.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
      tool["matrix"] = matrix;
      if (pose.tip) tool["tip"] = PointToJson(*pose.tip);
      tool["fre"] = pose.fre_mm;
      if (pose.tip && pose.tip_error_mm > 0.0) tool["tip_error"] = pose.tip_error_mm;
    }
    json markers = json::array();
    for (const auto& marker : pose.markers) markers.push_back(marker ? PointToJson(*marker) : json());
    tool["markers"] = markers;
    tools.push_back(tool);
  }
  json stray = json::array();
  for (const auto& p : frame.stray_markers) stray.push_back(PointToJson(p));
  return {{"frame", frame.frame}, {"timestamp", frame.timestamp}, {"tools", tools},
          {"stray_markers", stray}};
}

TrackedFrame TrackedFrameFromJson(const nlohmann::json& value) {
  if (!value.is_object()) Fail("frame object", "expected a JSON object");
  TrackedFrame frame;
  const json& name = Require(value, "frame", "");
  if (!name.is_string()) Fail("frame", "expected a string");
  frame.frame = name.get<std::string>();
  if (auto it = value.find("timestamp"); it != value.end() && !it->is_null())
    frame.timestamp = NumberAt(*it, "timestamp");
  const json& tools = Require(value, "tools", "");
  if (!tools.is_array()) Fail("tools", "expected an array");
  for (std::size_t i = 0; i < tools.size(); ++i)
    frame.tools.push_back(ToolPoseFromJson(tools[i], "tools[" + std::to_string(i) + "]"));
  if (auto it = value.find("stray_markers"); it != value.end() && !it->is_null()) {
    if (!it->is_array()) Fail("stray_markers", "expected an array");
    for (std::size_t i = 0; i < it->size(); ++i)
      frame.stray_markers.push_back(
          PointFromJson((*it)[i], "stray_markers[" + std::to_string(i) + "]"));
  }
  return frame;
}

std::string TrackedFrameToJsonLine(const TrackedFrame& frame) {
  return TrackedFrameToJson(frame).dump();
}

std::vector<TrackedFrame> ReadTrackedFrames(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::vector<TrackedFrame> frames;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;  // blank lines are allowed
    try {
      frames.push_back(TrackedFrameFromJson(json::parse(line)));
    } catch (const std::exception& e) {
      throw std::runtime_error(path + ":" + std::to_string(number) + ": " + e.what());
    }
  }
  return frames;
}

}  // namespace nir
