// Calibration health of the stereo rig, every frame, from what the pipeline already has
// (docs/calibration.md, "Rig health"): the tools of known geometry that were tracked. Three tests,
// each against the noise the markers' own uncertainty predicts plus what the rig file's calibration
// leaves unexplained:
//  - scale: each tracked tool fitted as a similarity (a rigid motion and a scale) by generalized least
//    squares with the markers' triangulation covariances; its scale error against its standard error.
//    A turn of the right camera about its vertical axis moves image points along their epipolar lines
//    (no epipolar test sees it) but makes every triangulated tool too large or too small;
//  - fit: the rigid fit's chi-square (Mahalanobis residuals, 3n - 6 degrees of freedom);
//  - epipolar: the distance (px) of each marker pair assigned to a tracked tool from its epipolar line,
//    against the two centres' uncertainties.
// Over a short window of frames the scale errors are averaged (inverse-variance) into one bias and the
// chi-squares summed; each becomes a normal deviate (the chi-squares by Wilson & Hilferty, "The
// distribution of chi-square", PNAS 17, 1931). The health statistic is the largest of the three, in
// standard deviations. States:
//   UNCHECKED  at start, after Recheck() (a camera reconnected) or a new rig: no tool is valid until a
//              full window of tracked tools has been checked;
//   OK         the statistic within the degraded threshold;
//   DEGRADED   beyond it (worse than noise and calibration explain), tools still valid;
//   BUMPED     beyond the bumped threshold: latched; no tool is valid until Accept() or SetRig().
// The tools the pose gates refused count too (with at least four matched markers): after a bump most
// tools fail those gates, and the few that pass are the least distorted.
// A single frame beyond the degraded threshold on its own also makes that frame's tools not valid, so
// that no pose of a bumped rig is valid while the window fills.
// A fourth test needs no tool: a turn about the baseline (the cameras' horizontal axis) moves every
// marker of the right view off its epipolar line, so that no stereo pair is formed, no tool is found
// and the three tests above get nothing. In frames without tool evidence the signed epipolar offsets
// of all detection pairs within a band are kept over a window; when, over a full window, they gather
// at one offset away from zero, several markers per frame, with almost none left on the line, that
// offset against its noise and the calibration's allowance is the statistic (BUMPED beyond the bumped
// threshold).
// A rig bumped so, or one whose file no longer matches the cameras about that axis, is so found
// BUMPED instead of waiting UNCHECKED or OK with every tool lost.
#pragma once

#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "Detection/marker_observation.h"
#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Geometry/tool_pose.h"
#include "Recognition/tool_match.h"

namespace nir {

enum class RigHealthState { kUnchecked, kOk, kDegraded, kBumped };
const char* ToString(RigHealthState state);

struct RigHealthOptions {
  int window_frames = 20;          // frames with tracked tools the statistic is smoothed over
  // Thresholds as standard normal deviates: 3.29 is exceeded by chance with probability 1e-3 (two-sided),
  // 6.0 with 2e-9 (a false BUMPED less than once in 8 years of 60 Hz frames, per test).
  double degraded_sigma = 3.29;
  double bumped_sigma = 6.0;
  // What the markers' covariances leave out (tool manufacture), added to each marker's covariance;
  // the pose estimation's outlier test allows the same (PoseOptions::marker_model_sigma_mm).
  double marker_model_sigma_mm = 0.05;
  double default_sigma_px = 0.1;   // centre uncertainty of a detection that reports none
  // false: only report the health (tracked frames keep their tools; offline analysis).
  bool enforce = true;
  // Frames without tool evidence: detection pairs within this band (px, right view) of each other's
  // epipolar line are kept for the offset test; the recognizer's own pairing tolerance is far smaller.
  double offset_band_px = 40.0;
  int min_offset_pairs_per_frame = 3;  // markers that must share the offset in each frame, on average
  // DEGRADED: a tool is held back when the window's scale bias puts it further off than this, mm (the
  // pose gate's bound on the predicted tip error, ServeConfig::max_tip_error); 0: never.
  double max_position_error_mm = 0.5;
};

// The offset test over the signed epipolar offsets (px) of the detection pairs of `frames` frames
// without tool evidence: where most pairs gather (the densest interval of +-3 pair sigmas), how many
// pairs are there and how many within the same reach of zero, and that offset as a normal deviate
// against its noise (pair_sigma_px / sqrt(pairs)) and the calibration's allowance (calibration_px).
struct EpipolarOffsetTest {
  double offset_px = 0.0;
  int pairs = 0;
  int on_line = 0;
  double sigma = 0.0;
  // Several markers per frame at one offset away from zero, almost none left on the line.
  bool gathered_off_line = false;
};
EpipolarOffsetTest TestEpipolarOffsets(std::vector<double> offsets_px, int frames, double pair_sigma_px,
                                       double calibration_px, int min_pairs_per_frame);

// One frame's evidence, summed over its tracked tools.
struct RigHealthEvidence {
  int tools = 0;                   // tools that gave evidence
  int markers = 0;                 // markers used
  double scale_weighted_sum = 0.0; // sum of (s - 1) / var(s) over tools
  double scale_information = 0.0;  // sum of 1 / var(s)
  double fit_chi2 = 0.0;
  int fit_dof = 0;
  double epipolar_chi2 = 0.0;
  int epipolar_dof = 0;
  double epipolar_sq_px = 0.0;     // sum of squared epipolar distances, px^2
  double depth_mm_sum = 0.0;       // of the tools' centroids, for the calibration allowance
  double centre_sigma_px_sum = 0.0;// of the markers' centre uncertainties (both views)
  int centre_count = 0;
};

// The evidence of one frame: every tool of `matches` with covariances; of a tool `tracked` reports
// visible, the markers its pose kept (tracked.tools[t].markers present); of one the pose gates refused
// (as most are once the rig is bumped), every matched marker, when at least four are.
RigHealthEvidence MeasureRigHealth(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                                   const FrameMatches& matches, const ViewDetections& left,
                                   const ViewDetections& right, const TrackedFrame& tracked,
                                   const RigHealthOptions& options = {});

struct RigHealthSnapshot {
  RigHealthState state = RigHealthState::kUnchecked;
  double statistic_sigma = 0.0;    // the largest of the three deviates below
  double scale_sigma = 0.0;        // signed: the tools come out too large (+) or too small (-)
  double fit_sigma = 0.0;
  double epipolar_sigma = 0.0;
  double scale_error_ppm = 0.0;    // the window's scale bias, parts per million
  double scale_allowance_ppm = 0.0;// what the calibration leaves unexplained (1 sigma)
  double epipolar_rms_px = 0.0;
  double epipolar_offset_px = 0.0; // frames without tools: where their detection pairs gather (offset test)
  double offset_sigma = 0.0;       // that offset as a normal deviate (0 unless the pairs gathered off the line)
  int window_frames = 0;           // frames with evidence in the window
  bool accepted = false;           // the user accepted the rig after it was found BUMPED
  std::uint64_t frames = 0;        // frames seen
  std::uint64_t generation = 0;    // changes on every change of state
  std::string reason;              // why the state is what it is, one line
  // "rig OK: 1.2 sigma (scale +40 ppm, fit 0.8, epipolar 0.3 sigma, 0.06 px RMS) over 20 frames".
  std::string StatusText() const;
};
nlohmann::json RigHealthToJson(const RigHealthSnapshot& snapshot);

// Thread-safe: Update from the processing thread, the rest from anywhere.
class RigHealthMonitor {
 public:
  RigHealthMonitor(StereoRig rig, std::vector<ToolDefinition> tools, RigHealthOptions options = {});

  // Adds the frame's evidence, updates the state, and unless the rig is trusted (OK, DEGRADED, or
  // accepted) makes every tool of `tracked` not visible with the reason.
  void Update(const FrameMatches& matches, const ViewDetections& left, const ViewDetections& right,
              TrackedFrame* tracked);
  // Forget the evidence and check again (a camera reconnected): UNCHECKED with `why`.
  void Recheck(const std::string& why);
  // The user accepts the rig as it is: tools valid again; the statistic is still reported.
  void Accept();
  // Accept() for a rig found BUMPED and not yet accepted, as a user's command: nullopt when accepted,
  // otherwise why there was nothing to accept (a rig still UNCHECKED is never accepted unchecked).
  std::optional<std::string> AcceptIfBumped();
  // A new (refined) rig file: checked again from scratch.
  void SetRig(StereoRig rig);
  RigHealthSnapshot Snapshot() const;
  StereoRig rig() const;

 private:
  void Evaluate();
  void UpdateOffsetTest();  // when offsets_ changes: Evaluate runs every frame, the offsets change rarely
  void SetState(RigHealthState state, const std::string& reason);
  // Why a visible tool is held back by the scale bias of a DEGRADED rig, or empty.
  std::string HeldBackByScale(const ToolPose& pose) const;

  mutable std::mutex mutex_;
  StereoRig rig_;
  std::vector<ToolDefinition> tools_;
  RigHealthOptions options_;
  std::deque<RigHealthEvidence> window_;
  std::deque<std::vector<double>> offsets_;  // per frame without tool evidence: its pairs' signed offsets, px
  double pair_sigma_px_ = 0.0;               // the latest such frame's mean pair noise
  EpipolarOffsetTest offset_test_;           // of offsets_ as they are
  RigHealthSnapshot snapshot_;
  double frame_sigma_ = 0.0;       // the latest frame's own statistic
};

// The combined statistic of a set of evidence (a window, or one frame), as normal deviates, with the
// calibration allowance of `rig` (rms_reprojection, or the measured centre noise without it).
struct RigHealthDeviates {
  double scale = 0.0, fit = 0.0, epipolar = 0.0, combined = 0.0;
  double scale_error = 0.0, scale_allowance = 0.0, epipolar_rms_px = 0.0;
};
RigHealthDeviates CombineRigHealth(const StereoRig& rig, const std::vector<RigHealthEvidence>& evidence);

// Wilson-Hilferty: the chi-square value x with k degrees of freedom as a standard normal deviate.
double ChiSquareAsNormalDeviate(double x, int k);

}  // namespace nir
