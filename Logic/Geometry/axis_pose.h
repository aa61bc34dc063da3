// Five-degree-of-freedom tools: markers on one line fix a position and an axis, never the roll about
// that axis. Such a tool's markers lie on its tool frame's Z axis ("dof": 5, docs/interfaces.md); its
// pose is published as a full transform whose Z runs along the axis and whose roll follows one stated
// rule (AxisRotation), so that a PLUS client reads it like any transform and the roll never jitters.
// The fit is the least-squares line through the matched markers with their known spacing along it
// (the 1-D case of Arun, Huang & Blostein 1987: the rotation reduces to the direction that best aligns
// the centred spacings with the centred points, d = sum z_i a_i / |sum z_i a_i|).
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "Geometry/rigid_fit.h"

namespace nir {

// Largest distance of a point from the line through the two points farthest apart, mm; 0 for fewer
// than two distinct points.
double OffLineDistance(const std::vector<Eigen::Vector3d>& points);

// Markers within this of one line are collinear (a 5-DOF tool); a 6-DOF tool needs one farther off.
constexpr double kCollinearToleranceMm = 1.0;

// The rotation published for a 5-DOF tool whose axis (unit, tracker frame) is `axis`: Z along the
// axis; X the direction toward the cameras (the tracker's -Z) with its component along the axis
// removed; Y = Z x X. When the axis is within 1 degree of the tracker's Z (a pose in which the left
// camera sees the markers one behind another), X is taken from the tracker's -Y instead.
Eigen::Matrix3d AxisRotation(const Eigen::Vector3d& axis);

// Least-squares 5-DOF pose: source points on the tool's Z axis (their x, y are ignored), target the
// measured points; weights empty or one non-negative weight per point. target_from_source has the
// rotation AxisRotation(fitted axis) and the origin on the fitted line. Empty (and `problem` says why)
// with fewer than 2 points, fewer than two distinct source z values, or non-finite input.
std::optional<RigidFitResult> TryFitAxisPose(const std::vector<Eigen::Vector3d>& source,
                                             const std::vector<Eigen::Vector3d>& target,
                                             const std::vector<double>& weights = {},
                                             std::string* problem = nullptr);

// For collinear markers given in any frame: the motion that puts them on the Z axis (file_from_axis:
// p_file = file_from_axis * p_axis), Z pointing from the first marker toward the farthest one, the
// origin the foot of the file frame's origin on the line. Used to bring imported files into the 5-DOF
// tool frame. Empty when the markers are not collinear within kCollinearToleranceMm.
std::optional<Eigen::Isometry3d> AxisFrameOfCollinear(const std::vector<Eigen::Vector3d>& markers);

}  // namespace nir
