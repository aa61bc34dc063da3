// Least-squares rigid motion between corresponding point sets, optionally weighted: Kabsch 1976,
// Umeyama 1991 (without scale), Arun, Huang & Blostein 1987. The SVD sign correction guarantees a
// rotation, never a reflection.
#pragma once

#include <Eigen/Geometry>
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

}  // namespace nir
