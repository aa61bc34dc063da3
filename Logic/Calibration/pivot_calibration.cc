// Pivot calibration: Z. Yaniv, "Which pivot calibration?", SPIE Medical Imaging 2015 (algebraic one
// step, algebraic two step, sphere fitting); RANSAC after Fischler & Bolles 1981; linear sphere fit
// after I. Kasa 1976; iterative 3-sigma equation removal, the orientation-spread test and the mean
// error as IGSIO's IGSIOCalibration/vtkIGSIOPivotCalibrationAlgo.cxx and
// vtkIGSIOAbstractStylusCalibrationAlgo.cxx; the 3N-coordinate RMS as scikit-surgerycalibration's
// sksurgerycalibration/algorithms/pivot.py. See pivot_calibration.h.
#include "Calibration/pivot_calibration.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>

#include "Calibration/pose_input_filter.h"

namespace nir {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

struct Solution {
  Eigen::Vector3d tip_in_tool = Eigen::Vector3d::Zero();
  Eigen::Vector3d pivot_in_tracker = Eigen::Vector3d::Zero();
};

std::vector<Eigen::Isometry3d> Select(const std::vector<Eigen::Isometry3d>& poses,
                                      const std::vector<bool>& used) {
  std::vector<Eigen::Isometry3d> selected;
  for (std::size_t i = 0; i < poses.size(); ++i)
    if (used[i]) selected.push_back(poses[i]);
  return selected;
}

// Least squares of [R_i | -I] [p_tool; p_pivot] = -t_i. Returns false when the system is rank
// deficient (fewer than 3 poses, or rotations about one axis).
bool SolveAlgebraicOneStep(const std::vector<Eigen::Isometry3d>& poses, Solution* solution) {
  const int n = static_cast<int>(poses.size());
  Eigen::MatrixXd a(3 * n, 6);
  Eigen::VectorXd b(3 * n);
  for (int i = 0; i < n; ++i) {
    a.block<3, 3>(3 * i, 0) = poses[i].linear();
    a.block<3, 3>(3 * i, 3) = -Eigen::Matrix3d::Identity();
    b.segment<3>(3 * i) = -poses[i].translation();
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  qr.setThreshold(1e-9);
  if (qr.rank() < 6) return false;
  const Eigen::VectorXd x = qr.solve(b);
  solution->tip_in_tool = x.head<3>();
  solution->pivot_in_tracker = x.tail<3>();
  return true;
}

// The aos system's rows (3 per pose) and IGSIO's iterative removal of equations whose residual lies
// outlier_sigma standard deviations or more from the mean residual (igsioMath::LSQRMinimize and
// RemoveOutliersFromLSQR; population standard deviation, as there). IGSIO stops when 8 or fewer
// equations remain (MINIMUM_NUMBER_OF_CALIBRATION_EQUATIONS) and fails. One deviation: IGSIO, on
// exactly consistent data (standard deviation 0), would drop every equation; here a spread below
// 1e-9 mm counts as no outlier. Returns the pose mask (a pose with any equation dropped is an
// outlier) and the solution of the equations kept; false if too few equations remain.
bool SolveIterativeThreeSigma(const std::vector<Eigen::Isometry3d>& poses, double sigma,
                              Solution* solution, std::vector<bool>* pose_used) {
  const int n = static_cast<int>(poses.size());
  Eigen::MatrixXd a_all(3 * n, 6);
  Eigen::VectorXd b_all(3 * n);
  for (int i = 0; i < n; ++i) {
    a_all.block<3, 3>(3 * i, 0) = poses[i].linear();
    a_all.block<3, 3>(3 * i, 3) = -Eigen::Matrix3d::Identity();
    b_all.segment<3>(3 * i) = -poses[i].translation();
  }
  std::vector<int> rows(3 * n);
  std::iota(rows.begin(), rows.end(), 0);
  constexpr std::size_t kMinimumEquations = 8;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(6);
  while (rows.size() > kMinimumEquations) {
    const int m = static_cast<int>(rows.size());
    Eigen::MatrixXd a(m, 6);
    Eigen::VectorXd b(m);
    for (int r = 0; r < m; ++r) {
      a.row(r) = a_all.row(rows[r]);
      b(r) = b_all(rows[r]);
    }
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
    qr.setThreshold(1e-9);
    if (qr.rank() < 6) return false;
    x = qr.solve(b);
    const Eigen::VectorXd difference = a * x - b;
    const double mean = difference.mean();
    const double stdev = std::sqrt((difference.array() - mean).square().sum() / m);
    if (stdev < 1e-9) break;
    std::vector<int> kept;
    for (int r = 0; r < m; ++r) {
      if (std::abs(difference(r) - mean) < sigma * stdev) kept.push_back(rows[r]);
    }
    if (kept.size() == rows.size()) break;
    rows = std::move(kept);
    if (rows.size() <= kMinimumEquations) return false;
  }
  solution->tip_in_tool = x.head<3>();
  solution->pivot_in_tracker = x.tail<3>();
  std::vector<int> equations_kept(n, 0);
  for (int r : rows) ++equations_kept[r / 3];
  pose_used->assign(n, false);
  for (int i = 0; i < n; ++i) (*pose_used)[i] = equations_kept[i] == 3;
  return true;
}

// Given the pivot, R_i p_tool + t_i = p_pivot has the least-squares solution mean_i R_i^T (p - t_i).
Eigen::Vector3d ToolOffsetFromPivot(const std::vector<Eigen::Isometry3d>& poses,
                                    const Eigen::Vector3d& pivot) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& pose : poses) sum += pose.linear().transpose() * (pivot - pose.translation());
  return sum / static_cast<double>(poses.size());
}

// Kasa's linear sphere fit |t|^2 = 2 c.t + (r^2 - |c|^2), on centred data for conditioning.
Eigen::Vector3d FitSphereCentreAlgebraic(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  const int n = static_cast<int>(points.size());
  Eigen::MatrixXd a(n, 4);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d q = points[i] - mean;
    a.row(i) << 2.0 * q.transpose(), 1.0;
    b(i) = q.squaredNorm();
  }
  const Eigen::Vector4d x = a.colPivHouseholderQr().solve(b);
  return mean + x.head<3>();
}

// Geometric sphere fit: minimises sum (|t_i - c| - r)^2 by Gauss-Newton from the algebraic centre.
Eigen::Vector3d FitSphereCentreGeometric(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d centre = FitSphereCentreAlgebraic(points);
  double radius = 0.0;
  for (const auto& p : points) radius += (p - centre).norm();
  radius /= static_cast<double>(points.size());
  const int n = static_cast<int>(points.size());
  for (int iteration = 0; iteration < 50; ++iteration) {
    Eigen::MatrixXd j(n, 4);
    Eigen::VectorXd r(n);
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d d = points[i] - centre;
      const double length = std::max(d.norm(), 1e-12);
      r(i) = length - radius;
      j.row(i) << -(d / length).transpose(), -1.0;
    }
    const Eigen::Vector4d step = (j.transpose() * j).ldlt().solve(-j.transpose() * r);
    if (!step.allFinite()) break;
    centre += step.head<3>();
    radius += step(3);
    if (step.norm() < 1e-10) break;
  }
  return centre;
}

double Residual(const Eigen::Isometry3d& pose, const Solution& solution) {
  return (pose * solution.tip_in_tool - solution.pivot_in_tracker).norm();
}

void CheckPoses(const std::vector<Eigen::Isometry3d>& poses) {
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (!poses[i].matrix().allFinite()) {
      throw PivotCalibrationError(CalibrationOutcome::kInvalidInput,
                                  "pose " + std::to_string(i) + " has non-finite values");
    }
    const double off = (poses[i].linear().transpose() * poses[i].linear() -
                        Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (off > 1e-3 || poses[i].linear().determinant() < 0.0) {
      std::ostringstream message;
      message << "pose " << i << " is not a rotation (max |R^T R - I| = " << off << ")";
      throw PivotCalibrationError(CalibrationOutcome::kInvalidInput, message.str());
    }
  }
}

void CheckQuality(const std::vector<Eigen::Isometry3d>& poses, const PivotOptions& options,
                  const std::string& which, PivotResult* result) {
  if (static_cast<int>(poses.size()) < options.min_poses) {
    throw PivotCalibrationError(CalibrationOutcome::kNotEnoughPoints,
                                which + ": " + std::to_string(poses.size()) + " poses, at least " +
                                    std::to_string(options.min_poses) + " needed");
  }
  result->rotation_range_deg = RotationRangeDeg(poses);
  result->orientation_difference_deg = MaxOrientationDifferenceFromFirstDeg(poses);
  result->weakest_spread_deg = WeakestRotationSpreadDeg(poses);
  std::ostringstream message;
  message.precision(3);
  if (result->orientation_difference_deg < options.min_orientation_difference_deg) {
    message << which << ": not enough variation: the largest rotation from the first pose is "
            << result->orientation_difference_deg << " deg, at least "
            << options.min_orientation_difference_deg << " deg needed: pivot the tool further";
    throw PivotCalibrationError(CalibrationOutcome::kNotEnoughVariation, message.str());
  }
  if (result->weakest_spread_deg < options.min_weakest_spread_deg) {
    message << which << ": not enough variation: the poses rotate about (nearly) one axis (spread "
            << result->weakest_spread_deg << " deg in the weakest direction, at least "
            << options.min_weakest_spread_deg
            << " needed): the tip is undetermined along that axis; pivot in two directions";
    throw PivotCalibrationError(CalibrationOutcome::kNotEnoughVariation, message.str());
  }
}

Solution Solve(const std::vector<Eigen::Isometry3d>& poses, PivotMethod method) {
  Solution solution;
  std::vector<Eigen::Vector3d> origins;
  for (const auto& pose : poses) origins.push_back(pose.translation());
  switch (method) {
    case PivotMethod::kAlgebraicOneStep:
    case PivotMethod::kRansac:
    case PivotMethod::kIterativeThreeSigma:  // the outlier-free poses, solved once more
      if (!SolveAlgebraicOneStep(poses, &solution)) {
        throw PivotCalibrationError(CalibrationOutcome::kFailed, "pivot system is rank deficient");
      }
      break;
    case PivotMethod::kAlgebraicTwoStep:
      solution.pivot_in_tracker = FitSphereCentreAlgebraic(origins);
      solution.tip_in_tool = ToolOffsetFromPivot(poses, solution.pivot_in_tracker);
      break;
    case PivotMethod::kSphereFit:
      solution.pivot_in_tracker = FitSphereCentreGeometric(origins);
      solution.tip_in_tool = ToolOffsetFromPivot(poses, solution.pivot_in_tracker);
      break;
  }
  if (!solution.tip_in_tool.allFinite() || !solution.pivot_in_tracker.allFinite()) {
    throw PivotCalibrationError(CalibrationOutcome::kFailed, "pivot solution is not finite");
  }
  return solution;
}

// RANSAC over minimal 3-pose aos systems; returns the inlier mask of the best consensus, refined
// twice by refitting on the inliers.
std::vector<bool> RansacInliers(const std::vector<Eigen::Isometry3d>& poses,
                                const PivotOptions& options) {
  const int n = static_cast<int>(poses.size());
  std::mt19937 random(options.ransac_seed);
  std::uniform_int_distribution<int> pick(0, n - 1);
  std::vector<bool> best(n, false);
  int best_count = 0;
  double best_rms = std::numeric_limits<double>::infinity();
  const double threshold = options.ransac_inlier_threshold_mm;
  for (int iteration = 0; iteration < options.ransac_iterations; ++iteration) {
    const int a = pick(random);
    int b = pick(random), c = pick(random);
    if (a == b || a == c || b == c) continue;
    Solution candidate;
    if (!SolveAlgebraicOneStep({poses[a], poses[b], poses[c]}, &candidate)) continue;
    std::vector<bool> inliers(n, false);
    int count = 0;
    double sum_squares = 0.0;
    for (int i = 0; i < n; ++i) {
      const double r = Residual(poses[i], candidate);
      if (r < threshold) {
        inliers[i] = true;
        ++count;
        sum_squares += r * r;
      }
    }
    const double rms = count > 0 ? std::sqrt(sum_squares / count) : 0.0;
    if (count > best_count || (count == best_count && rms < best_rms)) {
      best = inliers;
      best_count = count;
      best_rms = rms;
    }
  }
  for (int refinement = 0; refinement < 2 && best_count >= 3; ++refinement) {
    Solution refit;
    if (!SolveAlgebraicOneStep(Select(poses, best), &refit)) break;
    int count = 0;
    std::vector<bool> inliers(n, false);
    for (int i = 0; i < n; ++i) {
      if (Residual(poses[i], refit) < threshold) {
        inliers[i] = true;
        ++count;
      }
    }
    if (count < 3) break;
    best = inliers;
    best_count = count;
  }
  return best;
}

}  // namespace

const char* ToString(PivotMethod method) {
  switch (method) {
    case PivotMethod::kAlgebraicOneStep: return "aos";
    case PivotMethod::kAlgebraicTwoStep: return "two-step";
    case PivotMethod::kSphereFit: return "sphere";
    case PivotMethod::kRansac: return "ransac";
    case PivotMethod::kIterativeThreeSigma: return "3sigma";
  }
  return "?";
}

PivotMethod PivotMethodFromString(const std::string& name) {
  for (PivotMethod method : {PivotMethod::kAlgebraicOneStep, PivotMethod::kAlgebraicTwoStep,
                             PivotMethod::kSphereFit, PivotMethod::kRansac,
                             PivotMethod::kIterativeThreeSigma}) {
    if (name == ToString(method)) return method;
  }
  throw std::invalid_argument("unknown pivot method '" + name +
                              "' (expected aos, two-step, sphere, ransac or 3sigma)");
}

double RotationRangeDeg(const std::vector<Eigen::Isometry3d>& tracker_from_tool) {
  std::vector<Eigen::Quaterniond> rotations;
  for (const auto& pose : tracker_from_tool) rotations.emplace_back(pose.linear());
  // Largest pairwise angle 2 acos |q_i . q_j|: the smallest |dot| over all pairs.
  double smallest_dot = 1.0;
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    for (std::size_t j = i + 1; j < rotations.size(); ++j) {
      smallest_dot = std::min(smallest_dot, std::abs(rotations[i].dot(rotations[j])));
    }
  }
  return 2.0 * std::acos(std::clamp(smallest_dot, 0.0, 1.0)) * kRadToDeg;
}

double MaxOrientationDifferenceFromFirstDeg(
    const std::vector<Eigen::Isometry3d>& tracker_from_tool) {
  double largest = 0.0;
  for (const auto& pose : tracker_from_tool) {
    largest = std::max(largest, OrientationDifferenceDeg(tracker_from_tool.front(), pose));
  }
  return largest;
}

double WeakestRotationSpreadDeg(const std::vector<Eigen::Isometry3d>& tracker_from_tool) {
  if (tracker_from_tool.size() < 2) return 0.0;
  // The tip enters the aos system, once the pivot is eliminated, as (R_i - R_mean) p_tool: the
  // smallest eigenvalue of the normal matrix says how well the worst direction is determined.
  Eigen::Matrix3d mean = Eigen::Matrix3d::Zero();
  for (const auto& pose : tracker_from_tool) mean += pose.linear();
  mean /= static_cast<double>(tracker_from_tool.size());
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  for (const auto& pose : tracker_from_tool) {
    const Eigen::Matrix3d d = pose.linear() - mean;
    normal += d.transpose() * d;
  }
  normal /= static_cast<double>(tracker_from_tool.size());
  const double smallest = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(normal).eigenvalues()(0);
  // |(R - I) d| = 2 sin(theta / 2) for a unit d perpendicular to the axis of a rotation by theta.
  const double spread = std::sqrt(std::max(smallest, 0.0));
  return 2.0 * std::asin(std::min(1.0, spread / 2.0)) * kRadToDeg;
}

PivotResult CalibratePivot(const std::vector<Eigen::Isometry3d>& tracker_from_tool,
                           const PivotOptions& options) {
  CheckPoses(tracker_from_tool);
  PivotResult result;
  result.method = options.method;
  result.poses_given = static_cast<int>(tracker_from_tool.size());
  CheckQuality(tracker_from_tool, options, "input", &result);

  result.used.assign(tracker_from_tool.size(), true);
  Solution three_sigma;
  const bool robust = options.method == PivotMethod::kRansac ||
                      options.method == PivotMethod::kIterativeThreeSigma;
  if (options.method == PivotMethod::kRansac) {
    result.used = RansacInliers(tracker_from_tool, options);
  } else if (options.method == PivotMethod::kIterativeThreeSigma) {
    if (!SolveIterativeThreeSigma(tracker_from_tool, options.outlier_sigma, &three_sigma,
                                  &result.used)) {
      throw PivotCalibrationError(CalibrationOutcome::kNotEnoughPoints,
                                  "3-sigma outlier removal left 8 or fewer equations");
    }
  }
  if (robust) {
    const int inliers = static_cast<int>(std::count(result.used.begin(), result.used.end(), true));
    if (inliers < options.min_poses) {
      std::ostringstream message;
      if (options.method == PivotMethod::kRansac) {
        message << "RANSAC found " << inliers << " poses within "
                << options.ransac_inlier_threshold_mm << " mm of a common pivot";
      } else {
        message << "3-sigma outlier removal kept " << inliers << " poses";
      }
      message << ", at least " << options.min_poses << " needed";
      throw PivotCalibrationError(CalibrationOutcome::kNotEnoughPoints, message.str());
    }
  }
  const std::vector<Eigen::Isometry3d> used = Select(tracker_from_tool, result.used);
  if (robust) CheckQuality(used, options, "inliers", &result);
  // 3sigma: IGSIO keeps the equations, not the poses, of a partly dropped pose; solving on whole
  // inlier poses differs from that by the few single coordinates of otherwise good poses.
  const Solution solution = options.method == PivotMethod::kIterativeThreeSigma
                                ? three_sigma
                                : Solve(used, options.method);
  if (!solution.tip_in_tool.allFinite() || !solution.pivot_in_tracker.allFinite()) {
    throw PivotCalibrationError(CalibrationOutcome::kFailed, "pivot solution is not finite");
  }
  result.tip_in_tool = solution.tip_in_tool;
  result.pivot_in_tracker = solution.pivot_in_tracker;
  result.poses_used = static_cast<int>(used.size());
  double sum_squares = 0.0;
  double sum = 0.0;
  for (std::size_t i = 0; i < tracker_from_tool.size(); ++i) {
    const double r = Residual(tracker_from_tool[i], solution);
    result.residuals_mm.push_back(r);
    if (result.used[i]) {
      sum_squares += r * r;
      sum += r;
      result.max_mm = std::max(result.max_mm, r);
    }
  }
  const double count = static_cast<double>(used.size());
  result.rms_distance_mm = std::sqrt(sum_squares / count);
  result.rms_mm = result.rms_distance_mm;
  result.rms_coordinate_mm = std::sqrt(sum_squares / (3.0 * count));
  result.mean_distance_mm = sum / count;
  if (options.max_error_mm >= 0.0 && result.mean_distance_mm > options.max_error_mm) {
    std::ostringstream message;
    message.precision(3);
    message << "error too high: mean tip distance to the pivot " << result.mean_distance_mm
            << " mm, at most " << options.max_error_mm << " mm accepted";
    throw PivotCalibrationError(CalibrationOutcome::kHighError, message.str());
  }
  return result;
}

}  // namespace nir
