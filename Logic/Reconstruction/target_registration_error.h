// Predicted error of a point carried by a rigid-body fit (the tool tip): first-order propagation of the
// markers' localisation covariances through the least-squares rigid fit (Arun et al. 1987) to a target
// point. The fit is linearised about the fitted pose, p_i = q_i + w x q_i + t, and solved by the normal
// equations N x = sum J_i^T e_i with J_i = [-[q_i]x, I]; for an unweighted fit the parameter covariance
// is the sandwich N^-1 (sum J_i^T C_i J_i) N^-1, and the target's is J_t Cov J_t^T. With isotropic
// equal marker errors it reduces to Fitzpatrick, West & Maurer, "Predicting error in rigid-body
// point-based registration", IEEE TMI 17(5), 1998, eq. 46; this form also holds for the depth-dominated
// errors of stereo triangulation.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

namespace nir {

// fitted_markers: the markers where the fit puts them (tracker frame, mm); marker_covariances: their
// measured positions' covariances (mm^2), same order; target: where the fit puts the target. Returns
// the target's 3x3 covariance, or nullopt with fewer than 3 markers or a degenerate (collinear) set.
// weights: those of a weighted fit (empty: unweighted); the parameter covariance is then
// N^-1 (sum w_i^2 J_i^T C_i J_i) N^-1 with N = sum w_i J_i^T J_i.
std::optional<Eigen::Matrix3d> PredictTargetCovariance(const std::vector<Eigen::Vector3d>& fitted_markers,
                                                       const std::vector<Eigen::Matrix3d>& marker_covariances,
                                                       const Eigen::Vector3d& target,
                                                       const std::vector<double>& weights = {});

// The same for a 5-DOF tool (markers on one line, Geometry/axis_pose.h): the fit has no roll, so the
// rotation is linearised about the two directions perpendicular to the markers' line, w = a u + b v
// (J_i = [-[q_i]x u, -[q_i]x v, I], 5 parameters), and the target is taken on that line (the tip of a
// 5-DOF tool), where the roll does not move it. With isotropic marker errors sigma^2 I and the target
// at distance L from the markers' centroid this is sigma^2 (1/N) along the line and
// sigma^2 (1/N + L^2 / sum_i z_i^2) across it (z_i the centred positions along the line): the 1-D case
// of Fitzpatrick, West & Maurer 1998. Nullopt with fewer than 2 markers, markers that coincide, or
// markers not on one line (off it by more than 1 mm).
std::optional<Eigen::Matrix3d> PredictAxisTargetCovariance(const std::vector<Eigen::Vector3d>& fitted_markers,
                                                           const std::vector<Eigen::Matrix3d>& marker_covariances,
                                                           const Eigen::Vector3d& target,
                                                           const std::vector<double>& weights = {});

}  // namespace nir
