// Guided recognition: the tools a tracker saw in the previous frames, their poses predicted for this
// one, verified against this frame's detections before anything is searched (DefaultRecognizer::
// RecognizeGuided; the per-frame state that makes the predictions is tracking_mode.h). Hypothesis
// verification of a predicted pose, as in tracking-by-detection of rigid models (Lowe, "Fitting
// parameterized three-dimensional models to images", PAMI 1991; Grimson 1990, ch. 10 for the checks).
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "Recognition/tool_match.h"

namespace nir {

struct PredictedTool {
  int tool = -1;                                               // index into the configured tools
  Eigen::Isometry3d tracker_from_tool = Eigen::Isometry3d::Identity();  // predicted for this frame
  double window_mm = 12.0;  // how far a marker may lie from its predicted position
  // Fewer markers matched in both views than this: the prediction is not borne out (a marker lost
  // since the last frame can make the tool ambiguous).
  int min_markers = 3;
  // The last pose, verified (with still_window_mm) when the prediction above is not borne out: a tool
  // that stopped or turned back leaves a constant-velocity prediction behind by a whole step.
  std::optional<Eigen::Isometry3d> still_tracker_from_tool;
  double still_window_mm = 12.0;
};

struct GuidedRecognition {
  // False: a prediction failed (unless lost tools are allowed), a look-alike explains the tracked
  // markers as well, two tools claim one detection, or the detections nothing explains hold a
  // hypothesis of an untracked tool. The frame must then be searched fully; `matches` is empty.
  bool consistent = false;
  std::string inconsistency;  // why not, "<reason>: <tool>", for tests and logs
  FrameMatches matches;
  // Per matches.tools entry, the fitted pose.
  std::vector<Eigen::Isometry3d> tracker_from_tool;
  // With lost tools allowed: the predicted tools the frame did not bear out. They were searched for
  // among the detections no verified tool explains, as the tools not tracked are, and not found there.
  std::vector<int> lost;
};

}  // namespace nir
