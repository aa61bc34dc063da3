// Guided recognition for the default recognizer (guided_recognition.h, default_recognizer_impl.h):
// each predicted tool is verified from the detections in windows around its predicted markers
// (matched, fitted and gated as a seeded hypothesis is), then weighed against the hypotheses a full
// search could set against it: its look-alikes (other tools, or itself turned, sharing three or more
// marker positions; precomputed once like the entries of a geometric hash table, Lamdan & Wolfson,
// "Geometric hashing", ICCV 1988) and, for the tools not tracked, hypotheses among the detections no
// tracked tool explains. Anything but the tracked tools being certain is an inconsistency, and the
// caller searches the frame fully.
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <tuple>

#include "Recognition/default_recognizer_impl.h"

namespace nir {
namespace default_recognition {

// This frame's detections sorted by column, for window queries, and the candidates made so far by pair.
struct GuidedFrame {
  std::array<std::vector<std::pair<double, int>>, 2> by_column;
  std::map<std::pair<int, int>, int> candidate_of_pair;  // -1: the pair makes no candidate
  CandidateOptions candidate_options;
};

}  // namespace default_recognition

using namespace default_recognition;

namespace {

// Detections of one view within radius_px of pixel.
std::vector<int> GuidedDetectionsNear(const std::vector<std::pair<double, int>>& by_column,
                                      const std::vector<MarkerObservation>& markers,
                                      const Eigen::Vector2d& pixel, double radius_px) {
  std::vector<int> near;
  auto it = std::lower_bound(by_column.begin(), by_column.end(), std::make_pair(pixel.x() - radius_px, -1));
  for (; it != by_column.end() && it->first <= pixel.x() + radius_px; ++it)
    if ((markers[it->second].pixel - pixel).squaredNorm() <= radius_px * radius_px) near.push_back(it->second);
  return near;
}

// A candidate's marker tolerance, as IndexCandidates sets it.
double GuidedTolerance(const DefaultRecognizerOptions& options, double sigma_mm) {
  return std::clamp(options.gate_sigmas * sigma_mm, options.min_marker_tolerance_mm, options.max_marker_tolerance_mm);
}

int GuidedCountAssigned(const std::vector<int>& assignment) {
  return static_cast<int>(std::count_if(assignment.begin(), assignment.end(), [](int c) { return c >= 0; }));
}

// As the full search's second pass keeps a hypothesis with fewer than the tool's minimum of markers in
// both views (tool_hypotheses.cc, Verify and CompleteWithMonocular): markers seen by one camera make
// up the minimum and none is refuted. `h` has its refuted and monocular markers counted.
bool CompleteEnough(const ToolModel& model, const Hypothesis& h) {
  return h.count >= model.min_visible || (h.refuted == 0 && h.count + RayCount(h.monocular) >= model.min_visible);
}

// True when the look-alike, placed by the tool's pose tracker_from_tool, cannot pass FacesCameras
// however its fit moves it: its facing misses a camera (at `cameras`) by more than the facing limit
// (whose cosine and sine are given) plus 10 degrees for the turn of the refit plus the widest angle its
// markers, moved by up to tolerance_mm, subtend from that camera. Saves fitting a look-alike turned
// away (the paper's B on A: A turned over). Angles compared by their cosines (all within [0, pi]).
bool CannotFaceCameras(const LookAlike& look_alike, const Eigen::Isometry3d& tracker_from_tool,
                       const std::array<Eigen::Vector3d, 2>& cameras, double limit_cos, double limit_sin,
                       double tolerance_mm) {
  if (look_alike.facing.isZero()) return false;
  const Eigen::Vector3d facing = tracker_from_tool.linear() * look_alike.facing;
  const Eigen::Vector3d centre = tracker_from_tool * look_alike.centre;
  const double reach = look_alike.reach_mm + tolerance_mm;
  for (const Eigen::Vector3d& camera : cameras) {
    const Eigen::Vector3d to_camera = camera - centre;
    const double distance = to_camera.norm();
    if (!(distance > reach)) return false;  // too near to bound
    // cos(limit + asin(q)), q = reach / distance; the sum beyond pi bounds nothing.
    const double q = reach / distance, root = std::sqrt(1.0 - q * q);
    if (limit_sin * root + limit_cos * q < 0.0) return false;  // sin(limit + asin q) < 0: beyond pi
    if (facing.dot(to_camera) / distance < limit_cos * root - limit_sin * q) return true;
  }
  return false;
}

}  // namespace

void DefaultRecognizer::Impl::BuildLookAlikes() {
  const double tol = options.max_marker_tolerance_mm;
  look_alikes.assign(models.size(), {});
  for (const ToolModel& tool : models)
    for (const ToolModel& other : models) {
      const auto& x = tool.definition->markers;
      const auto& y = other.definition->markers;
      std::vector<LookAlike>& found = look_alikes[tool.index];
      for (const auto& scored : ScoredTriples(y)) {
        const auto [a, b, c] = scored.second;
        for (int p = 0; p < tool.marker_count; ++p)
          for (int q = 0; q < tool.marker_count; ++q) {
            if (q == p || std::abs(tool.distance(p, q) - other.distance(a, b)) > 2.0 * tol) continue;
            for (int r = 0; r < tool.marker_count; ++r) {
              if (r == p || r == q || std::abs(tool.distance(p, r) - other.distance(a, c)) > 2.0 * tol ||
                  std::abs(tool.distance(q, r) - other.distance(b, c)) > 2.0 * tol)
                continue;
              const auto fit = TryFitRigidTriangle({y[a], y[b], y[c]}, {x[p], x[q], x[r]});
              if (!fit) continue;
              LookAlike look_alike{other.index, fit->target_from_source, std::vector<int>(other.marker_count, -1)};
              int shared = 0;
              bool identity = other.index == tool.index;
              for (int k = 0; k < other.marker_count; ++k) {
                const Eigen::Vector3d at = look_alike.tool_from_other * y[k];
                for (int m = 0; m < tool.marker_count; ++m)
                  if ((x[m] - at).norm() <= tol) look_alike.tool_marker[k] = m;
                shared += look_alike.tool_marker[k] >= 0;
                identity = identity && look_alike.tool_marker[k] == k;
              }
              if (shared < 3 || identity) continue;
              if (other.definition->facing) look_alike.facing = look_alike.tool_from_other.linear() * other.definition->facing->normalized();
              for (const Eigen::Vector3d& marker : y) look_alike.centre += look_alike.tool_from_other * marker;
              look_alike.centre /= static_cast<double>(y.size());
              for (const Eigen::Vector3d& marker : y)
                look_alike.reach_mm = std::max(look_alike.reach_mm, (look_alike.tool_from_other * marker - look_alike.centre).norm());
              const bool known = std::any_of(found.begin(), found.end(), [&](const LookAlike& f) {
                if (f.other != other.index) return false;
                for (const Eigen::Vector3d& marker : y)
                  if ((f.tool_from_other * marker - look_alike.tool_from_other * marker).norm() > tol) return false;
                return true;
              });
              if (!known) found.push_back(std::move(look_alike));
            }
          }
      }
    }
  look_alikes_built = true;
}

bool DefaultRecognizer::Impl::VerifyPrediction(const PredictedTool& predicted, GuidedFrame& frame, Hypothesis* out) {
  const ToolModel& model = models[predicted.tool];
  const Eigen::Isometry3d& predicted_pose = predicted.tracker_from_tool;
  std::vector<int> pool;
  std::vector<std::tuple<double, int, int>> near;  // (distance to the prediction, marker, candidate)
  for (int m = 0; m < model.marker_count; ++m) {
    const Eigen::Vector3d point = predicted_pose * model.definition->markers[m];
    std::array<std::vector<int>, 2> in_window;
    for (int view = 0; view < 2; ++view) {
      const Eigen::Vector3d in_camera = view == 0 ? point : rig.right_from_left * point;
      const CameraModel& camera = view == 0 ? rig.left : rig.right;
      if (in_camera.z() <= 0.0) break;
      const auto pixel = camera.Project(in_camera, -camera.focal_px() * predicted.window_mm / in_camera.z());
      if (!pixel) break;
      in_window[view] = GuidedDetectionsNear(frame.by_column[view], (view == 0 ? frame_left : frame_right)->markers,
                                             *pixel, camera.focal_px() * predicted.window_mm / in_camera.z() + 1.0);
    }
    for (int l : in_window[0])
      for (int r : in_window[1]) {
        auto [it, inserted] = frame.candidate_of_pair.try_emplace({l, r}, -1);
        if (inserted) {
          CandidateOptions without_covariance = frame.candidate_options;  // for the reported ones only, below
          without_covariance.covariance = false;
          if (auto candidate = MakeStereoCandidate(rig, *frame_left, *frame_right, l, r, without_covariance)) {
            it->second = static_cast<int>(candidates.size());
            candidates.push_back(*candidate);
            tolerance.push_back(GuidedTolerance(options, candidate->sigma_mm));
          }
        }
        const int c = it->second;
        if (c < 0) continue;
        if (std::find(pool.begin(), pool.end(), c) == pool.end()) pool.push_back(c);
        const double d = (candidates[c].point - point).norm();
        if (d <= predicted.window_mm) near.push_back({d, m, c});
      }
  }
  // The nearest candidate per marker, a detection at most once, for the first fit.
  std::sort(near.begin(), near.end());
  std::vector<int> assignment(model.marker_count, -1);
  std::vector<int> taken;
  for (const auto& entry : near) {
    const int m = std::get<1>(entry), c = std::get<2>(entry);
    if (assignment[m] >= 0) continue;
    if (std::any_of(taken.begin(), taken.end(), [&](int t) { return SharesDetection(candidates[t], candidates[c]); }))
      continue;
    assignment[m] = c;
    taken.push_back(c);
  }
  // A tool the full search completes with markers seen by one camera (its second pass, SeedPass) is
  // verified as that pass accepts it: three markers in both views here, the rest in RecognizeGuided.
  const int min_matched = model.all_triples.empty() ? model.min_visible : 3;
  if (GuidedCountAssigned(assignment) < std::max(min_matched, predicted.min_markers)) return false;
  Eigen::Isometry3d tracker_from_tool;
  RigidFitResult fit;
  if (!Fit(model, assignment, &tracker_from_tool, &fit)) return false;
  if (!FitAndGate(model, pool, min_matched, &tracker_from_tool, &assignment, &fit)) return false;
  if (GuidedCountAssigned(assignment) < model.min_visible) {
    // The nearest candidates may have held a wrong one (a stray's pairing) that the gate dropped: from
    // the pose of the markers kept, the marker may find its own, as a seed of those markers would.
    Eigen::Isometry3d again = tracker_from_tool;
    std::vector<int> reassigned;
    RigidFitResult refit;
    if (FitAndGate(model, pool, model.min_visible, &again, &reassigned, &refit)) {
      tracker_from_tool = again;
      assignment = std::move(reassigned);
      fit = std::move(refit);
    }
  }
  const int count = GuidedCountAssigned(assignment);
  if (count < predicted.min_markers || fit.rms_mm > options.max_rms_mm) return false;
  // Below the minimum, the markers in both views must hold a triple the second pass seeds from: three
  // nearly in a line leave the turn about that line to the prediction.
  if (count < model.min_visible &&
      std::none_of(model.all_triples.begin(), model.all_triples.end(), [&](const std::array<int, 3>& triple) {
        return assignment[triple[0]] >= 0 && assignment[triple[1]] >= 0 && assignment[triple[2]] >= 0;
      }))
    return false;
  return Accept(model, std::move(assignment), tracker_from_tool, fit.rms_mm, count, out);
}

int DefaultRecognizer::Impl::UntrackedToolAmong(const std::vector<bool>& tracked, const std::vector<bool>& allowed) {
  // As the full search's first pass would find one there, and as its second pass would: three
  // markers in both views, made up with markers seen by one camera (CompleteWithMonocular), against the
  // tracked tools' claims. When every well-conditioned triple is a seed (the base triples among them),
  // one pass over them seeds both.
  std::vector<Hypothesis> untracked;
  for (const ToolModel& model : models) {
    if (tracked[model.index]) continue;
    if (!model.all_triples.empty() && model.all_triples.size() < static_cast<std::size_t>(kMaxBaseTriples)) {
      Hypothesize(model, {&model.all_triples, true, &allowed, /*first_pass_too=*/true}, &untracked);
      continue;
    }
    Hypothesize(model, {&model.base_triples, false, &allowed}, &untracked);
    if (!model.all_triples.empty()) Hypothesize(model, {&model.all_triples, true, &allowed}, &untracked);
  }
  for (const Hypothesis& h : untracked)
    if (h.count >= models[h.tool].min_visible || RefutedMarkers(models[h.tool], h) == 0) return h.tool;
  return -1;
}

void DefaultRecognizer::Impl::AddLookAlikeHypotheses(const Hypothesis& h, const std::vector<int>& pool,
                                                     std::vector<Hypothesis>* hypotheses) const {
  const double tol = options.max_marker_tolerance_mm;
  // h completed with markers seen by one camera: so may its look-alikes be, as in the full search's
  // second pass, which weighs them against h.
  const bool completed = h.count < models[h.tool].min_visible;
  // The facing limit widened by 10 degrees for a refit's turn (CannotFaceCameras).
  const double limit = std::acos(std::clamp(min_facing_cos, -1.0, 1.0)) + 10.0 * M_PI / 180.0;
  const double limit_cos = std::cos(limit), limit_sin = std::sin(limit);
  for (const LookAlike& look_alike : look_alikes[h.tool]) {
    const ToolModel& other = models[look_alike.other];
    if (CannotFaceCameras(look_alike, h.tracker_from_tool, {Eigen::Vector3d::Zero(), right_centre}, limit_cos, limit_sin, tol))
      continue;
    const int min_matched = completed && !other.all_triples.empty() ? 3 : other.min_visible;
    // Weaker by more than a marker, it cannot tie with h in any interpretation of these two.
    const int needed = std::max(min_matched, h.count - 1);
    // The most markers it could match: those at h's matched markers and those with a candidate near
    // (counted until the outcome is known).
    int possible = 0, open = 0;
    for (int k = 0; k < other.marker_count; ++k) {
      const int at = look_alike.tool_marker[k];
      (at >= 0 && h.assignment[at] >= 0 ? possible : open) += 1;
    }
    Eigen::Isometry3d pose = h.tracker_from_tool * look_alike.tool_from_other;
    const double tol_sq = tol * tol;
    for (int k = 0; k < other.marker_count && possible < needed && possible + open >= needed; ++k) {
      const int at = look_alike.tool_marker[k];
      if (at >= 0 && h.assignment[at] >= 0) continue;
      --open;
      const Eigen::Vector3d point = pose * other.definition->markers[k];
      possible += std::any_of(pool.begin(), pool.end(), [&](int c) { return (candidates[c].point - point).squaredNorm() <= tol_sq; });
    }
    if (possible < needed) continue;
    std::vector<int> assignment;
    RigidFitResult fit;
    if (!FitAndGate(other, pool, min_matched, &pose, &assignment, &fit) || fit.rms_mm > options.max_rms_mm) continue;
    Hypothesis hypothesis;
    const int count = GuidedCountAssigned(assignment);
    if (!Accept(other, std::move(assignment), pose, fit.rms_mm, count, &hypothesis)) continue;
    hypothesis.refuted = RefutedMarkers(other, hypothesis);
    hypothesis.monocular = MonocularMarkers(other, hypothesis);
    if (!CompleteEnough(other, hypothesis)) continue;
    hypotheses->push_back(std::move(hypothesis));
  }
}

GuidedRecognition DefaultRecognizer::Impl::RecognizeGuided(const ViewDetections& left, const ViewDetections& right,
                                                           const std::vector<PredictedTool>& predicted, bool allow_lost) {
  if (!look_alikes_built) BuildLookAlikes();
  GuidedRecognition result;
  auto inconsistent = [&](std::string why) {
    result.consistent = false;
    result.inconsistency = std::move(why);
    return result;
  };
  frame_left = &left;
  frame_right = &right;
  GuidedFrame frame;
  frame.candidate_options = FrameCandidateOptions();
  monocular_tolerance_px = frame.candidate_options.epipolar_tolerance_px;
  for (int view = 0; view < 2; ++view) {
    const auto& markers = (view == 0 ? left : right).markers;
    for (int d = 0; d < static_cast<int>(markers.size()); ++d) frame.by_column[view].push_back({markers[d].pixel.x(), d});
    std::sort(frame.by_column[view].begin(), frame.by_column[view].end());
  }
  candidates.clear();
  tolerance.clear();

  // 1. Each prediction, verified as a seeded hypothesis is.
  std::vector<Hypothesis> hypotheses;
  std::vector<bool> tracked(models.size(), false), seen(models.size(), false);
  for (const PredictedTool& p : predicted) {
    if (p.tool < 0 || p.tool >= static_cast<int>(models.size()) || seen[p.tool])
      return inconsistent("bad prediction: an unknown or repeated tool");
    seen[p.tool] = true;
    Hypothesis h;
    const auto still = [&] {
      PredictedTool at_rest = p;
      at_rest.tracker_from_tool = *p.still_tracker_from_tool;
      at_rest.window_mm = p.still_window_mm;
      return at_rest;
    };
    if (!VerifyPrediction(p, frame, &h) && !(p.still_tracker_from_tool && VerifyPrediction(still(), frame, &h))) {
      if (!allow_lost) return inconsistent("not where predicted: " + tools[p.tool].name);
      // Searched for in step 2 with the tools not tracked: found there, it is an inconsistency.
      result.lost.push_back(p.tool);
      continue;
    }
    tracked[p.tool] = true;
    hypotheses.push_back(std::move(h));
  }
  const int tracked_count = static_cast<int>(hypotheses.size());

  // 2. The detections nothing explains yet: their candidates (strays, or a tool entering the view).
  std::vector<bool> left_free(left.markers.size(), true), right_free(right.markers.size(), true);
  for (const Hypothesis& h : hypotheses)
    for (int c : h.assignment)
      if (c >= 0) left_free[candidates[c].left] = right_free[candidates[c].right] = false;
  CandidateOptions residual_options = frame.candidate_options;
  residual_options.covariance = false;  // stray points only; a tool found among them means a full search
  const std::vector<StereoCandidate> residual = FindStereoCandidates(rig, left, right, residual_options, &left_free, &right_free);
  const int first_residual = static_cast<int>(candidates.size());
  candidates.insert(candidates.end(), residual.begin(), residual.end());
  if (std::all_of(tracked.begin(), tracked.end(), [](bool t) { return t; })) {
    // Nothing to seed: the tolerances only (IndexCandidates' first half; its neighbour lists cost
    // the square of the candidates).
    for (std::size_t c = first_residual; c < candidates.size(); ++c)
      tolerance.push_back(GuidedTolerance(options, candidates[c].sigma_mm));
    neighbours.assign(candidates.size(), {});
  } else {
    IndexCandidates();
  }
  std::vector<bool> allowed(candidates.size(), false);
  std::fill(allowed.begin() + first_residual, allowed.end(), true);
  ClaimDetections(hypotheses);
  if (const int found = UntrackedToolAmong(tracked, allowed); found >= 0)
    return inconsistent("a tool among the unexplained detections: " + tools[found].name);

  // 3. Negative evidence and markers seen by one camera, as in the full search; a tracked tool must
  // not be contradicted.
  for (Hypothesis& h : hypotheses) {
    h.refuted = RefutedMarkers(models[h.tool], h);
    if (h.refuted > 0) return inconsistent("a marker missing in plain sight: " + tools[h.tool].name);
    h.monocular = MonocularMarkers(models[h.tool], h);
    if (!CompleteEnough(models[h.tool], h)) return inconsistent("too few markers: " + tools[h.tool].name);
  }

  // 4. The tracked tools must be certain against their look-alikes, and not share detections. A
  // look-alike's markers lie within the tool's extent of its matched markers.
  std::vector<Hypothesis> look_alike_hypotheses;
  for (int i = 0; i < tracked_count; ++i) {
    const Hypothesis& h = hypotheses[i];
    const int first = *std::find_if(h.assignment.begin(), h.assignment.end(), [](int c) { return c >= 0; });
    std::vector<int> pool;
    for (int c = 0; c < static_cast<int>(candidates.size()); ++c)
      if ((candidates[c].point - candidates[first].point).squaredNorm() <= neighbour_radius_mm * neighbour_radius_mm)
        pool.push_back(c);
    AddLookAlikeHypotheses(h, pool, &look_alike_hypotheses);
  }
  for (Hypothesis& h : look_alike_hypotheses) hypotheses.push_back(std::move(h));
  std::vector<int> reported = CertainHypotheses(hypotheses);
  std::sort(reported.begin(), reported.end());
  for (int i = 0; i < tracked_count; ++i)
    if (i >= static_cast<int>(reported.size()) || reported[i] != i)
      return inconsistent("not certain against a look-alike: " + tools[hypotheses[i].tool].name);
  if (static_cast<int>(reported.size()) != tracked_count) return inconsistent("a look-alike reported: too");

  result.consistent = true;
  for (int i = 0; i < tracked_count; ++i)
    for (int c : hypotheses[i].assignment)
      if (c >= 0) {
        const MarkerObservation& l = left.markers[candidates[c].left];
        const MarkerObservation& r = right.markers[candidates[c].right];
        const double fallback = options.default_sigma_px;
        candidates[c].covariance = TriangulationCovariance(rig, candidates[c].point, l.sigma_px > 0.0 ? l.sigma_px : fallback,
                                                           r.sigma_px > 0.0 ? r.sigma_px : fallback);
      }
  result.matches = Report(hypotheses, reported, residual);
  for (const ToolMatch& match : result.matches.tools)
    for (int i = 0; i < tracked_count; ++i)
      if (hypotheses[i].tool == match.tool) result.tracker_from_tool.push_back(hypotheses[i].tracker_from_tool);
  return result;
}

}  // namespace nir
