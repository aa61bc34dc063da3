// The default recognizer's working parts (see default_recognizer.h), shared by its four files:
//   default_recognizer.cc     construction, per-frame candidates, the frame's steps in order;
//   tool_hypotheses.cc        seeding, completion and gating of one tool's pose hypotheses;
//   negative_evidence.cc      markers a hypothesis predicts that the images lack, or show in one view;
//   global_interpretation.cc  the best conflict-free set of hypotheses and which of them are certain.
// Not a public interface: included by those files and their tests only.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "Geometry/rigid_fit.h"
#include "Recognition/default_recognizer.h"

namespace nir {
namespace default_recognition {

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
  // With monocular_completion and every triple: both passes at once, the first pass's hypotheses too
  // (guided recognition asks only whether the unexplained detections hold either).
  bool first_pass_too = false;
};

struct MonocularMarker {
  int marker = -1;
  // 0 left, 1 right; -1: detections at the prediction in both views that did not pair into an
  // assigned candidate (one of them is off): evidence for the tie-break, no ray.
  int view = 0;
  int detection = -1;  // index into that view's markers
  bool has_ray() const { return view >= 0; }
};

inline int RayCount(const std::vector<MonocularMarker>& markers) {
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

struct GuidedFrame;  // guided_recognition.cc: this frame's detection index and candidate pairs

// Another tool (or the same one turned) that shares at least three marker positions with a tool:
// other's pose = tracker_from_tool * tool_from_other. Guided recognition checks these, since a full
// search would weigh them against the tracked tool.
struct LookAlike {
  int other = -1;
  Eigen::Isometry3d tool_from_other = Eigen::Isometry3d::Identity();
  std::vector<int> tool_marker;  // per marker of `other`, the tool's marker at its place, or -1
  // In the tool's frame: other's facing (zero when it has none), the centre of its markers and the
  // farthest of them from that centre, mm (for the facing bound, guided_recognition.cc).
  Eigen::Vector3d facing = Eigen::Vector3d::Zero();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double reach_mm = 0.0;
};

inline bool SharesDetection(const StereoCandidate& a, const StereoCandidate& b) {
  return a.left == b.left || a.right == b.right;
}

// Well-conditioned (non-collinear) triples, best conditioned first.
std::vector<std::pair<double, std::array<int, 3>>> ScoredTriples(const std::vector<Eigen::Vector3d>& markers);

// Base triples to seed hypotheses from: a greedy set cover such that every set of min_visible
// markers (the fewest a tool may be seen with) contains a base triple, so any visible subset seeds
// its hypothesis (Chvatal 1979, greedy set cover). Falls back to the best conditioned triples when
// there are too many subsets to enumerate.
std::vector<std::array<int, 3>> BaseTriples(const std::vector<Eigen::Vector3d>& markers, int min_visible);
// The seeds of a 5-DOF tool ("dof": 5): its triples, widest first (at most kMaxBaseTriples).
std::vector<std::array<int, 3>> AxisTriples(const std::vector<Eigen::Vector3d>& markers);

// Best total score over conflict-free subsets of `members` (indices into scores / conflicts, best
// score first), leaving out those in `excluded` (a bit mask). Returns -1 when the search exceeds its
// budget.
int BestInterpretation(const std::vector<int>& scores, const std::vector<std::uint64_t>& conflicts,
                       std::uint64_t excluded, std::uint64_t* best_set);

}  // namespace default_recognition

struct DefaultRecognizer::Impl {
  using ToolModel = default_recognition::ToolModel;
  using SeedPass = default_recognition::SeedPass;
  using MonocularMarker = default_recognition::MonocularMarker;
  using Hypothesis = default_recognition::Hypothesis;
  using LookAlike = default_recognition::LookAlike;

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

  // ---- Frame (default_recognizer.cc) ----
  CandidateOptions FrameCandidateOptions() const;
  void BuildFrameState(const ViewDetections& left, const ViewDetections& right);
  // Per-candidate tolerances and neighbour lists of `candidates`.
  void IndexCandidates();
  // left_claims / right_claims from the hypotheses' markers seen by both cameras.
  void ClaimDetections(const std::vector<Hypothesis>& hypotheses);
  FrameMatches Recognize(const ViewDetections& left, const ViewDetections& right);
  // The reported hypotheses as matches; stray points from stray_pool's pairs of unused detections.
  FrameMatches Report(const std::vector<Hypothesis>& hypotheses, const std::vector<int>& reported,
                      const std::vector<StereoCandidate>& stray_pool) const;

  // ---- Guided recognition (guided_recognition.cc) ----
  std::vector<std::vector<LookAlike>> look_alikes;  // per tool; built on first use
  bool look_alikes_built = false;
  void BuildLookAlikes();
  GuidedRecognition RecognizeGuided(const ViewDetections& left, const ViewDetections& right,
                                    const std::vector<PredictedTool>& predicted, bool allow_lost);
  // The predicted tool's hypothesis from the candidates in its markers' windows; false when it fails.
  bool VerifyPrediction(const PredictedTool& predicted, default_recognition::GuidedFrame& frame, Hypothesis* out);
  // A tool not tracked (tracked: per tool) that the full search would find among the candidates
  // `allowed` (its first pass, or its second against the claims already made), or -1.
  int UntrackedToolAmong(const std::vector<bool>& tracked, const std::vector<bool>& allowed);
  // Hypotheses of the look-alikes of `h` that this frame's candidates could make as good as h.
  void AddLookAlikeHypotheses(const Hypothesis& h, const std::vector<int>& pool,
                              std::vector<Hypothesis>* hypotheses) const;

  // ---- Hypotheses (tool_hypotheses.cc) ----
  bool FacesCameras(const ToolModel& model, const Hypothesis& h) const;
  // Assigns every tool marker to the nearest candidate (among `pool`) within its tolerance, each
  // candidate and each detection at most once, nearest first.
  std::vector<int> Assign(const ToolModel& model, const Eigen::Isometry3d& tracker_from_tool,
                          const std::vector<int>& pool) const;
  // Rigid fit of the assigned markers; false when fewer than 3 or degenerate.
  bool Fit(const ToolModel& model, const std::vector<int>& assignment, Eigen::Isometry3d* tracker_from_tool,
           RigidFitResult* result) const;
  // A hypothesis that passed the fit gates, as `out`; false when it does not face both cameras.
  bool Accept(const ToolModel& model, std::vector<int> assignment, const Eigen::Isometry3d& tracker_from_tool,
              double rms_mm, int count, Hypothesis* out) const;
  // From an initial pose: assigns the markers (among `pool`), fits, assigns and fits again, then drops
  // the worst marker beyond its gate and refits until every residual is within its tolerance. False
  // when fewer than min_matched markers remain or a fit is degenerate.
  bool FitAndGate(const ToolModel& model, const std::vector<int>& pool, int min_matched,
                  Eigen::Isometry3d* tracker_from_tool, std::vector<int>* assignment, RigidFitResult* fit) const;
  // Completes and gates a hypothesis seeded by three candidates. False when it fails a gate.
  bool Verify(const ToolModel& model, const std::array<int, 3>& roles,
              const std::array<int, 3>& seed, const SeedPass& pass, Hypothesis* out) const;
  void Hypothesize(const ToolModel& model, const SeedPass& pass, std::vector<Hypothesis>* hypotheses) const;
  // A hypothesis of `model` with only the markers of `assignment`, refitted and gated as Verify does.
  bool Refit(const ToolModel& model, std::vector<int> assignment, Hypothesis* out) const;
  // Each hypothesis also without the markers whose detections a complete hypothesis of another tool
  // uses: when a marker of each of two tools falls on one blob in one view (one sphere hides the other
  // there), each tool is still seen without it, and the interpretation needs that choice. Only a
  // complete, unrefuted hypothesis may take markers away: a partial one (a ghost, loose spheres) must
  // not buy its way into the interpretation with another tool's marker.
  void AddReducedHypotheses(std::vector<Hypothesis>* hypotheses) const;
  // The second seeding pass (SeedPass) for the tools not reported; true when it added hypotheses.
  bool CompleteWithMonocular(const std::vector<int>& reported, std::vector<Hypothesis>* hypotheses) const;

  // ---- Negative evidence (negative_evidence.cc) ----
  // True when `view` has a reason not to show a sphere at point_left (tracker frame): its image would
  // touch the border or leave the lens's one-to-one region, or it falls on a detection (hidden behind,
  // or merged with, another sphere) or on a region the detector rejected (merged blob, glint, ...).
  bool AbsenceExplained(int view, const Eigen::Vector3d& point_left, double radius_mm) const;
  // The detection of `view` nearest to where point_left (tracker frame) projects, within the epipolar
  // tolerance; -1 when none (or the point does not project into the view).
  int DetectionAt(int view, const Eigen::Vector3d& point_left) const;
  // Unassigned markers of the hypothesis that one view shows where it predicts them (a detection within
  // the epipolar tolerance that no hypothesis of another tool uses as a marker seen by both cameras)
  // while the other view has nothing there and explains why (AbsenceExplained): one sphere hidden
  // behind another, or merged with a glint, in that view. Also, without a ray, those both views show at the prediction
  // but that did not pair into an assigned candidate (one centre pulled off by a touching glint).
  // Breaks ties in the interpretation, where tools that differ in a marker seen by one camera alone,
  // or seen off centre (the paper's B without A3 and C without A3), would otherwise tie.
  std::vector<MonocularMarker> MonocularMarkers(const ToolModel& model, const Hypothesis& h) const;
  // The line of sight of a detection, tracker frame.
  ViewRay ViewRayOf(int view, int detection) const;
  // Markers of the hypothesis left unmatched although both cameras should show them in plain sight.
  // The hypothesis already faces both cameras, so its markers' fronts are turned to them.
  int RefutedMarkers(const ToolModel& model, const Hypothesis& h) const;

  // ---- Global interpretation (global_interpretation.cc) ----
  // The same tool in the same pose (every marker within the largest marker tolerance).
  bool SamePose(const Hypothesis& a, const Hypothesis& b) const;
  bool Conflict(const Hypothesis& a, const Hypothesis& b) const;
  // Indices of the hypotheses to report, by tool.
  std::vector<int> CertainHypotheses(const std::vector<Hypothesis>& hypotheses) const;
};

}  // namespace nir
