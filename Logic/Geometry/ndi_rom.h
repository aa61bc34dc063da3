// NDI tool definition files (.rom, "SROM" images for Polaris / Vega passive tools): reading the marker
// geometry, marker normals, minimum marker count and marker type, with the checksum verified.
//
// Layout (752 bytes, little endian), as documented by jhu-saw/sawNDITracker (the ROM format notes of its
// tool-definition converter) and checked here on three real files (Testing/Data/ndi-rom/): "NDI" at 0;
// uint16 checksum at 4 = sum of bytes 6..751 mod 2^16; byte 24 maximum marker angle (degrees); byte 28
// marker count (3..20); byte 32 minimum marker count; float32 at 36 maximum marker error (mm); float32
// xyz marker positions from 72 (20 slots), marker normals from 312 (20 slots); manufacturer (12 chars) at
// 580, part number (20 chars) at 592; byte 655 marker type (41 passive sphere, 49 passive disc, 57 Radix
// lens).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "Geometry/tool_definition.h"

namespace nir {

struct NdiRom {
  std::string manufacturer;
  std::string part_number;
  int marker_count = 0;
  int min_marker_count = 0;
  int max_marker_angle_deg = 0;
  double max_marker_error_mm = 0.0;
  std::vector<Eigen::Vector3d> markers;  // tool frame, mm
  std::vector<Eigen::Vector3d> normals;  // per marker; zero where the file gives none
  int marker_type = 0;
  std::uint16_t checksum = 0;
};

constexpr std::size_t kNdiRomSize = 752;

// Throws ToolFileError (naming `source` and the field) for a wrong size, magic, checksum, marker count
// or minimum marker count, or a non-finite coordinate.
NdiRom ParseNdiRom(const std::vector<unsigned char>& bytes, const std::string& source = "");
NdiRom LoadNdiRom(const std::string& path);
// "passive sphere", "passive disc", "Radix lens", or "type N".
std::string NdiMarkerTypeName(int type);
// The 16-bit checksum a .rom file stores at byte 4: sum of bytes 6 to the end.
std::uint16_t NdiRomChecksum(const std::vector<unsigned char>& bytes);

// Whether a marker type is one this tracker sees: the passive types of sawNDITracker's notes (41, 49,
// 57). Any other value (active IRED markers, which NDI's system fires in sequence) is refused.
bool IsPassiveNdiMarkerType(int type);

// The tool: markers as given (collinear ones, within kCollinearToleranceMm: a "dof": 5 tool, moved so
// that the line is its Z axis, Geometry/axis_pose.h AxisFrameOfCollinear); facing = the mean marker normal when the file gives normals that agree
// (every given normal within 90 degrees of their mean); min_visible_markers = the file's minimum marker
// count (at least 3). name: empty for the part number made a tool name (letters and digits; prefixed by
// the manufacturer when it starts with a digit). Validated as any tool definition (ToolFileError);
// refused (ToolFileError naming byte 655) when the marker type is not passive.
ToolDefinition NdiRomToTool(const NdiRom& rom, const std::string& name = "", const std::string& source = "");

}  // namespace nir
