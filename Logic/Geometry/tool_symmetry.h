// Which tools a tracker can tell apart: rigid motions that map one tool's marker set onto another's
// (markers permuted), and rigid self-motions of a tool other than the identity. Found by aligning
// every ordered choice of a non-collinear base triple with matching distances (Horn 1987 / Kabsch fit
// of the whole set under the induced correspondence), within a tolerance. A 5-DOF tool ("dof": 5, markers
// on a line) coincides with a tool wherever its markers land on the other's along some line of markers,
// also a line within a larger 6-DOF tool (Geometry/axis_pose.h).
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "Geometry/tool_definition.h"

namespace nir {

struct RigidCoincidence {
  std::string first, second;               // tool names (equal for a self-symmetry)
  Eigen::Isometry3d second_from_first;     // maps first's markers onto second's
  std::vector<int> permutation;            // first marker i lands on second marker permutation[i]
  double rms_mm = 0.0;
  // Angle between first's facing direction, moved, and second's (NaN when either tool has none).
  double facing_angle_deg = 0.0;
  // Whether the facing directions tell the two apart: markers seen from opposite hemispheres (> 90 deg).
  bool facing_distinguishes = false;
};

struct ToolPairReport {
  std::string first, second;
  // How far apart the two tools' inter-marker distance sets are: the largest, over every segment of
  // either tool, of its length's distance to the nearest segment length of the other tool (mm). A
  // recognizer matching segment lengths tells the two apart when its tolerance is below this; 0 when
  // every segment length of one occurs in the other.
  double smallest_distinguishing_difference_mm = 0.0;
  bool congruent = false;
};

struct ToolSetReport {
  std::vector<RigidCoincidence> coincidences;  // between different tools
  std::vector<RigidCoincidence> self_symmetries;
  std::vector<ToolPairReport> pairs;           // every pair of tools
};

// tolerance_mm: largest marker misfit for two sets to count as the same.
std::vector<RigidCoincidence> FindRigidCoincidences(const ToolDefinition& first,
                                                    const ToolDefinition& second,
                                                    double tolerance_mm, bool exclude_identity);
ToolSetReport CheckToolSet(const std::vector<ToolDefinition>& tools, double tolerance_mm = 0.5);

}  // namespace nir
