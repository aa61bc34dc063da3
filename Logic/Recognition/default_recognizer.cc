// Default recognizer (see default_recognizer.h): triple distance signatures -> rigid-fit hypotheses
// (Arun, Huang & Blostein 1987; seeds in closed form, Horn 1987) -> completion and residual gating ->
// facing side -> negative evidence (Grimson 1990) -> exact global interpretation with the ambiguity
// rule. Interpretation-tree matching of rigid point sets after Grimson &
// Lozano-Perez, "Localizing overlapping parts by searching the interpretation tree", PAMI 1987.
#include "Recognition/default_recognizer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "Recognition/default_recognizer_impl.h"

namespace nir {

using namespace default_recognition;

CandidateOptions DefaultRecognizer::Impl::FrameCandidateOptions() const {
  CandidateOptions candidate_options;
  candidate_options.epipolar_tolerance_px = options.epipolar_tolerance_px > 0.0
                                                ? options.epipolar_tolerance_px
                                                : rig.epipolar_tolerance_px();
  candidate_options.min_depth_mm = options.min_depth_mm;
  candidate_options.max_depth_mm = options.max_depth_mm;
  candidate_options.default_sigma_px = options.default_sigma_px;
  return candidate_options;
}

void DefaultRecognizer::Impl::BuildFrameState(const ViewDetections& left, const ViewDetections& right) {
  const CandidateOptions candidate_options = FrameCandidateOptions();
  candidates = FindStereoCandidates(rig, left, right, candidate_options);
  monocular_tolerance_px = candidate_options.epipolar_tolerance_px;
  IndexCandidates();
}

void DefaultRecognizer::Impl::IndexCandidates() {
  const int n = static_cast<int>(candidates.size());
  tolerance.resize(n);
  for (int i = 0; i < n; ++i)
    tolerance[i] = std::clamp(options.gate_sigmas * candidates[i].sigma_mm,
                              options.min_marker_tolerance_mm, options.max_marker_tolerance_mm);
  neighbours.assign(n, {});
  const double radius_sq = neighbour_radius_mm * neighbour_radius_mm;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      if (SharesDetection(candidates[i], candidates[j])) continue;
      const double d_sq = (candidates[i].point - candidates[j].point).squaredNorm();
      if (d_sq > radius_sq) continue;
      const double d = std::sqrt(d_sq);
      neighbours[i].push_back({d, j});
      neighbours[j].push_back({d, i});
    }
  for (auto& list : neighbours) std::sort(list.begin(), list.end());
}

void DefaultRecognizer::Impl::ClaimDetections(const std::vector<Hypothesis>& hypotheses) {
  left_claims.assign(frame_left->markers.size(), {});
  right_claims.assign(frame_right->markers.size(), {});
  for (const Hypothesis& h : hypotheses)
    for (int c : h.assignment)
      if (c >= 0) {
        left_claims[candidates[c].left].push_back(h.tool);
        right_claims[candidates[c].right].push_back(h.tool);
      }
}

FrameMatches DefaultRecognizer::Impl::Recognize(const ViewDetections& left, const ViewDetections& right) {
  BuildFrameState(left, right);
  frame_left = &left;
  frame_right = &right;
  std::vector<Hypothesis> hypotheses;
  for (const ToolModel& model : models) Hypothesize(model, {&model.base_triples}, &hypotheses);

  ClaimDetections(hypotheses);
  for (Hypothesis& h : hypotheses) {
    h.refuted = RefutedMarkers(models[h.tool], h);
    h.monocular = MonocularMarkers(models[h.tool], h);
  }
  AddReducedHypotheses(&hypotheses);

  std::vector<int> reported = CertainHypotheses(hypotheses);
  if (CompleteWithMonocular(reported, &hypotheses)) reported = CertainHypotheses(hypotheses);
  return Report(hypotheses, reported, candidates);
}

FrameMatches DefaultRecognizer::Impl::Report(const std::vector<Hypothesis>& hypotheses, const std::vector<int>& reported,
                                             const std::vector<StereoCandidate>& stray_pool) const {
  const ViewDetections& left = *frame_left;
  const ViewDetections& right = *frame_right;
  FrameMatches result;
  std::vector<bool> left_used(left.markers.size(), false), right_used(right.markers.size(), false);
  // A detection explains one marker: one that two reported tools would each take as seen in one view
  // goes to neither. (Detections seen in both views are kept apart by the interpretation.)
  std::vector<int> left_rays(left.markers.size(), 0), right_rays(right.markers.size(), 0);
  for (int i : reported)
    for (const MonocularMarker& mono : hypotheses[i].monocular)
      if (mono.has_ray()) ++(mono.view == 0 ? left_rays : right_rays)[mono.detection];
  for (int i : reported) {
    const Hypothesis& h = hypotheses[i];
    ToolMatch match;
    match.tool = h.tool;
    match.markers.resize(h.assignment.size());
    for (std::size_t m = 0; m < h.assignment.size(); ++m) {
      const int c = h.assignment[m];
      if (c < 0) continue;
      match.markers[m].left = candidates[c].left;
      match.markers[m].right = candidates[c].right;
      match.markers[m].point = candidates[c].point;
      match.markers[m].covariance = candidates[c].covariance;
      left_used[candidates[c].left] = true;
      right_used[candidates[c].right] = true;
    }
    for (const MonocularMarker& mono : h.monocular) {
      if (!mono.has_ray() || (mono.view == 0 ? left_rays : right_rays)[mono.detection] > 1) continue;
      MarkerMatch& marker = match.markers[mono.marker];
      (mono.view == 0 ? marker.left : marker.right) = mono.detection;
      (mono.view == 0 ? left_used : right_used)[mono.detection] = true;
      marker.ray = ViewRayOf(mono.view, mono.detection);
    }
    result.tools.push_back(std::move(match));
  }
  std::sort(result.tools.begin(), result.tools.end(),
            [](const ToolMatch& a, const ToolMatch& b) { return a.tool < b.tool; });
  result.stray_markers = StrayMarkers(stray_pool, left_used, right_used);
  return result;
}

DefaultRecognizer::DefaultRecognizer(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                                     DefaultRecognizerOptions options)
    : impl_(std::make_unique<Impl>()) {
  if (tools.empty()) throw std::invalid_argument("DefaultRecognizer: no tools configured");
  impl_->rig = rig;
  impl_->tools = tools;
  impl_->options = options;
  impl_->right_centre = rig.left_from_right().translation();
  impl_->left_from_right_rotation = rig.left_from_right().linear();
  impl_->min_facing_cos = std::cos(options.max_facing_angle_deg * M_PI / 180.0);
  double extent = 0.0;
  impl_->models.resize(impl_->tools.size());
  for (std::size_t t = 0; t < impl_->tools.size(); ++t) {
    const ToolDefinition& tool = impl_->tools[t];
    ToolModel& model = impl_->models[t];
    model.index = static_cast<int>(t);
    model.definition = &tool;
    model.marker_count = static_cast<int>(tool.markers.size());
    if (model.marker_count < 3)
      throw std::invalid_argument("DefaultRecognizer: tool " + tool.name + " has fewer than 3 markers");
    model.min_visible = std::clamp(tool.min_visible_markers, 3, model.marker_count);
    model.distance.resize(model.marker_count, model.marker_count);
    for (int a = 0; a < model.marker_count; ++a)
      for (int b = 0; b < model.marker_count; ++b) {
        model.distance(a, b) = (tool.markers[a] - tool.markers[b]).norm();
        extent = std::max(extent, model.distance(a, b));
      }
    model.base_triples =
        tool.dof == 5 ? AxisTriples(tool.markers) : BaseTriples(tool.markers, model.min_visible);
    if (model.min_visible > 3 && tool.dof == 6)
      for (const auto& scored : ScoredTriples(tool.markers))
        if (model.all_triples.size() < static_cast<std::size_t>(kMaxBaseTriples)) model.all_triples.push_back(scored.second);
    if (model.base_triples.empty())
      throw std::invalid_argument("DefaultRecognizer: tool " + tool.name +
                                  " has no well-conditioned (non-collinear) marker triple");
  }
  impl_->neighbour_radius_mm = extent + 2.0 * options.max_marker_tolerance_mm;
}

DefaultRecognizer::~DefaultRecognizer() = default;

FrameMatches DefaultRecognizer::Recognize(const ViewDetections& left, const ViewDetections& right) {
  return impl_->Recognize(left, right);
}

GuidedRecognition DefaultRecognizer::RecognizeGuided(const ViewDetections& left, const ViewDetections& right,
                                                     const std::vector<PredictedTool>& predicted, bool allow_lost) {
  return impl_->RecognizeGuided(left, right, predicted, allow_lost);
}

const std::vector<ToolDefinition>& DefaultRecognizer::tools() const { return impl_->tools; }
double DefaultRecognizer::evidence_margin_mm() const { return 2.0 * impl_->options.max_marker_tolerance_mm; }

std::vector<Eigen::Vector3d> DefaultRecognizer::EvidencePoints(int tool) {
  if (!impl_->look_alikes_built) impl_->BuildLookAlikes();
  std::vector<Eigen::Vector3d> points = impl_->tools.at(tool).markers;
  const double tol = impl_->options.max_marker_tolerance_mm;
  for (const LookAlike& look_alike : impl_->look_alikes[tool])
    for (const Eigen::Vector3d& marker : impl_->tools[look_alike.other].markers) {
      const Eigen::Vector3d at = look_alike.tool_from_other * marker;
      if (std::none_of(points.begin(), points.end(), [&](const Eigen::Vector3d& p) { return (p - at).norm() <= tol; }))
        points.push_back(at);
    }
  return points;
}

}  // namespace nir
