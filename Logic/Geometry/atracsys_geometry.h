// Atracsys fusionTrack / spryTrack geometry files (.ini): "[geometry]" with count and id,
// "[fiducialN]" with x, y, z (mm) and optional normalX/normalY/normalZ, optional "[pivot]" (or "[tip]")
// with x, y, z: the tool tip. Followed: PlusLib src/PlusDataCollection/Atracsys/AtracsysTracker.cxx
// (IniFile, ParseIniFile: required sections and keys) and the geometry files of PlusLibData
// ConfigFiles/AtracsysTools/.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "Geometry/tool_definition.h"

namespace nir {

struct AtracsysGeometry {
  int id = 0;
  std::vector<Eigen::Vector3d> fiducials;                 // tool frame, mm
  std::vector<std::optional<Eigen::Vector3d>> normals;    // per fiducial, when given
  std::optional<Eigen::Vector3d> tip;                     // [pivot] (or [tip] with x, y, z)
};

// Throws ToolFileError naming `source`, the line or the section and key ("[fiducial2] y: missing").
AtracsysGeometry ParseAtracsysGeometry(const std::string& text, const std::string& source = "");
AtracsysGeometry LoadAtracsysGeometry(const std::string& path);

// The tool: fiducials as markers, the pivot as tip, facing = the mean normal when every fiducial gives
// one and they agree. name must be given (file names are the usual source: "geometry101").
ToolDefinition AtracsysGeometryToTool(const AtracsysGeometry& geometry, const std::string& name,
                                      const std::string& source = "");

// A tool name from a geometry file's name: its letters and digits when they fit the name rules
// (ParseToolDefinition: at most 7 characters with a tip, 11 without), else its last word that fits
// ("atracsys-stylus.ini" -> "stylus"), else the letters and digits cut to the limit. Throws
// ToolFileError saying which --name to give when none of these is a legal name.
std::string AtracsysToolName(const std::string& path, bool has_tip);

}  // namespace nir
