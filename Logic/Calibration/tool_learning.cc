// Tool learning (tool_learning.h): correspondence by inter-marker distances, then generalized
// Procrustes analysis (Gower 1975) with per-frame rigid fits (Arun, Huang & Blostein 1987).
#include "Calibration/tool_learning.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

#include "Calibration/axis_pivot_calibration.h"
#include "Calibration/pivot_calibration.h"
#include "Geometry/axis_pose.h"
#include "Geometry/rigid_fit.h"

namespace nir {
namespace {

constexpr double kMaxFacingSpreadDeg = 75.0;

struct LearningViews {
  int marker_count = 0;
  int non_rigid = 0;
  int with_count = 0;
  double worst_misfit_mm = 0.0;
  std::vector<std::vector<Eigen::Vector3d>> markers;  // per view, in the reference's order
  std::vector<Eigen::Vector3d> cameras;
};

struct ProcrustesFit {
  std::vector<Eigen::Vector3d> model;               // centred
  std::vector<Eigen::Isometry3d> tracker_from_model;  // per view
  std::vector<double> uncertainty_mm;
  double rms_mm = 0.0;
};

// Generalized Procrustes analysis: alternate per-view rigid fits and the mean carried into the model.
ProcrustesFit FitProcrustes(const std::vector<std::vector<Eigen::Vector3d>>& views) {
  ProcrustesFit fit;
  const std::size_t n = views.front().size();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : views.front()) centre += p;
  centre /= static_cast<double>(n);
  for (const auto& p : views.front()) fit.model.push_back(p - centre);
  fit.tracker_from_model.assign(views.size(), Eigen::Isometry3d::Identity());
  for (int iteration = 0; iteration < 100; ++iteration) {
    std::vector<Eigen::Vector3d> mean(n, Eigen::Vector3d::Zero());
    for (std::size_t v = 0; v < views.size(); ++v) {
      fit.tracker_from_model[v] = FitRigid(fit.model, views[v]).target_from_source;
      const Eigen::Isometry3d model_from_tracker = fit.tracker_from_model[v].inverse();
      for (std::size_t j = 0; j < n; ++j) mean[j] += model_from_tracker * views[v][j];
    }
    Eigen::Vector3d mean_centre = Eigen::Vector3d::Zero();
    for (auto& m : mean) m /= static_cast<double>(views.size()), mean_centre += m;
    mean_centre /= static_cast<double>(n);
    double change = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      const Eigen::Vector3d next = mean[j] - mean_centre;
      change = std::max(change, (next - fit.model[j]).norm());
      fit.model[j] = next;
    }
    if (change < 1e-7) break;
  }
  fit.uncertainty_mm.assign(n, 0.0);
  double sum_sq = 0.0;
  for (std::size_t v = 0; v < views.size(); ++v) {
    fit.tracker_from_model[v] = FitRigid(fit.model, views[v]).target_from_source;
    const Eigen::Isometry3d model_from_tracker = fit.tracker_from_model[v].inverse();
    for (std::size_t j = 0; j < n; ++j) {
      const double r_sq = (model_from_tracker * views[v][j] - fit.model[j]).squaredNorm();
      fit.uncertainty_mm[j] += r_sq;
      sum_sq += r_sq;
    }
  }
  const double f = static_cast<double>(views.size());
  for (double& u : fit.uncertainty_mm) u = f > 1 ? std::sqrt(u / (f * (f - 1.0))) : 0.0;  // standard error of the mean
  fit.rms_mm = std::sqrt(sum_sq / (f * n));
  return fit;
}

// Collinear markers (a 5-DOF tool): the same alternation with each view's axis fit (TryFitAxisPose)
// in place of the rigid fit; the model is the markers' positions along the axis, centred, and a
// marker's uncertainty the standard error of its mean position along the axis.
ProcrustesFit FitAxisProcrustes(const std::vector<std::vector<Eigen::Vector3d>>& views) {
  ProcrustesFit fit;
  const std::size_t n = views.front().size();
  const std::vector<Eigen::Vector3d>& first = views.front();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : first) centre += p / static_cast<double>(n);
  const auto farthest = std::max_element(first.begin(), first.end(), [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return (a - centre).squaredNorm() < (b - centre).squaredNorm();
  });
  const Eigen::Vector3d direction = (*farthest - centre).normalized();
  for (const auto& p : first) fit.model.push_back(Eigen::Vector3d(0.0, 0.0, (p - centre).dot(direction)));
  fit.tracker_from_model.assign(views.size(), Eigen::Isometry3d::Identity());
  const auto fit_view = [&](std::size_t v) {
    const std::optional<RigidFitResult> pose = TryFitAxisPose(fit.model, views[v]);
    if (!pose) throw ToolLearningError("the markers along the line coincide: no axis can be fitted");
    return pose->target_from_source;
  };
  for (int iteration = 0; iteration < 100; ++iteration) {
    std::vector<double> mean(n, 0.0);
    for (std::size_t v = 0; v < views.size(); ++v) {
      fit.tracker_from_model[v] = fit_view(v);
      const Eigen::Isometry3d model_from_tracker = fit.tracker_from_model[v].inverse();
      for (std::size_t j = 0; j < n; ++j) mean[j] += (model_from_tracker * views[v][j]).z() / static_cast<double>(views.size());
    }
    double mean_centre = 0.0;
    for (double m : mean) mean_centre += m / static_cast<double>(n);
    double change = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      change = std::max(change, std::abs(mean[j] - mean_centre - fit.model[j].z()));
      fit.model[j].z() = mean[j] - mean_centre;
    }
    if (change < 1e-7) break;
  }
  fit.uncertainty_mm.assign(n, 0.0);
  double sum_sq = 0.0;
  for (std::size_t v = 0; v < views.size(); ++v) {
    fit.tracker_from_model[v] = fit_view(v);
    const Eigen::Isometry3d model_from_tracker = fit.tracker_from_model[v].inverse();
    for (std::size_t j = 0; j < n; ++j) {
      const Eigen::Vector3d r = model_from_tracker * views[v][j] - fit.model[j];
      fit.uncertainty_mm[j] += r.z() * r.z();
      sum_sq += r.squaredNorm();
    }
  }
  const double f = static_cast<double>(views.size());
  for (double& u : fit.uncertainty_mm) u = f > 1 ? std::sqrt(u / (f * (f - 1.0))) : 0.0;
  fit.rms_mm = std::sqrt(sum_sq / (f * n));
  return fit;
}

bool IsCollinear(const std::vector<Eigen::Vector3d>& markers) { return OffLineDistance(markers) <= kCollinearToleranceMm; }

// How far the views turn: the largest rotation from the first, or for a line its axis's turn.
double RotationSpreadDeg(const ProcrustesFit& fit, bool collinear) {
  return collinear ? AxisSpreadDeg(fit.tracker_from_model) : MaxOrientationDifferenceFromFirstDeg(fit.tracker_from_model);
}

ProcrustesFit FitViews(const std::vector<std::vector<Eigen::Vector3d>>& views, bool collinear) {
  return collinear ? FitAxisProcrustes(views) : FitProcrustes(views);
}

// The learned frame (tool_learning.h) as model_from_tool.
Eigen::Isometry3d LearnedFrame(const std::vector<Eigen::Vector3d>& model, const Eigen::Vector3d& toward_cameras) {
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& m : model) scatter += m * m.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);
  Eigen::Vector3d z = eigen.eigenvectors().col(0), x = eigen.eigenvectors().col(2);
  if (z.dot(toward_cameras) < 0.0) z = -z;
  const auto farthest = std::max_element(model.begin(), model.end(), [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::abs(a.dot(x)) < std::abs(b.dot(x));
  });
  if (farthest->dot(x) < 0.0) x = -x;
  Eigen::Isometry3d model_from_tool = Eigen::Isometry3d::Identity();
  model_from_tool.linear().col(0) = x;
  model_from_tool.linear().col(1) = z.cross(x);
  model_from_tool.linear().col(2) = z;
  return model_from_tool;
}

}  // namespace

std::vector<int> MatchByDistances(const std::vector<Eigen::Vector3d>& reference,
                                  const std::vector<Eigen::Vector3d>& points, double tolerance_mm,
                                  double* misfit_mm) {
  const int n = static_cast<int>(reference.size());
  *misfit_mm = std::numeric_limits<double>::infinity();
  if (static_cast<int>(points.size()) != n || n > 9) return {};
  std::vector<int> best, current(n, -1);
  std::vector<bool> used(n, false);
  double bound = tolerance_mm;
  std::function<void(int, double)> extend = [&](int k, double worst) {
    if (k == n) {
      if (worst <= bound) bound = worst, best = current, *misfit_mm = worst;
      return;
    }
    for (int p = 0; p < n; ++p) {
      if (used[p]) continue;
      double w = worst;
      for (int i = 0; i < k && w <= bound; ++i)
        w = std::max(w, std::abs((reference[k] - reference[i]).norm() - (points[p] - points[current[i]]).norm()));
      if (w > bound) continue;
      used[p] = true, current[k] = p;
      extend(k + 1, w);
      used[p] = false;
    }
  };
  extend(0, 0.0);
  return best;
}

PivotResult PivotTip(ToolDefinition* tool, const std::vector<Eigen::Isometry3d>& tracker_from_tool,
                     const PivotOptions& options) {
  PivotOptions one_step = options;
  one_step.method = PivotMethod::kAlgebraicOneStep;
  const PivotResult result = tool->dof == 5 ? CalibrateAxisPivot(tracker_from_tool, one_step)
                                            : CalibratePivot(tracker_from_tool, one_step);
  tool->tip = result.tip_in_tool;
  return result;
}

ToolLearner::ToolLearner(ToolLearningOptions options) : options_(options) {}

void ToolLearner::Add(const std::vector<Eigen::Vector3d>& markers, const std::vector<Eigen::Vector3d>& camera_centres) {
  Frame frame;
  for (const auto& m : markers)
    if (m.allFinite()) frame.markers.push_back(m);
  for (const auto& c : camera_centres) frame.cameras += c / static_cast<double>(camera_centres.size());
  frames_.push_back(std::move(frame));
}

namespace {

LearningViews CollectViews(const std::vector<std::vector<Eigen::Vector3d>>& frames, const std::vector<Eigen::Vector3d>& cameras,
                           double tolerance_mm) {
  LearningViews views;
  std::map<int, int> counts;
  for (const auto& f : frames)
    if (f.size() >= 3 && f.size() <= 9) ++counts[static_cast<int>(f.size())];
  for (const auto& [count, times] : counts)
    if (times > (views.marker_count ? counts[views.marker_count] : 0)) views.marker_count = count;
  const std::vector<Eigen::Vector3d>* reference = nullptr;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (static_cast<int>(frames[i].size()) != views.marker_count) continue;
    ++views.with_count;
    if (!reference) reference = &frames[i];
    double misfit = 0.0;
    const std::vector<int> perm = MatchByDistances(*reference, frames[i], tolerance_mm, &misfit);
    if (perm.empty()) {
      ++views.non_rigid;
      double loose = 0.0;
      MatchByDistances(*reference, frames[i], 1e9, &loose);
      views.worst_misfit_mm = std::max(views.worst_misfit_mm, loose);
      continue;
    }
    std::vector<Eigen::Vector3d> ordered;
    for (int p : perm) ordered.push_back(frames[i][p]);
    views.markers.push_back(std::move(ordered));
    views.cameras.push_back(cameras[i]);
  }
  return views;
}

}  // namespace

ToolLearningProgress ToolLearner::Progress() const {
  ToolLearningProgress progress;
  progress.frames = static_cast<int>(frames_.size());
  if (!frames_.empty()) progress.markers_seen = static_cast<int>(frames_.back().markers.size());
  std::vector<std::vector<Eigen::Vector3d>> markers;
  std::vector<Eigen::Vector3d> cameras;
  for (const auto& f : frames_) markers.push_back(f.markers), cameras.push_back(f.cameras);
  const LearningViews views = CollectViews(markers, cameras, options_.rigid_tolerance_mm);
  progress.marker_count = views.marker_count;
  progress.views = static_cast<int>(views.markers.size());
  progress.non_rigid = views.non_rigid;
  if (progress.views >= 2) {
    const bool collinear = IsCollinear(views.markers.front());
    const ProcrustesFit fit = FitViews(views.markers, collinear);
    progress.dof = collinear ? 5 : 6;
    progress.rotation_spread_deg = RotationSpreadDeg(fit, collinear);
    progress.uncertainty_mm = *std::max_element(fit.uncertainty_mm.begin(), fit.uncertainty_mm.end());
  }
  return progress;
}

bool ToolLearner::Done() const {
  const ToolLearningProgress p = Progress();
  return p.views >= options_.min_views && p.rotation_spread_deg >= options_.min_rotation_deg &&
         p.uncertainty_mm > 0.0 && p.uncertainty_mm <= options_.target_uncertainty_mm;
}

namespace {

ToolDefinition ParseLearned(const nlohmann::json& j, const std::string& name) {
  try {
    return ParseToolDefinition(j, name + " (learned)");
  } catch (const ToolFileError& e) {
    throw ToolLearningError(std::string("the learned constellation is no valid tool: ") + e.what());
  }
}

// A 5-DOF tool (tool_learning.h): origin at the centroid, markers on Z, Z toward the marker farthest
// from the centroid; no facing (a line is seen from around it). Its poses are refitted in that frame,
// so that their roll is the published rule's (AxisRotation), as the tracker reports them.
LearnedTool FinishAxisTool(const std::string& name, const LearningViews& views, const ProcrustesFit& fit) {
  const auto farthest = std::max_element(fit.model.begin(), fit.model.end(), [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::abs(a.z()) < std::abs(b.z());
  });
  const double sign = farthest->z() < 0.0 ? -1.0 : 1.0;
  nlohmann::json j = {{"name", name}, {"dof", 5}, {"markers", nlohmann::json::array()},
                      {"min_visible_markers", std::min(4, views.marker_count)}};
  for (const auto& m : fit.model) j["markers"].push_back({0.0, 0.0, sign * m.z()});
  LearnedTool learned;
  learned.tool = ParseLearned(j, name);
  learned.marker_uncertainty_mm = fit.uncertainty_mm;
  learned.rms_residual_mm = fit.rms_mm;
  for (const auto& view : views.markers)
    learned.tracker_from_tool.push_back(TryFitAxisPose(learned.tool.markers, view)->target_from_source);
  return learned;
}

}  // namespace

LearnedTool ToolLearner::Finish(const std::string& name) const {
  std::vector<std::vector<Eigen::Vector3d>> markers;
  std::vector<Eigen::Vector3d> cameras;
  int most_seen = 0;
  for (const auto& f : frames_) {
    markers.push_back(f.markers), cameras.push_back(f.cameras);
    most_seen = std::max(most_seen, static_cast<int>(f.markers.size()));
  }
  const LearningViews views = CollectViews(markers, cameras, options_.rigid_tolerance_mm);
  if (views.marker_count < 3)
    throw ToolLearningError(fmt::format("fewer than 3 unexplained markers in every one of the {} frames (at most {} seen): "
                                        "a tool needs at least 3", frames_.size(), most_seen));
  if (views.non_rigid > options_.max_non_rigid_share * views.with_count)
    throw ToolLearningError(fmt::format(
        "the unexplained markers do not move rigidly together: in {} of {} frames with {} markers their distances "
        "changed by more than {:.2f} mm (by up to {:.2f} mm); show one tool, nothing else unexplained in view",
        views.non_rigid, views.with_count, views.marker_count, options_.rigid_tolerance_mm, views.worst_misfit_mm));
  const int view_count = static_cast<int>(views.markers.size());
  if (view_count < options_.min_views)
    throw ToolLearningError(fmt::format("only {} views of the {} markers, at least {} needed", view_count,
                                        views.marker_count, options_.min_views));
  const bool collinear = IsCollinear(views.markers.front());
  const ProcrustesFit fit = FitViews(views.markers, collinear);
  const double spread = RotationSpreadDeg(fit, collinear);
  if (spread < options_.min_rotation_deg)
    throw ToolLearningError(fmt::format("too little rotation: the views turn {}by at most {:.1f} deg from the first, at least "
                                        "{:.1f} deg needed; turn the tool while showing it", collinear ? "their line " : "",
                                        spread, options_.min_rotation_deg));
  if (collinear) {
    LearnedTool learned = FinishAxisTool(name, views, fit);
    learned.progress = Progress();
    return learned;
  }
  // The side the cameras saw, in the model frame: the mean direction toward them.
  std::vector<Eigen::Vector3d> toward;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int v = 0; v < view_count; ++v) {
    toward.push_back((fit.tracker_from_model[v].inverse() * views.cameras[v]).normalized());
    mean += toward.back();
  }
  mean.normalize();
  const Eigen::Isometry3d model_from_tool = LearnedFrame(fit.model, mean);
  const Eigen::Isometry3d tool_from_model = model_from_tool.inverse();
  double widest = 0.0;
  for (const auto& t : toward) widest = std::max(widest, std::acos(std::clamp(t.dot(mean), -1.0, 1.0)) * 180.0 / M_PI);
  nlohmann::json j;
  j["name"] = name;
  j["markers"] = nlohmann::json::array();
  for (const auto& m : fit.model) {
    const Eigen::Vector3d p = tool_from_model * m;
    j["markers"].push_back({p.x(), p.y(), p.z()});
  }
  if (widest <= kMaxFacingSpreadDeg) {
    const Eigen::Vector3d facing = tool_from_model.linear() * mean;
    j["facing"] = {facing.x(), facing.y(), facing.z()};
  }
  j["min_visible_markers"] = std::min(4, views.marker_count);
  LearnedTool learned;
  learned.tool = ParseLearned(j, name);
  learned.marker_uncertainty_mm = fit.uncertainty_mm;
  learned.rms_residual_mm = fit.rms_mm;
  for (const auto& pose : fit.tracker_from_model) learned.tracker_from_tool.push_back(pose * model_from_tool);
  learned.progress = Progress();
  return learned;
}

}  // namespace nir
