// Bundle adjustment of the right camera's pose from tools of known geometry (rig_refinement.h).
// Residual and loss as in COLMAP's src/colmap/estimators/cost_functions.h (reprojection error of a
// point in a camera with a fixed calibration, autodiff) and bundle_adjustment.cc (a robust loss per
// residual, the poses' Schur elimination); the method is Triggs et al. 1999, sec. 3 (robust cost) and
// sec. 6 (Schur complement). Ceres Solver's Covariance gives the marginal covariance of the update.
#include "Calibration/rig_refinement.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "Geometry/rigid_fit.h"
#include "Geometry/triangulation.h"

namespace nir {
namespace {

constexpr double kRefinementRadToDeg = 180.0 / M_PI;

// p_tracker = R(pose[0..2]) * model + pose[3..5].
template <typename T>
void RefinementToolToTracker(const T* pose, const Eigen::Vector3d& model, T* out) {
  const T point[3] = {T(model.x()), T(model.y()), T(model.z())};
  ceres::AngleAxisRotatePoint(pose, point, out);
  for (int i = 0; i < 3; ++i) out[i] += pose[3 + i];
}

// Where a detected centre's undistorted normalized coordinates move per unit relative change of the
// camera's focal length, to first order: the centre's distorted coordinates are K^-1 u, so a focal
// length (1 + e) f puts them at (1 - e) x_d, and undistorted, at x - e J(x)^-1 x_d (J the lens's
// Jacobian at x, x_d = D(x)). Second-order terms are of order e^2 x_d (below 1e-6 px for e ~ 1e-3).
Eigen::Vector2d FocalDirection(const CameraModel& camera, const Eigen::Vector2d& normalized) {
  return -camera.DistortJacobian(normalized).inverse() * camera.Distort(normalized);
}

// A marker of the tool model seen by the left camera (the tracker frame).
struct LeftMarkerResidual {
  Eigen::Vector3d model;
  Eigen::Vector2d observed;  // undistorted normalized
  double scale_x, scale_y;   // focal length over the centre's sigma: residuals in sigmas

  template <typename T>
  bool operator()(const T* pose, T* residual) const {
    T p[3];
    RefinementToolToTracker(pose, model, p);
    residual[0] = (p[0] / p[2] - T(observed.x())) * T(scale_x);
    residual[1] = (p[1] / p[2] - T(observed.y())) * T(scale_y);
    return true;
  }
};

// The same marker seen by the right camera, through the old rig and the update:
// p_right = exp(update[0..2]) * (old_right_from_left * p_tracker) + update[3..5]; `focal` is the
// right camera's relative focal length change (held at 0 unless it is refined), which moves the
// observed centre along `focal_direction`.
struct RightMarkerResidual {
  Eigen::Vector3d model;
  Eigen::Vector2d observed;
  double scale_x, scale_y;
  Eigen::Vector2d focal_direction;  // FocalDirection at `observed`
  Eigen::Matrix3d old_rotation;
  Eigen::Vector3d old_translation;

  template <typename T>
  bool operator()(const T* pose, const T* update, const T* focal, T* residual) const {
    T p[3], old_right[3], right[3];
    RefinementToolToTracker(pose, model, p);
    for (int i = 0; i < 3; ++i)
      old_right[i] = T(old_rotation(i, 0)) * p[0] + T(old_rotation(i, 1)) * p[1] + T(old_rotation(i, 2)) * p[2] +
                     T(old_translation(i));
    ceres::AngleAxisRotatePoint(update, old_right, right);
    for (int i = 0; i < 3; ++i) right[i] += update[3 + i];
    residual[0] = (right[0] / right[2] - (T(observed.x()) + focal[0] * T(focal_direction.x()))) * T(scale_x);
    residual[1] = (right[1] / right[2] - (T(observed.y()) + focal[0] * T(focal_direction.y()))) * T(scale_y);
    return true;
  }
};

using PoseBlock = std::array<double, 6>;

PoseBlock ToPoseBlock(const Eigen::Isometry3d& tracker_from_tool) {
  const Eigen::AngleAxisd aa(tracker_from_tool.linear());
  const Eigen::Vector3d r = aa.angle() * aa.axis();
  const Eigen::Vector3d t = tracker_from_tool.translation();
  return {r.x(), r.y(), r.z(), t.x(), t.y(), t.z()};
}

Eigen::Isometry3d ExpUpdate(const Vector6d& update) {
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
  const double angle = update.head<3>().norm();
  if (angle > 0) delta.linear() = Eigen::AngleAxisd(angle, update.head<3>() / angle).toRotationMatrix();
  delta.translation() = update.tail<3>();
  return delta;
}

// The sightings of some frames of the window with their pose blocks, the update block, and the right
// camera's relative focal length change.
struct WindowBundle {
  std::vector<const ToolSighting*> sightings;
  std::vector<PoseBlock> poses;
  Vector6d update = Vector6d::Zero();
  double right_focal = 0.0;
};

// What SolveBundle leaves free besides the poses.
enum class FreeBlocks { kPosesOnly, kUpdate, kUpdateAndFocal };

WindowBundle MakeBundle(const std::vector<RefinementFrame>& window, const std::vector<int>& frames) {
  WindowBundle bundle;
  for (int f : frames)
    for (const ToolSighting& s : window[f].sightings) {
      bundle.sightings.push_back(&s);
      bundle.poses.push_back(ToPoseBlock(s.tracker_from_tool));
    }
  return bundle;
}

struct SolveOutcome {
  bool converged = false;
  int iterations = 0;
  double cost = 0.0;
  int residuals = 0, parameters = 0;
};

// Solves the bundle: the poses always, the update and the focal length as `free` says. With
// `covariance`, also the marginal covariance of the free blocks other than the poses (6x6, or 7x7:
// update, right focal length; false when it cannot be computed: they are not determined).
SolveOutcome SolveBundle(const StereoRig& rig, const std::vector<ToolDefinition>& tools, FreeBlocks free,
                         const RigRefinementOptions& options, WindowBundle* bundle, Eigen::MatrixXd* covariance,
                         bool* covariance_ok) {
  ceres::Problem problem;
  SolveOutcome outcome;
  for (std::size_t i = 0; i < bundle->sightings.size(); ++i) {
    const ToolSighting& s = *bundle->sightings[i];
    double* pose = bundle->poses[i].data();
    for (std::size_t k = 0; k < s.markers.size(); ++k) {
      const Eigen::Vector3d& model = tools[s.tool].markers[s.markers[k]];
      auto* left = new ceres::AutoDiffCostFunction<LeftMarkerResidual, 2, 6>(new LeftMarkerResidual{
          model, s.left[k], rig.left.fx() / s.left_sigma_px[k], rig.left.fy() / s.left_sigma_px[k]});
      problem.AddResidualBlock(left, new ceres::HuberLoss(options.huber_sigma), pose);
      auto* right = new ceres::AutoDiffCostFunction<RightMarkerResidual, 2, 6, 6, 1>(new RightMarkerResidual{
          model, s.right[k], rig.right.fx() / s.right_sigma_px[k], rig.right.fy() / s.right_sigma_px[k],
          FocalDirection(rig.right, s.right[k]), rig.right_from_left.linear(), rig.right_from_left.translation()});
      problem.AddResidualBlock(right, new ceres::HuberLoss(options.huber_sigma), pose, bundle->update.data(),
                               &bundle->right_focal);
      outcome.residuals += 4;
    }
  }
  if (outcome.residuals == 0) return outcome;
  if (free == FreeBlocks::kPosesOnly) problem.SetParameterBlockConstant(bundle->update.data());
  if (free != FreeBlocks::kUpdateAndFocal) problem.SetParameterBlockConstant(&bundle->right_focal);
  const int free_count = free == FreeBlocks::kPosesOnly ? 0 : free == FreeBlocks::kUpdate ? 6 : 7;
  outcome.parameters = 6 * static_cast<int>(bundle->sightings.size()) + free_count;
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_SCHUR;  // the poses eliminated, a 6x6 (7x7) reduced system
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = 1e-10;
  solver.parameter_tolerance = 1e-10;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  outcome.converged = summary.termination_type == ceres::CONVERGENCE;
  outcome.iterations = static_cast<int>(summary.iterations.size());
  outcome.cost = summary.final_cost;
  if (covariance && covariance_ok && free_count > 0) {
    ceres::Covariance::Options covariance_options;
    covariance_options.num_threads = 1;
    ceres::Covariance estimator(covariance_options);
    std::vector<const double*> blocks = {bundle->update.data()};
    if (free_count == 7) blocks.push_back(&bundle->right_focal);
    covariance->resize(free_count, free_count);
    // Row-major, as Ceres writes it (symmetric, so Eigen's column-major reading is the same matrix).
    *covariance_ok = estimator.Compute(blocks, &problem) &&
                     estimator.GetCovarianceMatrix(blocks, covariance->data());
  }
  return outcome;
}

// RMS (px) of the bundle's reprojection residuals, both views, with the update as it stands.
double BundleRmsPx(const StereoRig& rig, const std::vector<ToolDefinition>& tools, const WindowBundle& bundle) {
  double sum = 0.0;
  int count = 0;
  for (std::size_t i = 0; i < bundle.sightings.size(); ++i) {
    const ToolSighting& s = *bundle.sightings[i];
    for (std::size_t k = 0; k < s.markers.size(); ++k) {
      const Eigen::Vector3d& model = tools[s.tool].markers[s.markers[k]];
      double r[2];
      LeftMarkerResidual{model, s.left[k], rig.left.fx(), rig.left.fy()}(bundle.poses[i].data(), r);
      sum += r[0] * r[0] + r[1] * r[1];
      RightMarkerResidual{model, s.right[k], rig.right.fx(), rig.right.fy(), FocalDirection(rig.right, s.right[k]),
                          rig.right_from_left.linear(), rig.right_from_left.translation()}(
          bundle.poses[i].data(), bundle.update.data(), &bundle.right_focal, r);
      sum += r[0] * r[0] + r[1] * r[1];
      count += 4;
    }
  }
  return count ? std::sqrt(sum / count) : 0.0;
}

Eigen::Vector3d ModelCentroid(const ToolDefinition& tool) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& m : tool.markers) c += m;
  return c / static_cast<double>(tool.markers.size());
}

// Every sighting's tool centroid at its first pose, tracker frame.
std::vector<Eigen::Vector3d> SightingPositions(const std::vector<ToolDefinition>& tools, const std::vector<RefinementFrame>& window) {
  std::vector<Eigen::Vector3d> positions;
  for (const RefinementFrame& frame : window)
    for (const ToolSighting& s : frame.sightings) positions.push_back(s.tracker_from_tool * ModelCentroid(tools[s.tool]));
  return positions;
}

// Standard deviation (mm) of the positions along their second principal axis.
double PositionSpreadMm(const std::vector<Eigen::Vector3d>& positions) {
  if (positions.size() < 3) return 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : positions) mean += p;
  mean /= static_cast<double>(positions.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : positions) scatter += (p - mean) * (p - mean).transpose();
  scatter /= static_cast<double>(positions.size());
  const Eigen::Vector3d eigenvalues = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvalues();
  return std::sqrt(std::max(0.0, eigenvalues(1)));  // ascending: (1) is the middle one
}

// The window's tool positions (at most about 50 of them), in the tracker frame.
std::vector<Eigen::Vector3d> WindowPoints(const std::vector<ToolDefinition>& tools, const WindowBundle& bundle) {
  std::vector<Eigen::Vector3d> points;
  const std::size_t step = std::max<std::size_t>(1, bundle.sightings.size() / 50);
  for (std::size_t i = 0; i < bundle.sightings.size(); i += step) {
    const PoseBlock& b = bundle.poses[i];
    const Eigen::Vector3d r(b[0], b[1], b[2]);
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    if (r.norm() > 0) pose.linear() = Eigen::AngleAxisd(r.norm(), r / r.norm()).toRotationMatrix();
    pose.translation() = Eigen::Vector3d(b[3], b[4], b[5]);
    points.push_back(pose * ModelCentroid(tools[bundle.sightings[i]->tool]));
  }
  return points;
}

// RMS over `points` of the 1-sigma error the update's covariance (6x6, or 7x7 with the right focal
// length) adds to a point triangulated from fixed images: J C J^T with J by central differences of the
// triangulation (a focal length change moves the right centre along FocalDirection).
double PredictedPointSigmaMm(const StereoRig& rig, const WindowBundle& bundle, const std::vector<Eigen::Vector3d>& points,
                             const Eigen::MatrixXd& covariance) {
  const Eigen::Isometry3d right_from_left = ExpUpdate(bundle.update) * rig.right_from_left;
  double sum = 0.0;
  for (const Eigen::Vector3d& point : points) {
    const Eigen::Vector3d right = right_from_left * point;
    const Eigen::Vector2d left_n = point.head<2>() / point.z(), right_n = right.head<2>() / right.z();
    const Eigen::Vector2d right_focal = FocalDirection(rig.right, right_n);
    const int n = static_cast<int>(covariance.rows());
    Eigen::Matrix<double, 3, Eigen::Dynamic> jacobian(3, n);
    for (int k = 0; k < n; ++k) {
      Vector6d delta = Vector6d::Zero();
      double focal_delta = 0.0;
      const double h = k < 3 ? 1e-6 : k < 6 ? 1e-4 : 1e-6;
      (k < 6 ? delta(k) : focal_delta) = h;
      const auto at = [&](double sign) {
        return Triangulate(left_n, right_n + sign * focal_delta * right_focal, ExpUpdate(sign * delta) * right_from_left,
                           TriangulationMethod::kMidpoint)
            .point_left;
      };
      jacobian.col(k) = (at(1.0) - at(-1.0)) / (2.0 * h);
    }
    sum += (jacobian * covariance * jacobian.transpose()).trace();
  }
  return points.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(points.size()));
}

// Standard deviation (mm) of the positions' depths (along the left camera's optical axis).
double DepthSpreadMm(const std::vector<Eigen::Vector3d>& positions) {
  if (positions.size() < 2) return 0.0;
  double sum = 0.0, sum_sq = 0.0;
  for (const Eigen::Vector3d& p : positions) {
    sum += p.z();
    sum_sq += p.z() * p.z();
  }
  const double n = static_cast<double>(positions.size()), mean = sum / n;
  return std::sqrt(std::max(0.0, sum_sq / n - mean * mean));
}

void ValidateWindow(const std::vector<ToolDefinition>& tools, const std::vector<RefinementFrame>& window) {
  for (const RefinementFrame& frame : window)
    for (const ToolSighting& s : frame.sightings) {
      if (s.tool < 0 || s.tool >= static_cast<int>(tools.size()))
        throw std::invalid_argument(fmt::format("frame {}: sighting of tool {} of {}", frame.name, s.tool, tools.size()));
      const std::size_t n = s.markers.size();
      if (n < 3) throw std::invalid_argument(fmt::format("frame {}: sighting of {} with {} markers (at least 3)", frame.name, tools[s.tool].name, n));
      if (s.left.size() != n || s.right.size() != n || s.left_sigma_px.size() != n || s.right_sigma_px.size() != n)
        throw std::invalid_argument(fmt::format("frame {}: sighting of {} has mismatched sizes", frame.name, tools[s.tool].name));
      for (std::size_t k = 0; k < n; ++k) {
        if (s.markers[k] < 0 || s.markers[k] >= static_cast<int>(tools[s.tool].markers.size()))
          throw std::invalid_argument(fmt::format("frame {}: {} has no marker {}", frame.name, tools[s.tool].name, s.markers[k]));
        if (!s.left[k].allFinite() || !s.right[k].allFinite() || !(s.left_sigma_px[k] > 0) || !(s.right_sigma_px[k] > 0) ||
            !std::isfinite(s.left_sigma_px[k]) || !std::isfinite(s.right_sigma_px[k]))
          throw std::invalid_argument(fmt::format("frame {}: {} marker {}: centre or sigma not finite and positive",
                                                  frame.name, tools[s.tool].name, s.markers[k]));
      }
    }
}

double LargestSigma(const Eigen::Matrix3d& block) {
  return std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(block).eigenvalues().maxCoeff()));
}

// The checks before any fit: enough data, spread over an area. Empty: go on.
std::string RefuseBeforeFit(const RigRefinementResult& r, const RigRefinementOptions& options) {
  if (r.frames < options.min_frames)
    return fmt::format("too few frames with tools in both views: {} (at least {})", r.frames, options.min_frames);
  if (r.markers < options.min_markers)
    return fmt::format("too few markers seen in both views: {} (at least {})", r.markers, options.min_markers);
  if (r.spread_mm < options.min_spread_mm)
    return fmt::format("too little spread of the tool positions: {:.1f} mm across their second axis (at least {:.0f} mm)",
                       r.spread_mm, options.min_spread_mm);
  if (r.held_out_frames < 1) return "no frame left to hold out";
  return {};
}

// Solves `bundle` (its poses already fitted to the old rig) with `free` blocks and fills r's fit
// figures (the update's 6x6 covariance, scaled by the variance factor; the 7x7 with the focal length
// in `full_covariance`). Returns why the fit is refused, or empty.
std::string FitUpdate(const StereoRig& rig, const std::vector<ToolDefinition>& tools, FreeBlocks free,
                      const RigRefinementOptions& options, WindowBundle* bundle, RigRefinementResult* r,
                      Eigen::MatrixXd* full_covariance = nullptr) {
  bool covariance_ok = false;
  Eigen::MatrixXd covariance;
  const SolveOutcome outcome = SolveBundle(rig, tools, free, options, bundle, &covariance, &covariance_ok);
  r->iterations = outcome.iterations;
  r->fit_rms_after_px = BundleRmsPx(rig, tools, *bundle);
  r->solved = true;
  if (!outcome.converged) return fmt::format("the bundle adjustment did not converge in {} iterations", outcome.iterations);
  if (!covariance_ok) return "the update is not determined by the window (its covariance is singular)";
  const int dof = outcome.residuals - outcome.parameters;
  r->variance_factor = dof > 0 ? 2.0 * outcome.cost / dof : 1.0;
  covariance *= std::max(1.0, r->variance_factor);
  r->covariance = covariance.topLeftCorner<6, 6>();
  if (full_covariance) *full_covariance = covariance;
  r->point_sigma_mm = PredictedPointSigmaMm(rig, *bundle, WindowPoints(tools, *bundle), covariance);
  if (!(r->point_sigma_mm <= options.max_point_sigma_mm))
    return fmt::format("the update is weakly constrained: it leaves {:.3f} mm of uncertainty on a triangulated "
                       "point (at most {:.3f} mm)", r->point_sigma_mm, options.max_point_sigma_mm);
  return {};
}

// The fit with the right focal length free, kept in `fit` and r (focal.refined) only when it is
// determined; otherwise `fit` is left as it was and r->focal.note says why.
void TryFocalFit(const StereoRig& rig, const std::vector<ToolDefinition>& tools, const RigRefinementOptions& options,
                 WindowBundle* fit, RigRefinementResult* r) {
  WindowBundle trial = *fit;
  RigRefinementResult trial_result = *r;
  Eigen::MatrixXd covariance;
  std::string refusal = FitUpdate(rig, tools, FreeBlocks::kUpdateAndFocal, options, &trial, &trial_result, &covariance);
  RigRefinementResult::RightFocalFit focal;
  focal.solved = covariance.rows() == 7;
  focal.change = trial.right_focal;
  focal.point_sigma_mm = trial_result.point_sigma_mm;
  if (focal.solved) {
    // A focal length change trades for a move of the camera: tools at one place leave it undetermined
    // (thousands of ppm) while the point uncertainty at that place stays small, so, as for the pose,
    // the spread rules guard it, here in depth as well as across. Its variance inflation factor,
    // (C)_77 (C^-1)_77 (its variance with the pose free over that with the pose known; Kutner,
    // Nachtsheim & Neter, "Applied Linear Regression Models", 4th ed., sec. 10.5), says how much.
    focal.sigma = std::sqrt(std::max(0.0, covariance(6, 6)));
    focal.variance_inflation = covariance(6, 6) * covariance.inverse()(6, 6);
    if (refusal.empty() && !(r->depth_spread_mm >= options.min_spread_mm))
      refusal = fmt::format("too little spread of the tool depths: {:.1f} mm (at least {:.0f} mm); show the tools nearer and farther",
                            r->depth_spread_mm, options.min_spread_mm);
  }
  focal.refined = refusal.empty();
  if (focal.refined) {
    *fit = std::move(trial);
    *r = std::move(trial_result);
    r->update = fit->update;
    r->proposed_right_from_left = ExpUpdate(fit->update) * rig.right_from_left;
  } else {
    focal.note = "focal length kept: " + refusal;
  }
  r->focal = std::move(focal);
}

}  // namespace

StereoRig WithRightFocalChange(const StereoRig& rig, double change) {
  StereoRig out = rig;
  Eigen::Matrix3d k = rig.right.camera_matrix();
  k.block<2, 2>(0, 0) *= 1.0 + change;
  out.right = CameraModel(k, rig.right.distortion(), rig.right.width(), rig.right.height());
  return out;
}

RefinementFrame CollectSightings(const std::vector<ToolDefinition>& tools, const FrameMatches& matches,
                                 const ViewDetections& left, const ViewDetections& right, double default_sigma_px,
                                 int min_markers) {
  RefinementFrame frame;
  const auto sigma = [&](const MarkerObservation& o) { return o.sigma_px > 0 ? o.sigma_px : default_sigma_px; };
  for (const ToolMatch& match : matches.tools) {
    if (match.tool < 0 || match.tool >= static_cast<int>(tools.size())) continue;
    ToolSighting s;
    s.tool = match.tool;
    std::vector<Eigen::Vector3d> model, measured;
    for (std::size_t m = 0; m < match.markers.size() && m < tools[match.tool].markers.size(); ++m) {
      const MarkerMatch& mm = match.markers[m];
      if (mm.left < 0 || mm.right < 0 || !mm.point || mm.left >= static_cast<int>(left.markers.size()) ||
          mm.right >= static_cast<int>(right.markers.size()))
        continue;
      s.markers.push_back(static_cast<int>(m));
      s.left.push_back(left.markers[mm.left].normalized);
      s.right.push_back(right.markers[mm.right].normalized);
      s.left_sigma_px.push_back(sigma(left.markers[mm.left]));
      s.right_sigma_px.push_back(sigma(right.markers[mm.right]));
      model.push_back(tools[match.tool].markers[m]);
      measured.push_back(*mm.point);
    }
    if (static_cast<int>(s.markers.size()) < std::max(3, min_markers)) continue;
    const auto fit = TryFitRigid(model, measured);
    if (!fit) continue;
    s.tracker_from_tool = fit->target_from_source;
    frame.sightings.push_back(std::move(s));
  }
  return frame;
}

Vector6d RightCameraUpdate(const Eigen::Isometry3d& old_right_from_left, const Eigen::Isometry3d& new_right_from_left) {
  const Eigen::Isometry3d delta = new_right_from_left * old_right_from_left.inverse();
  const Eigen::AngleAxisd aa(delta.linear());
  Vector6d update;
  update << aa.angle() * aa.axis(), delta.translation();
  return update;
}

RigRefinementResult RefineRig(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                              const std::vector<RefinementFrame>& window, const RigRefinementOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  ValidateWindow(tools, window);
  RigRefinementResult r;
  r.rig = rig;
  r.proposed_right_from_left = rig.right_from_left;
  std::vector<int> fit_frames, held_out_frames;
  for (std::size_t f = 0; f < window.size(); ++f) {
    if (window[f].sightings.empty()) continue;
    ++r.frames;
    for (const ToolSighting& s : window[f].sightings) r.markers += static_cast<int>(s.markers.size());
    const bool held_out = options.held_out_every > 0 && r.frames % options.held_out_every == 0;
    (held_out ? held_out_frames : fit_frames).push_back(static_cast<int>(f));
  }
  r.fit_frames = static_cast<int>(fit_frames.size());
  r.held_out_frames = static_cast<int>(held_out_frames.size());
  const std::vector<Eigen::Vector3d> positions = SightingPositions(tools, window);
  r.spread_mm = PositionSpreadMm(positions);
  r.depth_spread_mm = DepthSpreadMm(positions);
  const auto finish = [&](const std::string& refusal) {
    r.accepted = refusal.empty();
    if (r.accepted && r.focal.refined) r.rig = WithRightFocalChange(rig, r.focal.change);
    if (r.accepted) r.rig.right_from_left = r.proposed_right_from_left;
    r.reason = refusal;
    if (r.accepted) r.reason = r.Summary();
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  };
  if (const std::string refusal = RefuseBeforeFit(r, options); !refusal.empty()) return finish(refusal);

  // The fit frames: poses alone with the old rig (the residuals before), then with the update free
  // (and the focal lengths, when asked and determined).
  WindowBundle fit = MakeBundle(window, fit_frames);
  SolveBundle(rig, tools, FreeBlocks::kPosesOnly, options, &fit, nullptr, nullptr);
  r.fit_rms_before_px = BundleRmsPx(rig, tools, fit);
  if (options.refine_focal) TryFocalFit(rig, tools, options, &fit, &r);
  if (!r.focal.refined) {
    const std::string refusal = FitUpdate(rig, tools, FreeBlocks::kUpdate, options, &fit, &r);
    r.update = fit.update;
    r.proposed_right_from_left = ExpUpdate(fit.update) * rig.right_from_left;
    if (!refusal.empty()) return finish(refusal);
  }

  // The held-out frames: their poses alone, with the old rig and with the new one.
  WindowBundle held_out = MakeBundle(window, held_out_frames);
  SolveBundle(rig, tools, FreeBlocks::kPosesOnly, options, &held_out, nullptr, nullptr);
  r.held_out_rms_before_px = BundleRmsPx(rig, tools, held_out);
  held_out.update = fit.update;
  held_out.right_focal = fit.right_focal;
  SolveBundle(rig, tools, FreeBlocks::kPosesOnly, options, &held_out, nullptr, nullptr);
  r.held_out_rms_after_px = BundleRmsPx(rig, tools, held_out);
  if (!(r.held_out_rms_after_px < r.held_out_rms_before_px))
    return finish(fmt::format("the held-out frames' residuals do not fall ({:.4f} px with the old rig, {:.4f} px with the "
                              "new): the rig already matches the tools", r.held_out_rms_before_px, r.held_out_rms_after_px));
  return finish("");
}

std::string RigRefinementResult::Summary() const {
  const Vector6d& u = update;
  const std::string change =
      solved ? fmt::format("turned {:.4f} deg, moved {:.3f} mm (1 sigma {:.4f} deg, {:.3f} mm)", u.head<3>().norm() * kRefinementRadToDeg,
                           u.tail<3>().norm(), LargestSigma(covariance.topLeftCorner<3, 3>()) * kRefinementRadToDeg,
                           LargestSigma(covariance.bottomRightCorner<3, 3>()))
             : std::string("no fit");
  if (!accepted) return fmt::format("not refined: {}", reason);
  std::string focal_text;
  if (focal.refined)
    focal_text = fmt::format("; its focal length changed {:+.0f} ppm (1 sigma {:.0f} ppm)", focal.change * 1e6, focal.sigma * 1e6);
  else if (!focal.note.empty())
    focal_text = "; " + focal.note;
  return fmt::format("refined: the right camera {}{}; held-out residuals {:.3f} -> {:.3f} px over {} frames ({} fitted)", change,
                     focal_text, held_out_rms_before_px, held_out_rms_after_px, held_out_frames, fit_frames);
}

}  // namespace nir
