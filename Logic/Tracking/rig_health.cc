// Rig health (rig_health.h). The similarity fit is Gauss-Newton on p_i = (1 + s) R m_i + t with the
// markers' inverse covariances as weights (generalized least squares; Foerstner & Wrobel,
// "Photogrammetric Computer Vision", 2016, 4.2), seeded by the rigid fit of Geometry/rigid_fit.h; the
// scale's variance is the corresponding diagonal element of the inverse normal matrix. The scale a
// calibration error explains: a turn d of the right camera about its vertical axis changes the
// disparity by f d and the depth z by z^2 d / B, a relative error of z d / B; with the calibration's
// RMS reprojection error r (px) taken as its angle error d = r / f, the scale allowance is z r / (B f).
#include "Tracking/rig_health.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "Geometry/rigid_fit.h"
#include "Geometry/triangulation.h"

namespace nir {
namespace {

Eigen::Matrix3d RigHealthSkew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

struct HealthMarker {
  Eigen::Vector3d model, point;
  Eigen::Matrix3d information;  // inverse covariance
};

struct SimilarityFit {
  double chi2_rigid = 0.0;
  double scale_error = 0.0, scale_variance = 0.0;
  bool ok = false;
};

// Rigid GLS fit (a few Gauss-Newton steps from the unweighted fit), then one step with the scale free.
SimilarityFit FitSimilarity(const std::vector<HealthMarker>& markers) {
  SimilarityFit result;
  std::vector<Eigen::Vector3d> models, points;
  for (const HealthMarker& m : markers) {
    models.push_back(m.model);
    points.push_back(m.point);
  }
  const auto rigid = TryFitRigid(models, points);
  if (!rigid) return result;
  Eigen::Matrix3d rotation = rigid->target_from_source.linear();
  Eigen::Vector3d translation = rigid->target_from_source.translation();
  for (int iteration = 0; iteration < 4; ++iteration) {
    Eigen::Matrix<double, 6, 6> normal = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> gradient = Eigen::Matrix<double, 6, 1>::Zero();
    for (const HealthMarker& m : markers) {
      const Eigen::Vector3d rotated = rotation * m.model;
      Eigen::Matrix<double, 3, 6> jacobian;
      jacobian << Eigen::Matrix3d::Identity(), -RigHealthSkew(rotated);
      const Eigen::Vector3d residual = m.point - rotated - translation;
      normal += jacobian.transpose() * m.information * jacobian;
      gradient += jacobian.transpose() * m.information * residual;
    }
    const Eigen::Matrix<double, 6, 1> step = normal.ldlt().solve(gradient);
    if (!step.allFinite()) return result;
    translation += step.head<3>();
    const Eigen::Vector3d w = step.tail<3>();
    if (w.norm() > 0.0) rotation = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * rotation;
  }
  Eigen::Matrix<double, 7, 7> normal = Eigen::Matrix<double, 7, 7>::Zero();
  Eigen::Matrix<double, 7, 1> gradient = Eigen::Matrix<double, 7, 1>::Zero();
  for (const HealthMarker& m : markers) {
    const Eigen::Vector3d rotated = rotation * m.model;
    Eigen::Matrix<double, 3, 7> jacobian;
    jacobian << Eigen::Matrix3d::Identity(), -RigHealthSkew(rotated), rotated;
    const Eigen::Vector3d residual = m.point - rotated - translation;
    result.chi2_rigid += residual.dot(m.information * residual);
    normal += jacobian.transpose() * m.information * jacobian;
    gradient += jacobian.transpose() * m.information * residual;
  }
  const Eigen::Matrix<double, 7, 7> inverse = normal.inverse();
  if (!inverse.allFinite() || inverse(6, 6) <= 0.0) return result;
  result.scale_error = (inverse * gradient)(6);
  result.scale_variance = inverse(6, 6);
  result.ok = std::isfinite(result.scale_error) && std::isfinite(result.chi2_rigid);
  return result;
}

double CentreSigma(const MarkerObservation& observation, double fallback) {
  return observation.sigma_px > 0.0 && std::isfinite(observation.sigma_px) ? observation.sigma_px : fallback;
}

// The signed epipolar offsets (px, right view) of every left-right detection pair within band_px, and
// the pairs' mean centre noise (px, both centres) in *pair_sigma_px.
std::vector<double> PairOffsets(const StereoRig& rig, const ViewDetections& left, const ViewDetections& right,
                                double band_px, double default_sigma_px, double* pair_sigma_px) {
  std::vector<double> offsets;
  const Eigen::Matrix3d essential = rig.essential();
  const double focal_right = rig.right.focal_px();
  double sigma_sum = 0.0;
  for (const MarkerObservation& l : left.markers) {
    const double sigma_l = CentreSigma(l, default_sigma_px);
    for (const MarkerObservation& r : right.markers) {
      const double offset = EpipolarDistance(essential, l.normalized, r.normalized) * focal_right;
      if (!(std::abs(offset) <= band_px)) continue;
      const double sigma_r = CentreSigma(r, default_sigma_px);
      offsets.push_back(offset);
      sigma_sum += std::sqrt(sigma_l * sigma_l + sigma_r * sigma_r);
    }
  }
  *pair_sigma_px = offsets.empty() ? 0.0 : sigma_sum / offsets.size();
  return offsets;
}

}  // namespace

EpipolarOffsetTest TestEpipolarOffsets(std::vector<double> offsets, int frames, double pair_sigma_px,
                                       double calibration_px, int min_pairs_per_frame) {
  EpipolarOffsetTest test;
  if (offsets.empty() || frames <= 0) return test;
  const double spread = std::sqrt(pair_sigma_px * pair_sigma_px + calibration_px * calibration_px);
  const double reach = 3.0 * std::max(spread, 1e-3);
  std::sort(offsets.begin(), offsets.end());
  // The densest interval of width 2 reach (two pointers over the sorted offsets).
  std::size_t best_begin = 0, best_end = 0;
  for (std::size_t begin = 0, end = 0; begin < offsets.size(); ++begin) {
    while (end < offsets.size() && offsets[end] <= offsets[begin] + 2.0 * reach) ++end;
    if (end - begin > best_end - best_begin) best_begin = begin, best_end = end;
  }
  double sum = 0.0;
  for (std::size_t i = best_begin; i < best_end; ++i) sum += offsets[i];
  test.pairs = static_cast<int>(best_end - best_begin);
  test.offset_px = sum / test.pairs;
  test.on_line = static_cast<int>(std::count_if(offsets.begin(), offsets.end(), [&](double o) { return std::abs(o) <= reach; }));
  test.sigma = std::abs(test.offset_px) /
               std::sqrt(pair_sigma_px * pair_sigma_px / test.pairs + calibration_px * calibration_px + 1e-12);
  test.gathered_off_line = std::abs(test.offset_px) > reach && test.pairs >= min_pairs_per_frame * frames &&
                           4 * test.on_line < test.pairs;
  return test;
}

const char* ToString(RigHealthState state) {
  switch (state) {
    case RigHealthState::kUnchecked: return "UNCHECKED";
    case RigHealthState::kOk: return "OK";
    case RigHealthState::kDegraded: return "DEGRADED";
    case RigHealthState::kBumped: return "BUMPED";
  }
  return "UNCHECKED";
}

double ChiSquareAsNormalDeviate(double x, int k) {
  if (k <= 0) return 0.0;
  const double a = 2.0 / (9.0 * k);
  return (std::cbrt(std::max(x, 0.0) / k) - (1.0 - a)) / std::sqrt(a);
}

RigHealthEvidence MeasureRigHealth(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                                   const FrameMatches& matches, const ViewDetections& left,
                                   const ViewDetections& right, const TrackedFrame& tracked,
                                   const RigHealthOptions& options) {
  RigHealthEvidence evidence;
  const Eigen::Matrix3d essential = rig.essential();
  const double focal_right = rig.right.focal_px();
  const double allowance_sq = options.marker_model_sigma_mm * options.marker_model_sigma_mm;
  for (const ToolMatch& match : matches.tools) {
    const std::size_t t = static_cast<std::size_t>(match.tool);
    if (match.tool < 0 || t >= tools.size() || t >= tracked.tools.size()) continue;
    // A visible tool: the markers its pose kept. A tool the pose gates refused (as most are once the
    // rig is bumped): every matched marker, when at least four are.
    const ToolPose& pose = tracked.tools[t];
    std::vector<HealthMarker> markers;
    std::vector<const MarkerMatch*> used;
    for (std::size_t m = 0; m < match.markers.size() && m < tools[t].markers.size(); ++m) {
      const MarkerMatch& marker = match.markers[m];
      if (!marker.point || marker.covariance.isZero()) continue;
      if (pose.visible && (m >= pose.markers.size() || !pose.markers[m])) continue;
      const Eigen::Matrix3d covariance = marker.covariance + allowance_sq * Eigen::Matrix3d::Identity();
      markers.push_back({tools[t].markers[m], *marker.point, covariance.inverse()});
      used.push_back(&marker);
    }
    if (markers.size() < (pose.visible ? 3u : 4u)) continue;
    const SimilarityFit fit = FitSimilarity(markers);
    if (!fit.ok) continue;
    ++evidence.tools;
    evidence.markers += static_cast<int>(markers.size());
    evidence.scale_weighted_sum += fit.scale_error / fit.scale_variance;
    evidence.scale_information += 1.0 / fit.scale_variance;
    evidence.fit_chi2 += fit.chi2_rigid;
    evidence.fit_dof += 3 * static_cast<int>(markers.size()) - 6;
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const HealthMarker& m : markers) centroid += m.point / static_cast<double>(markers.size());
    evidence.depth_mm_sum += centroid.z();
    for (const MarkerMatch* marker : used) {
      if (marker->left < 0 || marker->right < 0 || marker->left >= static_cast<int>(left.markers.size()) ||
          marker->right >= static_cast<int>(right.markers.size()))
        continue;
      const MarkerObservation& l = left.markers[marker->left];
      const MarkerObservation& r = right.markers[marker->right];
      const double distance_px = EpipolarDistance(essential, l.normalized, r.normalized) * focal_right;
      const double sigma_l = CentreSigma(l, options.default_sigma_px), sigma_r = CentreSigma(r, options.default_sigma_px);
      const double noise_sq = sigma_l * sigma_l + sigma_r * sigma_r;
      // What the calibration leaves unexplained: its RMS reprojection error, or without one, the centre noise.
      const double calibration_sq =
          rig.rms_reprojection_px ? *rig.rms_reprojection_px * *rig.rms_reprojection_px : 0.5 * noise_sq;
      if (!std::isfinite(distance_px)) continue;
      evidence.epipolar_chi2 += distance_px * distance_px / (noise_sq + calibration_sq);
      evidence.epipolar_sq_px += distance_px * distance_px;
      ++evidence.epipolar_dof;
      evidence.centre_sigma_px_sum += sigma_l + sigma_r;
      evidence.centre_count += 2;
    }
  }
  return evidence;
}

RigHealthDeviates CombineRigHealth(const StereoRig& rig, const std::vector<RigHealthEvidence>& evidence) {
  RigHealthEvidence sum;
  for (const RigHealthEvidence& e : evidence) {
    sum.tools += e.tools;
    sum.scale_weighted_sum += e.scale_weighted_sum;
    sum.scale_information += e.scale_information;
    sum.fit_chi2 += e.fit_chi2;
    sum.fit_dof += e.fit_dof;
    sum.epipolar_chi2 += e.epipolar_chi2;
    sum.epipolar_dof += e.epipolar_dof;
    sum.epipolar_sq_px += e.epipolar_sq_px;
    sum.depth_mm_sum += e.depth_mm_sum;
    sum.centre_sigma_px_sum += e.centre_sigma_px_sum;
    sum.centre_count += e.centre_count;
  }
  RigHealthDeviates d;
  if (sum.tools == 0 || sum.scale_information <= 0.0) return d;
  d.scale_error = sum.scale_weighted_sum / sum.scale_information;
  const double calibration_px =
      rig.rms_reprojection_px ? *rig.rms_reprojection_px
                              : (sum.centre_count ? sum.centre_sigma_px_sum / sum.centre_count : 0.0);
  const double depth_mm = sum.depth_mm_sum / sum.tools;
  d.scale_allowance = depth_mm * calibration_px / (rig.baseline_mm() * rig.right.focal_px());
  d.scale = d.scale_error / std::sqrt(1.0 / sum.scale_information + d.scale_allowance * d.scale_allowance);
  d.fit = ChiSquareAsNormalDeviate(sum.fit_chi2, sum.fit_dof);
  d.epipolar = ChiSquareAsNormalDeviate(sum.epipolar_chi2, sum.epipolar_dof);
  d.epipolar_rms_px = sum.epipolar_dof ? std::sqrt(sum.epipolar_sq_px / sum.epipolar_dof) : 0.0;
  d.combined = std::max({std::abs(d.scale), d.fit, d.epipolar});
  return d;
}

std::string RigHealthSnapshot::StatusText() const {
  std::string text = fmt::format("rig {}", ToString(state));
  if (accepted) text += " (accepted)";
  if (window_frames > 0)
    text += fmt::format(": {:.1f} sigma (scale {:+.0f} ppm, allowance {:.0f}; fit {:.1f}, epipolar {:.1f} sigma, "
                        "{:.3f} px RMS) over {} frames",
                        statistic_sigma, scale_error_ppm, scale_allowance_ppm, fit_sigma, epipolar_sigma,
                        epipolar_rms_px, window_frames);
  if (offset_sigma > 0.0)
    text += fmt::format("; frames without tools: marker pairs {:+.2f} px off their epipolar lines ({:.1f} sigma)",
                        epipolar_offset_px, offset_sigma);
  if (!reason.empty()) text += "; " + reason;
  return text;
}

nlohmann::json RigHealthToJson(const RigHealthSnapshot& s) {
  return {{"state", ToString(s.state)},          {"statistic_sigma", s.statistic_sigma},
          {"scale_sigma", s.scale_sigma},        {"fit_sigma", s.fit_sigma},
          {"epipolar_sigma", s.epipolar_sigma},  {"scale_error_ppm", s.scale_error_ppm},
          {"scale_allowance_ppm", s.scale_allowance_ppm}, {"epipolar_rms_px", s.epipolar_rms_px},
          {"epipolar_offset_px", s.epipolar_offset_px}, {"offset_sigma", s.offset_sigma},
          {"window_frames", s.window_frames},    {"accepted", s.accepted},
          {"frames", s.frames},                  {"reason", s.reason}};
}

RigHealthMonitor::RigHealthMonitor(StereoRig rig, std::vector<ToolDefinition> tools, RigHealthOptions options)
    : rig_(std::move(rig)), tools_(std::move(tools)), options_(options) {
  options_.window_frames = std::max(1, options_.window_frames);
  snapshot_.reason = "not yet checked against the tools in view";
}

void RigHealthMonitor::SetState(RigHealthState state, const std::string& reason) {
  if (state != snapshot_.state) ++snapshot_.generation;
  snapshot_.state = state;
  snapshot_.reason = reason;
}

void RigHealthMonitor::UpdateOffsetTest() {
  // Over a full window of frames without tool evidence: a bump's offset stays, while a tool moving
  // across the rows between two exposures that are not simultaneous shifts its pairs by an offset that
  // changes with its speed.
  offset_test_ = {};
  if (static_cast<int>(offsets_.size()) < options_.window_frames) return;
  std::vector<double> all;
  for (const auto& frame : offsets_) all.insert(all.end(), frame.begin(), frame.end());
  const double calibration_px = rig_.rms_reprojection_px ? *rig_.rms_reprojection_px : std::sqrt(0.5) * pair_sigma_px_;
  offset_test_ = TestEpipolarOffsets(std::move(all), static_cast<int>(offsets_.size()), pair_sigma_px_, calibration_px,
                                     options_.min_offset_pairs_per_frame);
}

void RigHealthMonitor::Evaluate() {
  const RigHealthDeviates d = CombineRigHealth(rig_, {window_.begin(), window_.end()});
  snapshot_.window_frames = static_cast<int>(window_.size());
  snapshot_.statistic_sigma = d.combined;
  snapshot_.scale_sigma = d.scale;
  snapshot_.fit_sigma = d.fit;
  snapshot_.epipolar_sigma = d.epipolar;
  snapshot_.scale_error_ppm = d.scale_error * 1e6;
  snapshot_.scale_allowance_ppm = d.scale_allowance * 1e6;
  snapshot_.epipolar_rms_px = d.epipolar_rms_px;
  const bool full = static_cast<int>(window_.size()) >= options_.window_frames;
  const bool beyond_bumped = d.combined > options_.bumped_sigma && window_.size() >= 3;
  const EpipolarOffsetTest& offsets = offset_test_;
  snapshot_.epipolar_offset_px = offsets.gathered_off_line ? offsets.offset_px : 0.0;
  snapshot_.offset_sigma = offsets.gathered_off_line ? offsets.sigma : 0.0;
  snapshot_.statistic_sigma = std::max(snapshot_.statistic_sigma, snapshot_.offset_sigma);
  // Beyond the recognizer's pairing tolerance no marker can be paired with this rig file: no tool can
  // be found, whatever the deviate says.
  const bool off_line = offsets.gathered_off_line && (offsets.sigma > options_.bumped_sigma ||
                                                      std::abs(offsets.offset_px) > rig_.epipolar_tolerance_px());
  if (snapshot_.state == RigHealthState::kBumped && !snapshot_.accepted) return;  // latched
  if (beyond_bumped && !snapshot_.accepted) {
    SetState(RigHealthState::kBumped,
             fmt::format("the tools disagree with the rig file ({:.1f} sigma, tools {:+.0f} ppm in scale); "
                         "refine the rig or accept it",
                         d.combined, d.scale_error * 1e6));
    return;
  }
  if (off_line && !snapshot_.accepted) {
    SetState(RigHealthState::kBumped,
             fmt::format("the two views no longer agree with the rig file: {} marker pairs in {} frames lie {:+.2f} px "
                         "off their epipolar lines ({:.1f} sigma), so no tool can be found; recalibrate the rig "
                         "(or refine it offline from a recording)",
                         offsets.pairs, offsets_.size(), offsets.offset_px, offsets.sigma));
    return;
  }
  if (snapshot_.state == RigHealthState::kUnchecked && !full) {
    snapshot_.reason = fmt::format("checking the rig against the tools in view ({} of {} frames)", window_.size(),
                                   options_.window_frames);
    return;
  }
  if (d.combined > options_.degraded_sigma || beyond_bumped)
    SetState(RigHealthState::kDegraded, snapshot_.accepted ? "accepted by the user; worse than its calibration explains"
                                                           : "worse than noise and calibration explain");
  else
    SetState(RigHealthState::kOk, snapshot_.accepted ? "accepted by the user" : "");
}

void RigHealthMonitor::Update(const FrameMatches& matches, const ViewDetections& left, const ViewDetections& right,
                              TrackedFrame* tracked) {
  std::lock_guard<std::mutex> lock(mutex_);
  const RigHealthEvidence evidence = MeasureRigHealth(rig_, tools_, matches, left, right, *tracked, options_);
  ++snapshot_.frames;
  frame_sigma_ = 0.0;
  if (evidence.tools > 0) {
    window_.push_back(evidence);
    while (static_cast<int>(window_.size()) > options_.window_frames) window_.pop_front();
    frame_sigma_ = CombineRigHealth(rig_, {evidence}).combined;
  } else if (!left.markers.empty() && !right.markers.empty()) {
    double pair_sigma_px = 0.0;
    std::vector<double> offsets = PairOffsets(rig_, left, right, options_.offset_band_px, options_.default_sigma_px, &pair_sigma_px);
    if (!offsets.empty()) {
      offsets_.push_back(std::move(offsets));
      pair_sigma_px_ = pair_sigma_px;
      while (static_cast<int>(offsets_.size()) > options_.window_frames) offsets_.pop_front();
      UpdateOffsetTest();
    }
  }
  Evaluate();
  tracked->rig_health = ToString(snapshot_.state);
  const bool trusted = snapshot_.accepted || snapshot_.state == RigHealthState::kOk ||
                       snapshot_.state == RigHealthState::kDegraded;
  std::string why;
  if (!trusted)
    why = fmt::format("rig {}: {}", ToString(snapshot_.state), snapshot_.reason);
  else if (!snapshot_.accepted && frame_sigma_ > options_.degraded_sigma)
    why = fmt::format("rig check failed in this frame ({:.1f} sigma)", frame_sigma_);
  if (!options_.enforce) return;
  for (ToolPose& pose : tracked->tools) {
    if (!pose.visible) continue;
    std::string tool_why = why;
    if (tool_why.empty()) tool_why = HeldBackByScale(pose);
    if (tool_why.empty()) continue;
    pose.visible = false;
    pose.tip.reset();
    pose.reason = tool_why;
  }
}

std::string RigHealthMonitor::HeldBackByScale(const ToolPose& pose) const {
  // DEGRADED promises poses within their error: a scale bias b of the triangulation moves a point p
  // (from the left camera, the tracker origin) by about b |p| (a baseline error scales every point
  // about it; a turn about the vertical axis moves depth by z d / B, the same b times z).
  if (snapshot_.accepted || snapshot_.state != RigHealthState::kDegraded || !(options_.max_position_error_mm > 0.0)) return {};
  const Eigen::Vector3d point = pose.tip ? *pose.tip : Eigen::Vector3d(pose.tracker_from_tool.translation());
  const double off_mm = std::abs(snapshot_.scale_error_ppm) * 1e-6 * point.norm();
  if (!(off_mm > options_.max_position_error_mm)) return {};
  return fmt::format("rig DEGRADED: its scale error ({:+.0f} ppm) puts this tool about {:.2f} mm off (at most {:.2f} mm)",
                     snapshot_.scale_error_ppm, off_mm, options_.max_position_error_mm);
}

void RigHealthMonitor::Recheck(const std::string& why) {
  std::lock_guard<std::mutex> lock(mutex_);
  window_.clear();
  offsets_.clear();
  offset_test_ = {};
  snapshot_.accepted = false;
  snapshot_.window_frames = 0;
  SetState(RigHealthState::kUnchecked, why);
}

void RigHealthMonitor::Accept() {
  std::lock_guard<std::mutex> lock(mutex_);
  snapshot_.accepted = true;
  SetState(RigHealthState::kDegraded, "accepted by the user");
  Evaluate();
}

std::optional<std::string> RigHealthMonitor::AcceptIfBumped() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (snapshot_.accepted) return std::string("the rig was already accepted");
    if (snapshot_.state == RigHealthState::kUnchecked)
      return "the rig is still being checked against the tools in view (" + snapshot_.reason + ")";
    if (snapshot_.state != RigHealthState::kBumped)
      return std::string("the rig is ") + ToString(snapshot_.state) + ": its tools are valid, nothing to accept";
  }
  Accept();
  return std::nullopt;
}

void RigHealthMonitor::SetRig(StereoRig rig) {
  std::lock_guard<std::mutex> lock(mutex_);
  rig_ = std::move(rig);
  window_.clear();
  offsets_.clear();
  offset_test_ = {};
  snapshot_.accepted = false;
  snapshot_.window_frames = 0;
  SetState(RigHealthState::kUnchecked, "a new rig file: checking it against the tools in view");
}

RigHealthSnapshot RigHealthMonitor::Snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return snapshot_;
}

StereoRig RigHealthMonitor::rig() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return rig_;
}

}  // namespace nir
