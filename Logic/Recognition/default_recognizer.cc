// Default recognizer (see default_recognizer.h): triple distance signatures -> rigid-fit hypotheses
// (Arun, Huang & Blostein 1987; seeds in closed form, Horn 1987) -> completion and residual gating ->
// facing side -> negative evidence (Grimson 1990) -> exact global interpretation with the ambiguity
// rule. Interpretation-tree matching of rigid point sets after Grimson &
// Lozano-Perez, "Localizing overlapping parts by searching the interpretation tree", PAMI 1987.
#include "Recognition/default_recognizer.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstdint>
#include <cmath>
#include <set>
#include <stdexcept>
#include <tuple>

#include "Geometry/rigid_fit.h"

namespace nir {
namespace {

constexpr int kMaxBaseTriples = 240;
// More than the most markers seen in one view only that a searched interpretation can hold (a component
// of at most 64 hypotheses, each with at most 17 markers unmatched), so that they only break ties.
constexpr int kMonocularScale = 2048;

struct ToolModel {
  int index = -1;
  const ToolDefinition* definition = nullptr;
  int marker_count = 0;
  int min_visible = 3;
  Eigen::MatrixXd distance;
  std::vector<std::array<int, 3>> base_triples;
  // Every well-conditioned triple (the kMaxBaseTriples best for large tools): seeds for a tool seen
  // with only three markers in both views (see SeedPass); empty when the tool's minimum is three (the
  // base triples are all of them then).
  std::vector<std::array<int, 3>> all_triples;
};

// One pass of hypothesis seeding. The main pass seeds from the base triples over every candidate and
// needs min_visible markers matched in both views. The second pass, for tools the first did not
// report, seeds from every triple over the candidates no reported tool uses and accepts three markers
// matched in both views when markers seen by one camera only (MonocularMarkers) make up min_visible
// and no marker is refuted: one camera's view of a marker merged with a glint or another sphere.
struct SeedPass {
  const std::vector<std::array<int, 3>>* triples = nullptr;
  bool monocular_completion = false;
  const std::vector<bool>* allowed = nullptr;  // candidates it may use; null: all
};

struct MonocularMarker {
  int marker = -1;
  // 0 left, 1 right; -1: detections at the prediction in both views that did not pair into an
  // assigned candidate (one of them is off): evidence for the tie-break, no ray.
  int view = 0;
  int detection = -1;  // index into that view's markers
  bool has_ray() const { return view >= 0; }
};

int RayCount(const std::vector<MonocularMarker>& markers) {
  return static_cast<int>(std::count_if(markers.begin(), markers.end(), [](const MonocularMarker& m) { return m.has_ray(); }));
}

struct Hypothesis {
  int tool = -1;
  std::vector<int> assignment;  // candidate per tool marker, -1 where none
  Eigen::Isometry3d tracker_from_tool = Eigen::Isometry3d::Identity();
  double rms_mm = 0.0;
  int count = 0;
  // Unassigned markers that the hypothesis predicts in plain sight of both cameras, where neither view
  // shows anything (see RefutedMarkers).
  int refuted = 0;
  // Unassigned markers that one view shows where the hypothesis predicts them while the other view has
  // a reason not to (see MonocularMarkers).
  std::vector<MonocularMarker> monocular;
  // Evidence for the hypothesis in the global interpretation: two per matched marker, minus one per
  // refuted one, so a contradicted hypothesis loses a tie but never outweighs an extra matched marker;
  // markers seen in one view only break what is still a tie (weighted below any total of them).
  int score() const { return kMonocularScale * (2 * count - refuted) + static_cast<int>(monocular.size()); }
};

// Well-conditioned (non-collinear) triples, best conditioned first.
std::vector<std::pair<double, std::array<int, 3>>> ScoredTriples(const std::vector<Eigen::Vector3d>& markers) {
  std::vector<std::pair<double, std::array<int, 3>>> scored;
  const int n = static_cast<int>(markers.size());
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      for (int c = b + 1; c < n; ++c) {
        const Eigen::Vector3d ab = markers[b] - markers[a], ac = markers[c] - markers[a],
                              bc = markers[c] - markers[b];
        const double twice_area = ab.cross(ac).norm();
        const double longest = std::max({ab.norm(), ac.norm(), bc.norm()});
        const double smallest_height = twice_area / longest;
        if (smallest_height < 5.0) continue;  // collinear or nearly: no stable pose from it
        scored.push_back({smallest_height, {a, b, c}});
      }
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& x, const auto& y) { return x.first > y.first; });
  return scored;
}

// Base triples to seed hypotheses from: a greedy set cover such that every set of min_visible
// markers (the fewest a tool may be seen with) contains a base triple, so any visible subset seeds
// its hypothesis (Chvatal 1979, greedy set cover). Falls back to the best conditioned triples when
// there are too many subsets to enumerate.
std::vector<std::array<int, 3>> BaseTriples(const std::vector<Eigen::Vector3d>& markers, int min_visible) {
  const auto scored = ScoredTriples(markers);
  const int n = static_cast<int>(markers.size());
  const int k = std::clamp(min_visible, 3, n);
  double subsets = 1.0;
  for (int i = 0; i < k; ++i) subsets = subsets * (n - i) / (i + 1);
  std::vector<std::array<int, 3>> triples;
  if (subsets > 20000.0 || n > 32) {  // too many to enumerate, or beyond a 32-bit mask
    for (const auto& s : scored) {
      if (static_cast<int>(triples.size()) >= kMaxBaseTriples) break;
      triples.push_back(s.second);
    }
    return triples;
  }
  // Every k-subset as a bit mask.
  std::vector<std::uint32_t> uncovered;
  std::vector<int> pick(k);
  for (int i = 0; i < k; ++i) pick[i] = i;
  while (true) {
    std::uint32_t mask = 0;
    for (int i : pick) mask |= 1u << i;
    uncovered.push_back(mask);
    int i = k - 1;
    while (i >= 0 && pick[i] == n - k + i) --i;
    if (i < 0) break;
    ++pick[i];
    for (int j = i + 1; j < k; ++j) pick[j] = pick[j - 1] + 1;
  }
  auto triple_mask = [](const std::array<int, 3>& t) {
    return (1u << t[0]) | (1u << t[1]) | (1u << t[2]);
  };
  // Which triples each subset contains, and how many uncovered subsets each triple would cover.
  std::vector<std::vector<int>> contained(uncovered.size());
  std::vector<int> gain(scored.size(), 0);
  for (std::size_t u = 0; u < uncovered.size(); ++u)
    for (std::size_t t = 0; t < scored.size(); ++t) {
      const std::uint32_t m = triple_mask(scored[t].second);
      if ((m & uncovered[u]) == m) {
        contained[u].push_back(static_cast<int>(t));
        ++gain[t];
      }
    }
  std::vector<bool> covered(uncovered.size(), false);
  // Subsets without any well-conditioned triple (e.g. all collinear) can never be seeded.
  for (std::size_t u = 0; u < uncovered.size(); ++u) covered[u] = contained[u].empty();
  // A seed's pose predicts the other markers: prefer well-conditioned triples (weight saturates at a
  // 25 mm smallest height).
  auto weight = [&](int t) { return gain[t] * std::min(1.0, scored[t].first / 25.0); };
  while (true) {
    int best = -1;
    for (std::size_t t = 0; t < scored.size(); ++t)
      if (gain[t] > 0 && (best < 0 || weight(static_cast<int>(t)) > weight(best))) best = static_cast<int>(t);
    if (best < 0) break;
    triples.push_back(scored[best].second);
    const std::uint32_t m = triple_mask(scored[best].second);
    for (std::size_t u = 0; u < uncovered.size(); ++u) {
      if (covered[u] || (m & uncovered[u]) != m) continue;
      covered[u] = true;
      for (int t : contained[u]) --gain[t];
    }
  }
  return triples;
}

bool SharesDetection(const StereoCandidate& a, const StereoCandidate& b) {
  return a.left == b.left || a.right == b.right;
}

}  // namespace

struct DefaultRecognizer::Impl {
  StereoRig rig;
  std::vector<ToolDefinition> tools;
  DefaultRecognizerOptions options;
  std::vector<ToolModel> models;
  double neighbour_radius_mm = 0.0;
  double monocular_tolerance_px = 1.0;  // the epipolar tolerance, set per frame
  Eigen::Vector3d right_centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d left_from_right_rotation = Eigen::Matrix3d::Identity();
  double min_facing_cos = 0.0;

  // Per-frame state.
  std::vector<StereoCandidate> candidates;
  std::vector<double> tolerance;                             // per candidate, mm
  std::vector<std::vector<std::pair<double, int>>> neighbours;  // sorted by distance
  const ViewDetections* frame_left = nullptr;
  const ViewDetections* frame_right = nullptr;
  // Per detection, the tools whose first-pass hypotheses use it as a marker seen by both cameras.
  std::vector<std::vector<int>> left_claims, right_claims;

  // True when a hypothesis of another tool uses the detection as a marker seen by both cameras. (One of
  // the same tool may: the interpretation takes at most one pose of a tool.)
  bool ClaimedByAnother(int view, int detection, const Hypothesis& h) const {
    for (int tool : (view == 0 ? left_claims : right_claims)[detection])
      if (tool != h.tool) return true;
    return false;
  }

  double Tolerance(int candidate) const { return tolerance[candidate]; }

  void BuildFrameState(const ViewDetections& left, const ViewDetections& right) {
    CandidateOptions candidate_options;
    candidate_options.epipolar_tolerance_px = options.epipolar_tolerance_px > 0.0
                                                  ? options.epipolar_tolerance_px
                                                  : rig.epipolar_tolerance_px();
    candidate_options.min_depth_mm = options.min_depth_mm;
    candidate_options.max_depth_mm = options.max_depth_mm;
    candidate_options.default_sigma_px = options.default_sigma_px;
    candidates = FindStereoCandidates(rig, left, right, candidate_options);
    monocular_tolerance_px = candidate_options.epipolar_tolerance_px;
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

  bool FacesCameras(const ToolModel& model, const Hypothesis& h) const {
    if (!model.definition->facing) return true;
    const Eigen::Vector3d facing = (h.tracker_from_tool.linear() * *model.definition->facing).normalized();
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (int m = 0; m < model.marker_count; ++m)
      if (h.assignment[m] >= 0) centre += candidates[h.assignment[m]].point;
    centre /= h.count;
    for (const Eigen::Vector3d& camera : {Eigen::Vector3d(Eigen::Vector3d::Zero()), right_centre}) {
      const Eigen::Vector3d to_camera = (camera - centre).normalized();
      if (facing.dot(to_camera) < min_facing_cos) return false;
    }
    return true;
  }

  // Assigns every tool marker to the nearest candidate (among `pool`) within its tolerance, each
  // candidate and each detection at most once, nearest first.
  std::vector<int> Assign(const ToolModel& model, const Eigen::Isometry3d& tracker_from_tool,
                          const std::vector<int>& pool) const {
    std::vector<std::tuple<double, int, int>> options_list;
    for (int m = 0; m < model.marker_count; ++m) {
      const Eigen::Vector3d predicted = tracker_from_tool * model.definition->markers[m];
      for (int c : pool) {
        const double d = (candidates[c].point - predicted).norm();
        if (d <= Tolerance(c)) options_list.push_back({d, m, c});
      }
    }
    std::sort(options_list.begin(), options_list.end());
    std::vector<int> assignment(model.marker_count, -1);
    std::vector<int> taken;
    for (const auto& [d, m, c] : options_list) {
      if (assignment[m] >= 0) continue;
      bool conflict = false;
      for (int t : taken)
        if (t == c || SharesDetection(candidates[t], candidates[c])) {
          conflict = true;
          break;
        }
      if (conflict) continue;
      assignment[m] = c;
      taken.push_back(c);
    }
    return assignment;
  }

  // Rigid fit of the assigned markers; false when fewer than 3 or degenerate.
  bool Fit(const ToolModel& model, const std::vector<int>& assignment, Eigen::Isometry3d* pose,
           RigidFitResult* result) const {
    std::vector<Eigen::Vector3d> source, target;
    for (int m = 0; m < model.marker_count; ++m)
      if (assignment[m] >= 0) {
        source.push_back(model.definition->markers[m]);
        target.push_back(candidates[assignment[m]].point);
      }
    if (source.size() < 3) return false;
    try {
      *result = FitRigid(source, target);
    } catch (const std::invalid_argument&) {
      return false;
    }
    *pose = result->target_from_source;
    return true;
  }

  // A hypothesis that passed the fit gates, as `out`; false when it does not face both cameras.
  bool Accept(const ToolModel& model, std::vector<int> assignment, const Eigen::Isometry3d& pose, double rms_mm,
              int count, Hypothesis* out) const {
    out->tool = model.index;
    out->assignment = std::move(assignment);
    out->tracker_from_tool = pose;
    out->rms_mm = rms_mm;
    out->count = count;
    return FacesCameras(model, *out);
  }

  // Completes and gates a hypothesis seeded by three candidates. False when it fails a gate.
  bool Verify(const ToolModel& model, const std::array<int, 3>& roles,
              const std::array<int, 3>& seed, const SeedPass& pass, Hypothesis* out) const {
    const int min_matched = pass.monocular_completion ? 3 : model.min_visible;
    std::array<Eigen::Vector3d, 3> source, target;
    for (int k = 0; k < 3; ++k) {
      source[k] = model.definition->markers[roles[k]];
      target[k] = candidates[seed[k]].point;
    }
    RigidFitResult fit;
    try {
      fit = FitRigidTriangle(source, target);  // closed form: the seed is fitted most often
    } catch (const std::invalid_argument&) {
      return false;
    }
    for (int k = 0; k < 3; ++k)
      if (fit.residuals[k] > Tolerance(seed[k])) return false;
    std::vector<int> pool;
    pool.reserve(neighbours[seed[0]].size() + 1);
    pool.push_back(seed[0]);
    for (const auto& [d, c] : neighbours[seed[0]])
      if (!pass.allowed || (*pass.allowed)[c]) pool.push_back(c);

    Eigen::Isometry3d pose = fit.target_from_source;
    std::vector<int> assignment;
    for (int iteration = 0; iteration < 2; ++iteration) {
      std::vector<int> next = Assign(model, pose, pool);
      if (iteration > 0 && next == assignment) break;  // the refit would change nothing
      assignment = std::move(next);
      const int assigned = static_cast<int>(
          std::count_if(assignment.begin(), assignment.end(), [](int c) { return c >= 0; }));
      if (assigned < min_matched) return false;
      if (!Fit(model, assignment, &pose, &fit)) return false;
    }
    // Per-marker gate: drop the worst offender and refit until every residual is within tolerance.
    while (true) {
      int worst = -1, k = 0;
      double worst_excess = 0.0;
      for (int m = 0; m < model.marker_count; ++m) {
        if (assignment[m] < 0) continue;
        const double excess = fit.residuals[k++] - Tolerance(assignment[m]);
        if (excess > worst_excess) {
          worst_excess = excess;
          worst = m;
        }
      }
      if (worst < 0) break;
      assignment[worst] = -1;
      if (!Fit(model, assignment, &pose, &fit)) return false;
    }
    const int count = static_cast<int>(
        std::count_if(assignment.begin(), assignment.end(), [](int c) { return c >= 0; }));
    if (count < min_matched) return false;
    // The second pass only adds what the first could not find.
    if (pass.monocular_completion && count >= model.min_visible) return false;
    if (fit.rms_mm > options.max_rms_mm) return false;
    if (!Accept(model, std::move(assignment), pose, fit.rms_mm, count, out)) return false;
    if (pass.monocular_completion) {
      out->monocular = MonocularMarkers(model, *out);
      if (count + RayCount(out->monocular) < model.min_visible) return false;
    }
    return true;
  }

  void Hypothesize(const ToolModel& model, const SeedPass& pass, std::vector<Hypothesis>* hypotheses) const {
    const auto allowed = [&](int c) { return !pass.allowed || (*pass.allowed)[c]; };
    const int n = static_cast<int>(candidates.size());
    const double max_tol = options.max_marker_tolerance_mm;
    std::set<std::vector<int>> seen;
    const std::size_t first = hypotheses->size();
    std::vector<std::vector<int>> by_candidate(n);  // this tool's hypotheses using a candidate
    for (const auto& roles : *pass.triples) {
      const auto [a, b, c] = roles;
      const double d_ab = model.distance(a, b), d_ac = model.distance(a, c),
                   d_bc = model.distance(b, c);
      for (int p = 0; p < n; ++p) {
        if (!allowed(p)) continue;
        const auto& list = neighbours[p];
        const double tol_p = Tolerance(p);
        auto range = [&](double d) {
          const auto lo = std::lower_bound(list.begin(), list.end(),
                                           std::make_pair(d - tol_p - max_tol, -1));
          return lo;
        };
        for (auto iq = range(d_ab); iq != list.end() && iq->first <= d_ab + tol_p + max_tol; ++iq) {
          const int q = iq->second;
          if (!allowed(q) || std::abs(iq->first - d_ab) > tol_p + Tolerance(q)) continue;
          for (auto ir = range(d_ac); ir != list.end() && ir->first <= d_ac + tol_p + max_tol;
               ++ir) {
            const int r = ir->second;
            if (r == q || !allowed(r) || std::abs(ir->first - d_ac) > tol_p + Tolerance(r)) continue;
            if (SharesDetection(candidates[q], candidates[r])) continue;
            const double qr = (candidates[q].point - candidates[r].point).norm();
            if (std::abs(qr - d_bc) > Tolerance(q) + Tolerance(r)) continue;
            // Already explained by a hypothesis of this tool with the same roles: nothing new.
            bool known = false;
            for (int h : by_candidate[p]) {
              const auto& assignment = (*hypotheses)[h].assignment;
              if (assignment[a] == p && assignment[b] == q && assignment[c] == r) {
                known = true;
                break;
              }
            }
            if (known) continue;
            Hypothesis hypothesis;
            if (!Verify(model, roles, {p, q, r}, pass, &hypothesis)) continue;
            if (!seen.insert(hypothesis.assignment).second) continue;
            const int index = static_cast<int>(hypotheses->size());
            for (int cand : hypothesis.assignment)
              if (cand >= 0) by_candidate[cand].push_back(index);
            hypotheses->push_back(std::move(hypothesis));
          }
        }
      }
    }
    // Hypotheses of this tool in (nearly) the same pose are one explanation: keep the best.
    std::vector<Hypothesis> kept;
    for (std::size_t i = first; i < hypotheses->size(); ++i) {
      Hypothesis& h = (*hypotheses)[i];
      bool merged = false;
      for (Hypothesis& k : kept) {
        double displacement = 0.0;
        for (const Eigen::Vector3d& marker : model.definition->markers)
          displacement = std::max(
              displacement, (h.tracker_from_tool * marker - k.tracker_from_tool * marker).norm());
        if (displacement <= max_tol) {
          if (std::tie(h.count, k.rms_mm) > std::tie(k.count, h.rms_mm)) k = h;
          merged = true;
          break;
        }
      }
      if (!merged) kept.push_back(std::move(h));
    }
    hypotheses->resize(first);
    for (Hypothesis& h : kept) hypotheses->push_back(std::move(h));
  }

  // ---- Negative evidence (hypothesis verification by the features a model predicts but the image
  // lacks; Grimson, "Object Recognition by Computer", MIT Press 1990, ch. 10) ----

  // True when `view` has a reason not to show a sphere at point_left (tracker frame): its image would
  // touch the border or leave the lens's one-to-one region, or it falls on a detection (hidden behind,
  // or merged with, another sphere) or on a region the detector rejected (merged blob, glint, ...).
  bool AbsenceExplained(int view, const Eigen::Vector3d& point_left, double radius_mm) const {
    const CameraModel& camera = view == 0 ? rig.left : rig.right;
    const ViewDetections& detections = view == 0 ? *frame_left : *frame_right;
    const Eigen::Vector3d point = view == 0 ? point_left : rig.right_from_left * point_left;
    if (point.z() <= 0.0) return true;
    const double radius_px = camera.focal_px() * radius_mm / point.z();
    const auto pixel = camera.Project(point, radius_px + 2.0);
    if (!pixel) return true;
    const double near_px = std::max(radius_px, 2.0) + 1.0;
    for (const MarkerObservation& m : detections.markers)
      if ((m.pixel - *pixel).squaredNorm() < near_px * near_px) return true;
    const double grow = radius_px + 1.0;
    for (const RejectedRegion& r : detections.rejected) {
      const cv::Rect& box = r.bounding_box;
      if (pixel->x() >= box.x - grow && pixel->x() <= box.x + box.width - 1 + grow &&
          pixel->y() >= box.y - grow && pixel->y() <= box.y + box.height - 1 + grow)
        return true;
    }
    return false;
  }

  // The detection of `view` nearest to where point_left (tracker frame) projects, within the epipolar
  // tolerance; -1 when none (or the point does not project into the view).
  int DetectionAt(int view, const Eigen::Vector3d& point_left) const {
    const CameraModel& camera = view == 0 ? rig.left : rig.right;
    const Eigen::Vector3d p = view == 0 ? point_left : rig.right_from_left * point_left;
    if (p.z() <= 0.0) return -1;
    const auto pixel = camera.Project(p, 0.0);
    if (!pixel) return -1;
    const auto& markers = (view == 0 ? frame_left : frame_right)->markers;
    int nearest = -1;
    double nearest_sq = monocular_tolerance_px * monocular_tolerance_px;
    for (int d = 0; d < static_cast<int>(markers.size()); ++d) {
      const double d_sq = (markers[d].pixel - *pixel).squaredNorm();
      if (d_sq < nearest_sq) {
        nearest_sq = d_sq;
        nearest = d;
      }
    }
    return nearest;
  }

  // Unassigned markers of the hypothesis that one view shows where it predicts them (a detection within
  // the epipolar tolerance that no hypothesis of another tool uses as a marker seen by both cameras)
  // while the other view has nothing there and explains why (AbsenceExplained): one sphere hidden
  // behind another, or merged with a glint, in that view. Also, without a ray, those both views show at the prediction
  // but that did not pair into an assigned candidate (one centre pulled off by a touching glint).
  // Breaks ties in the interpretation, where tools that differ in a marker seen by one camera alone,
  // or seen off centre (the paper's B without A3 and C without A3), would otherwise tie.
  std::vector<MonocularMarker> MonocularMarkers(const ToolModel& model, const Hypothesis& h) const {
    std::vector<MonocularMarker> found;
    const double radius_mm = 0.5 * model.definition->marker_diameter_mm;
    for (int m = 0; m < model.marker_count; ++m) {
      if (h.assignment[m] >= 0) continue;
      const Eigen::Vector3d p_left = h.tracker_from_tool * model.definition->markers[m];
      const std::array<int, 2> at = {DetectionAt(0, p_left), DetectionAt(1, p_left)};
      if (at[0] >= 0 && at[1] >= 0) {
        if (!ClaimedByAnother(0, at[0], h) && !ClaimedByAnother(1, at[1], h)) found.push_back({m, -1, -1});
        continue;
      }
      for (int view = 0; view < 2; ++view) {
        if (at[view] >= 0 && !ClaimedByAnother(view, at[view], h) && at[1 - view] < 0 &&
            AbsenceExplained(1 - view, p_left, radius_mm)) {
          found.push_back({m, view, at[view]});
          break;
        }
      }
    }
    return found;
  }

  // The line of sight of a detection, tracker frame.
  ViewRay ViewRayOf(int view, int detection) const {
    const MarkerObservation& m = (view == 0 ? frame_left : frame_right)->markers[detection];
    const CameraModel& camera = view == 0 ? rig.left : rig.right;
    ViewRay ray;
    const Eigen::Vector3d direction_camera = m.normalized.homogeneous().normalized();
    if (view == 0) {
      ray.direction = direction_camera;
    } else {
      ray.origin = right_centre;
      ray.direction = left_from_right_rotation * direction_camera;
    }
    const double sigma_px = m.sigma_px > 0.0 ? m.sigma_px : options.default_sigma_px;
    ray.sigma_rad = sigma_px / camera.focal_px();
    return ray;
  }

  // Markers of the hypothesis left unmatched although both cameras should show them in plain sight.
  // The hypothesis already faces both cameras, so its markers' fronts are turned to them.
  int RefutedMarkers(const ToolModel& model, const Hypothesis& h) const {
    int refuted = 0;
    const double radius_mm = 0.5 * model.definition->marker_diameter_mm;
    for (int m = 0; m < model.marker_count; ++m) {
      if (h.assignment[m] >= 0) continue;
      const Eigen::Vector3d p = h.tracker_from_tool * model.definition->markers[m];
      if (!AbsenceExplained(0, p, radius_mm) && !AbsenceExplained(1, p, radius_mm)) ++refuted;
    }
    return refuted;
  }

  // A hypothesis of `model` with only the markers of `assignment`, refitted and gated as Verify does.
  bool Refit(const ToolModel& model, std::vector<int> assignment, Hypothesis* out) const {
    const int count = static_cast<int>(
        std::count_if(assignment.begin(), assignment.end(), [](int c) { return c >= 0; }));
    if (count < model.min_visible) return false;
    Eigen::Isometry3d pose;
    RigidFitResult fit;
    if (!Fit(model, assignment, &pose, &fit)) return false;
    int k = 0;
    for (int m = 0; m < model.marker_count; ++m)
      if (assignment[m] >= 0 && fit.residuals[k++] > Tolerance(assignment[m])) return false;
    if (fit.rms_mm > options.max_rms_mm) return false;
    return Accept(model, std::move(assignment), pose, fit.rms_mm, count, out);
  }

  // Each hypothesis also without the markers whose detections a complete hypothesis of another tool
  // uses: when a marker of each of two tools falls on one blob in one view (one sphere hides the other
  // there), each tool is still seen without it, and the interpretation needs that choice. Only a
  // complete, unrefuted hypothesis may take markers away: a partial one (a ghost, loose spheres) must
  // not buy its way into the interpretation with another tool's marker.
  void AddReducedHypotheses(std::vector<Hypothesis>* hypotheses) const {
    std::vector<Hypothesis> added;
    auto known = [&](const Hypothesis& r) {
      for (const auto* list : {hypotheses, &added})
        for (const Hypothesis& h : *list)
          if (h.tool == r.tool && h.assignment == r.assignment) return true;
      return false;
    };
    for (const Hypothesis& h : *hypotheses)
      for (const Hypothesis& g : *hypotheses) {
        if (h.tool == g.tool || g.count < models[g.tool].marker_count || g.refuted > 0) continue;
        std::vector<int> assignment = h.assignment;
        bool changed = false;
        for (int& c : assignment) {
          if (c < 0) continue;
          for (int d : g.assignment)
            if (d >= 0 && SharesDetection(candidates[c], candidates[d])) {
              c = -1;
              changed = true;
              break;
            }
        }
        if (!changed) continue;
        Hypothesis reduced;
        if (!Refit(models[h.tool], std::move(assignment), &reduced) || known(reduced)) continue;
        reduced.refuted = RefutedMarkers(models[reduced.tool], reduced);
        reduced.monocular = MonocularMarkers(models[reduced.tool], reduced);
        added.push_back(std::move(reduced));
      }
    for (Hypothesis& h : added) hypotheses->push_back(std::move(h));
  }

  // The same tool in the same pose (every marker within the largest marker tolerance).
  bool SamePose(const Hypothesis& a, const Hypothesis& b) const {
    if (a.tool != b.tool) return false;
    for (const Eigen::Vector3d& marker : models[a.tool].definition->markers)
      if ((a.tracker_from_tool * marker - b.tracker_from_tool * marker).norm() > options.max_marker_tolerance_mm)
        return false;
    return true;
  }

  // ---- Global interpretation ----
  // An interpretation is a set of hypotheses in which every tool appears at most once and every
  // detection explains at most one marker; its score is the sum of the hypotheses' scores. The best
  // interpretation is found exactly (maximum-weight independent set of the conflict graph, by branch
  // and bound, per connected component). A hypothesis is reported only when every best interpretation
  // contains it, i.e. leaving it out costs score: when two explanations of the same detections are as
  // good, neither is reported ("when unsure, not visible").
  bool Conflict(const Hypothesis& a, const Hypothesis& b) const {
    if (a.tool == b.tool) return true;
    for (int ca : a.assignment) {
      if (ca < 0) continue;
      for (int cb : b.assignment)
        if (cb >= 0 && SharesDetection(candidates[ca], candidates[cb])) return true;
    }
    return false;
  }

  // Best total score over conflict-free subsets of `members` (indices into scores / conflicts, best
  // score first), leaving out those in `excluded` (a bit mask). Returns -1 when the search exceeds its
  // budget.
  static int BestInterpretation(const std::vector<int>& scores, const std::vector<std::uint64_t>& conflicts,
                                std::uint64_t excluded, std::uint64_t* best_set) {
    const int n = static_cast<int>(scores.size());
    std::vector<int> suffix(n + 1, 0);  // sum of scores from i on: the bound
    for (int i = n - 1; i >= 0; --i) suffix[i] = suffix[i + 1] + scores[i];
    int best = 0;
    std::uint64_t best_chosen = 0;
    long budget = 200000;
    bool exhausted = false;
    auto search = [&](auto&& self, int i, int score, std::uint64_t chosen, std::uint64_t blocked) -> void {
      if (--budget < 0) {
        exhausted = true;
        return;
      }
      if (score > best) {
        best = score;
        best_chosen = chosen;
      }
      if (i == n || score + suffix[i] <= best) return;
      const std::uint64_t bit = std::uint64_t{1} << i;
      if (!(excluded & bit) && !(blocked & bit)) self(self, i + 1, score + scores[i], chosen | bit, blocked | conflicts[i]);
      self(self, i + 1, score, chosen, blocked);
    };
    search(search, 0, 0, 0, 0);
    if (exhausted) return -1;
    if (best_set) *best_set = best_chosen;
    return best;
  }

  // Indices of the hypotheses to report, by tool.
  std::vector<int> CertainHypotheses(const std::vector<Hypothesis>& hypotheses) const {
    const int n = static_cast<int>(hypotheses.size());
    std::vector<std::vector<int>> adjacent(n);
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j)
        if (Conflict(hypotheses[i], hypotheses[j])) {
          adjacent[i].push_back(j);
          adjacent[j].push_back(i);
        }
    std::vector<int> reported;
    std::vector<bool> visited(n, false);
    std::vector<int> position(n, -1);  // index of a hypothesis in its (sorted) component
    for (int start = 0; start < n; ++start) {
      if (visited[start]) continue;
      std::vector<int> component = {start};
      visited[start] = true;
      for (std::size_t k = 0; k < component.size(); ++k)
        for (int j : adjacent[component[k]])
          if (!visited[j]) {
            visited[j] = true;
            component.push_back(j);
          }
      // Too large to search exactly (never seen in practice): unsure, so nothing of it is reported.
      if (component.size() > 64) continue;
      std::sort(component.begin(), component.end(),
                [&](int a, int b) { return hypotheses[a].score() > hypotheses[b].score(); });
      const int m = static_cast<int>(component.size());
      std::vector<int> scores(m);
      std::vector<std::uint64_t> conflicts(m, 0);
      for (int a = 0; a < m; ++a) position[component[a]] = a;
      for (int a = 0; a < m; ++a) {
        scores[a] = hypotheses[component[a]].score();
        for (int j : adjacent[component[a]]) conflicts[a] |= std::uint64_t{1} << position[j];
      }
      std::uint64_t best_set = 0;
      const int best = BestInterpretation(scores, conflicts, 0, &best_set);
      if (best < 0) continue;
      // Certainty is judged per tool pose: leaving out every hypothesis of this tool in this pose
      // (the same markers with or without a contested one) must cost score.
      std::vector<std::uint64_t> same_pose(m, 0);
      for (int a = 0; a < m; ++a)
        for (int b = 0; b < m; ++b)
          if (SamePose(hypotheses[component[a]], hypotheses[component[b]])) same_pose[a] |= std::uint64_t{1} << b;
      std::vector<int> certain;
      for (int a = 0; a < m; ++a) {
        if (!(best_set & (std::uint64_t{1} << a))) continue;
        const int without = BestInterpretation(scores, conflicts, same_pose[a], nullptr);
        if (without >= 0 && without < best) certain.push_back(a);
      }
      // A detection that another reported tool's pose could also explain belongs to neither: report
      // the best hypothesis of the same pose without it, when there is one.
      for (int a : certain) {
        std::uint64_t contested = 0;
        for (int b : certain)
          if (b != a) contested |= conflicts[a] & same_pose[b];
        int pick = a;
        if (contested) {
          for (int c = 0; c < m; ++c) {
            if (!((same_pose[a] >> c) & 1)) continue;
            bool clear = true;
            for (int b : certain)
              if (b != a && (conflicts[c] & same_pose[b])) clear = false;
            if (clear && (pick == a || scores[c] > scores[pick])) pick = c;
          }
        }
        reported.push_back(component[pick]);
      }
    }
    return reported;
  }

  // The second seeding pass (SeedPass) for the tools not reported; true when it added hypotheses.
  bool CompleteWithMonocular(const std::vector<int>& reported, std::vector<Hypothesis>* hypotheses) const {
    std::vector<bool> tool_reported(models.size(), false);
    std::vector<bool> left_claimed(frame_left->markers.size(), false), right_claimed(frame_right->markers.size(), false);
    for (int i : reported) {
      const Hypothesis& h = (*hypotheses)[i];
      tool_reported[h.tool] = true;
      for (int c : h.assignment)
        if (c >= 0) left_claimed[candidates[c].left] = right_claimed[candidates[c].right] = true;
      for (const MonocularMarker& mono : h.monocular)
        if (mono.has_ray()) (mono.view == 0 ? left_claimed : right_claimed)[mono.detection] = true;
    }
    std::vector<bool> allowed(candidates.size());
    for (std::size_t c = 0; c < candidates.size(); ++c)
      allowed[c] = !left_claimed[candidates[c].left] && !right_claimed[candidates[c].right];
    const std::size_t before = hypotheses->size();
    for (const ToolModel& model : models)
      if (!tool_reported[model.index] && !model.all_triples.empty())
        Hypothesize(model, {&model.all_triples, true, &allowed}, hypotheses);
    // Three markers fix little: any contradiction and the hypothesis goes.
    hypotheses->erase(std::remove_if(hypotheses->begin() + before, hypotheses->end(),
                                     [&](const Hypothesis& h) { return RefutedMarkers(models[h.tool], h) > 0; }),
                      hypotheses->end());
    return hypotheses->size() > before;
  }

  FrameMatches Recognize(const ViewDetections& left, const ViewDetections& right) {
    BuildFrameState(left, right);
    frame_left = &left;
    frame_right = &right;
    std::vector<Hypothesis> hypotheses;
    for (const ToolModel& model : models) Hypothesize(model, {&model.base_triples}, &hypotheses);

    left_claims.assign(left.markers.size(), {});
    right_claims.assign(right.markers.size(), {});
    for (const Hypothesis& h : hypotheses)
      for (int c : h.assignment)
        if (c >= 0) {
          left_claims[candidates[c].left].push_back(h.tool);
          right_claims[candidates[c].right].push_back(h.tool);
        }
    for (Hypothesis& h : hypotheses) {
      h.refuted = RefutedMarkers(models[h.tool], h);
      h.monocular = MonocularMarkers(models[h.tool], h);
    }
    AddReducedHypotheses(&hypotheses);

    std::vector<int> reported = CertainHypotheses(hypotheses);
    if (CompleteWithMonocular(reported, &hypotheses)) reported = CertainHypotheses(hypotheses);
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
    result.stray_markers = StrayMarkers(candidates, left_used, right_used);
    return result;
  }
};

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
    model.base_triples = BaseTriples(tool.markers, model.min_visible);
    if (model.min_visible > 3)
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

}  // namespace nir
