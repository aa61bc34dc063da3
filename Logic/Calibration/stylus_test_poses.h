// Shared by the pivot and spin calibration tests: poses of the paper's tool A (six markers,
// tip (0, 214.14, -13.77)) pivoting about its tip or spinning about a known shaft through it. With
// marker noise, each pose is what a tracker reports: the markers are moved by isotropic Gaussian
// noise (sigma per axis, mm) and the tool pose is the least-squares rigid fit (Geometry/rigid_fit.h)
// of the definition onto them, so the noise reaches both rotation and translation as it does in use.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "Geometry/rigid_fit.h"
#include "Geometry/tool_definition.h"
#include "Testing/random_draws.h"

namespace nir::testing {

inline const Eigen::Vector3d kStylusTip(0.0, 214.14, -13.77);
inline const Eigen::Vector3d kStylusPivot(30.0, -20.0, 1400.0);
// The shaft, from the tip back toward the markers (tool frame): 6 deg off the tip offset's
// direction, so that the shaft is not simply the tip offset.
inline Eigen::Vector3d StylusShaft() {
  const Eigen::Vector3d back = -kStylusTip.normalized();
  return (Eigen::AngleAxisd(6.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()) * back).normalized();
}

// The pose a tracker reports for a true pose when each marker is seen with noise sigma_mm.
inline Eigen::Isometry3d Measured(const Eigen::Isometry3d& truth, double sigma_mm,
                                  std::mt19937& random) {
  if (sigma_mm <= 0.0) return truth;
  static const std::vector<Eigen::Vector3d> markers = PaperTool('A').markers;
  std::normal_distribution<double> noise(0.0, sigma_mm);
  std::vector<Eigen::Vector3d> seen;
  for (const auto& m : markers) {
    seen.push_back(truth * m + testing::DrawVector3(noise, random));
  }
  return FitRigid(markers, seen).target_from_source;
}

// A nominal orientation: the shaft points away from the cameras and down.
inline Eigen::Matrix3d NominalStylusRotation() {
  return (Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

// Pivoting about the tip: tilted up to max_tilt_deg about random axes across the shaft and turned
// about it by up to +-30 deg.
inline std::vector<Eigen::Isometry3d> PivotPosesWithMarkerNoise(int count, double max_tilt_deg,
                                                                double sigma_mm,
                                                                std::uint32_t seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Eigen::Matrix3d nominal = NominalStylusRotation();
  const Eigen::Vector3d shaft = (nominal * kStylusTip).normalized();
  const Eigen::Vector3d across = shaft.unitOrthogonal(), across2 = shaft.cross(across);
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < count; ++i) {
    const double angle = unit(random) * M_PI;
    const Eigen::Vector3d axis = std::cos(angle) * across + std::sin(angle) * across2;
    Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
    const double spin = unit(random);  // drawn before the tilt (random_draws.h)
    const double tilt = std::abs(unit(random));
    truth.linear() = Eigen::AngleAxisd(tilt * max_tilt_deg * M_PI / 180.0, axis) *
                     Eigen::AngleAxisd(spin * 30.0 * M_PI / 180.0, shaft) * nominal;
    truth.translation() = kStylusPivot - truth.linear() * kStylusTip;
    poses.push_back(Measured(truth, sigma_mm, random));
  }
  return poses;
}

// Spinning about the shaft through the tip (held in the divot) by spin_range_deg in equal steps,
// the shaft itself tilted 20 deg from the nominal. shaft_in_tool: the true spin axis (tool frame).
inline std::vector<Eigen::Isometry3d> SpinPosesWithMarkerNoise(int count, double spin_range_deg,
                                                               double sigma_mm, std::uint32_t seed,
                                                               const Eigen::Vector3d& shaft_in_tool,
                                                               const Eigen::Vector3d& tip_in_tool) {
  std::mt19937 random(seed);
  const Eigen::Matrix3d base =
      Eigen::AngleAxisd(20.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()) * NominalStylusRotation();
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < count; ++i) {
    const double angle = spin_range_deg * M_PI / 180.0 * i / std::max(1, count - 1);
    Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
    truth.linear() = base * Eigen::AngleAxisd(angle, shaft_in_tool.normalized());
    truth.translation() = kStylusPivot - truth.linear() * tip_in_tool;
    poses.push_back(Measured(truth, sigma_mm, random));
  }
  return poses;
}

// Angle between two directions, degrees.
inline double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

}  // namespace nir::testing
