// Two-view triangulation of a point from undistorted normalized coordinates in the left and right
// cameras, given right_from_left (X_r = R X_l + t). Results are in the left (tracker) frame, mm.
//  - kPaperClosedForm: the paper's eq. (14)-(17): depth from the right view's x (or y) coordinate.
//  - kMidpoint: midpoint of the common perpendicular of the two rays (Hartley & Zisserman 12.5,
//    Beardsley et al. 1994).
//  - kLinear: homogeneous DLT with SVD (Hartley & Zisserman 12.2).
//  - kOptimal: Lindstrom, "Triangulation made easy", CVPR 2010 (niter2): corrects both points to the
//    nearest pair satisfying the epipolar constraint (the L2-optimal solution of Hartley & Sturm 1997),
//    then intersects the rays, which now meet exactly.
#pragma once

#include <Eigen/Geometry>
#include <string>

#include "Geometry/stereo_rig.h"

namespace nir {

enum class TriangulationMethod { kPaperClosedForm, kMidpoint, kLinear, kOptimal };

struct TriangulatedPoint {
  Eigen::Vector3d point_left = Eigen::Vector3d::Zero();  // mm, left camera frame
  // Distance of the right point to the epipolar line of the left point, normalized units of the right
  // camera (multiply by its focal length for pixels).
  double epipolar_distance = 0.0;
  double ray_gap_mm = 0.0;    // shortest distance between the two back-projected rays
  bool in_front = false;      // positive depth in both cameras
};

TriangulatedPoint Triangulate(const Eigen::Vector2d& left_normalized,
                              const Eigen::Vector2d& right_normalized,
                              const Eigen::Isometry3d& right_from_left, TriangulationMethod method);

// Essential matrix E = [t]x R with x_r^T E x_l = 0 (Hartley & Zisserman 9.6).
Eigen::Matrix3d EssentialMatrix(const Eigen::Isometry3d& right_from_left);

// Signed distance (normalized right-image units) of right_normalized to the epipolar line of
// left_normalized, for essential matrix E.
double EpipolarDistance(const Eigen::Matrix3d& essential, const Eigen::Vector2d& left_normalized,
                        const Eigen::Vector2d& right_normalized);

const char* ToString(TriangulationMethod method);
// Accepts "paper", "midpoint", "linear", "optimal"; throws std::invalid_argument otherwise.
TriangulationMethod TriangulationMethodFromString(const std::string& name);

}  // namespace nir
