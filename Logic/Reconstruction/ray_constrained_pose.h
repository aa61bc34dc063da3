// Rigid tool pose from markers triangulated in both views together with markers seen by one camera
// only: the maximum-likelihood pose under Gaussian errors, by Gauss-Newton on
//   sum_i r_i^T W_i r_i,  r_i = T q_i - p_i,
// with W_i = C_i^-1 for a triangulated marker p_i of covariance C_i, and for a marker seen along one
// camera ray (origin o, unit direction d) the point-to-line form r_i = (I - d d^T)(T q_i - o),
// W_i = (I - d d^T) / ((sigma_rad * depth)^2 + allowance^2): the ray fixes the marker across the line
// of sight only.
// The update is linearised about the markers' centroid c as in target_registration_error.h,
// x_i' = x_i + w x (x_i - c) + v, J_i = [-[x_i - c]x, I]; the parameter covariance is H^-1,
// H = sum J_i^T W_i J_i (Hartley & Zisserman, "Multiple View Geometry", 2nd ed., 5.2.6 and A6.2;
// point-to-line registration as in Olsson, Kahl & Oskarsson, "Branch-and-bound methods for euclidean
// registration problems", PAMI 2009), and a target's covariance is J_t H^-1 J_t^T.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <vector>

namespace nir {

struct PointObservation {
  Eigen::Vector3d model = Eigen::Vector3d::Zero();  // marker in the tool frame
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // triangulated, tracker frame
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();  // of point, mm^2; must be invertible
};

struct RayObservation {
  Eigen::Vector3d model = Eigen::Vector3d::Zero();      // marker in the tool frame
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();     // camera centre, tracker frame
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ(); // unit, towards the marker
  double sigma_rad = 1e-4;                              // angular 1-sigma of the ray
  double allowance_mm = 0.0;  // added in quadrature to its error across the line of sight (sigma_rad * depth)
};

struct RayConstrainedPose {
  Eigen::Isometry3d tracker_from_tool = Eigen::Isometry3d::Identity();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();     // the linearisation point c, tracker frame
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();  // of (w, v) about c
  double cost = 0.0;                        // sum of r_i^T W_i r_i at the solution (chi-square)
  std::vector<double> point_residuals_mm;   // |T q_i - p_i|, per point
  std::vector<double> ray_residuals_mm;     // distance of T q_i from its ray, per ray
};

// Refines `initial`. nullopt when the observations do not fix all six degrees of freedom, a ray
// points away from its marker, or the iteration does not converge.
std::optional<RayConstrainedPose> FitPoseWithRays(const std::vector<PointObservation>& points,
                                                  const std::vector<RayObservation>& rays,
                                                  const Eigen::Isometry3d& initial);

// Covariance (mm^2) of a tool-frame point carried by the pose, e.g. the tip.
Eigen::Matrix3d CarriedPointCovariance(const RayConstrainedPose& pose, const Eigen::Vector3d& tool_point);

}  // namespace nir
