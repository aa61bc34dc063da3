// Least-squares rigid motion between corresponding point sets, optionally weighted: Kabsch 1976,
// Umeyama 1991 (without scale), Arun, Huang & Blostein 1987. The SVD sign correction guarantees a
// rotation, never a reflection.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>
#include <vector>

namespace nir {

struct RigidFitResult {
  Eigen::Isometry3d target_from_source = Eigen::Isometry3d::Identity();
  double rms_mm = 0.0;             // RMS residual (fiducial registration error, FRE)
  std::vector<double> residuals;   // |target_i - T source_i| per point
};

// source and target: same size, at least 3 points, not (nearly) collinear. weights: empty, or one
// non-negative finite weight per point with at least 3 positive. Throws std::invalid_argument on
// degenerate input (too few points, collinear, NaN, mismatched sizes).
RigidFitResult FitRigid(const std::vector<Eigen::Vector3d>& source,
                        const std::vector<Eigen::Vector3d>& target,
                        const std::vector<double>& weights = {});

// The same fit, empty on degenerate input instead of throwing (and, when `problem` is given, the
// reason FitRigid would throw): for the per-frame path, where a degenerate marker set means "tool not
// visible", not an error.
std::optional<RigidFitResult> TryFitRigid(const std::vector<Eigen::Vector3d>& source,
                                          const std::vector<Eigen::Vector3d>& target,
                                          const std::vector<double>& weights = {},
                                          std::string* problem = nullptr);

// The same least-squares fit for exactly three points, in closed form: the optimal rotation turns the
// source triangle's plane onto the target's, then about the target normal by the angle that best
// aligns the centred points, tan(theta) = sum (a_i x b_i).n / sum a_i.b_i (Horn, "Closed-form solution
// of absolute orientation using unit quaternions", JOSA A 4(4), 1987, sec. 6, coplanar points). About
// ten times cheaper than the SVD; the recognizer seeds its hypotheses with it. Throws
// std::invalid_argument when either triangle is degenerate or a point is not finite.
RigidFitResult FitRigidTriangle(const std::array<Eigen::Vector3d, 3>& source,
                                const std::array<Eigen::Vector3d, 3>& target);
// FitRigidTriangle, empty instead of throwing on degenerate input.
std::optional<RigidFitResult> TryFitRigidTriangle(const std::array<Eigen::Vector3d, 3>& source,
                                                  const std::array<Eigen::Vector3d, 3>& target,
                                                  std::string* problem = nullptr);

}  // namespace nir
