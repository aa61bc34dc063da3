// A rigid tool: marker centres in the tool frame, optional tip, marker size and facing side.
// File format: docs/interfaces.md ("Tool definition").
#pragma once

#include <Eigen/Core>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace nir {

struct ToolDefinition {
  std::string name;
  std::vector<Eigen::Vector3d> markers;   // tool frame, mm, in definition order
  std::optional<Eigen::Vector3d> tip;     // tool frame, mm
  // Extension key "tip_orientation" (needs "tip"): the rotation of the tip frame in the tool frame,
  // so that <Tool>TipTo<Tool> = [tip_orientation | tip]; its -Z runs along the shaft from the tip
  // toward the markers (spin calibration, Calibration/spin_calibration.h). Absent: identity.
  std::optional<Eigen::Matrix3d> tip_orientation;
  double marker_diameter_mm = 11.5;
  std::optional<Eigen::Vector3d> facing;  // unit vector (tool frame): side the markers are seen from
  // Fewest markers that may identify the tool (extension key "min_visible_markers"); defaults to
  // min(4, markers) for tools of 4+ markers, never below 3.
  int min_visible_markers = 3;
  // Extension key "dof": 6 (default) or 5: markers on the tool frame's Z axis, pose without roll
  // (Geometry/axis_pose.h); a tip, if any, on that axis; "facing" along it; no "tip_orientation".
  int dof = 6;
  std::string source_path;                // where it was loaded from, for messages
};

class ToolFileError : public std::runtime_error {
 public:
  ToolFileError(const std::string& file, const std::string& what)
      : std::runtime_error(file.empty() ? what : file + ": " + what) {}
};

// Parses and validates. Rules: name follows PLUS frame rules (letters and digits, starting with a
// letter, no "To" followed by an upper-case letter or digit, not ending in "To"), at most 11 characters
// so that "<Tool>ToTracker" fits OpenIGTLink's 20-character device names, at most 7 with a tip
// ("<Tool>TipTo<Tool>"); 3..100 markers, finite, not all collinear (unless "dof": 5, which needs them
// on the Z axis), no two closer than one marker diameter; tip finite; facing non-zero. Throws ToolFileError naming the file and the key.
ToolDefinition ParseToolDefinition(const nlohmann::json& json, const std::string& source = "");
ToolDefinition LoadToolDefinition(const std::string& path);
nlohmann::json ToolDefinitionToJson(const ToolDefinition& tool);
void SaveToolDefinition(const ToolDefinition& tool, const std::string& path);
// Files and folders (every *.json inside, sorted); names must be unique.
std::vector<ToolDefinition> LoadToolDefinitions(const std::vector<std::string>& paths);
bool IsValidToolName(const std::string& name);

// The paper's tools A, B, C (sec. 2.1, 2.6); same as Resources/Tools/*.json.
ToolDefinition PaperTool(char type);

}  // namespace nir
