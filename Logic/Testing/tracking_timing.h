// Full search against tracking mode (Recognition/tracking_mode.h) on the same synthetic frames, for
// `nirtrack bench`: recognition time per frame, found rate, wrong poses and tip errors against the
// simulator's truth, and how late each mode reports a tool entering the view.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Recognition/tracking_mode.h"
#include "Testing/recognition_timing.h"
#include "Testing/synthetic_detections.h"

namespace nir {

struct ModeFigures {
  TimingSummary recognize;    // ms per frame
  int tool_frames_visible = 0;  // >= the tool's minimum of markers detected in both views
  int found = 0;                // of those, reported (as the tracker poses it) within wrong_pose_mm
  int wrong = 0;                // reported where the truth has no such tool, or beyond wrong_pose_mm
  double tip_rms_mm = 0.0;      // tools with a tip
  double rate() const { return tool_frames_visible ? double(found) / tool_frames_visible : 0.0; }
};

struct ModeComparison {
  ModeFigures full, tracking;
  int frames = 0;
  int full_searches = 0;          // tracking mode's (periodic, first, or on an inconsistency)
  int inconsistencies = 0;
  std::map<std::string, int> reasons;  // of the inconsistencies (TrackingModeCounts::reasons)
  int tools_lost = 0;             // predictions not borne out on guided frames (TrackingModeCounts)
  int frames_differing = 0;       // tracking mode's tools or detections differ from the full search's
  // Of those, frames where the only difference is markers tracking mode matched in both views and the
  // full search did not (TimingCompareMatches in tracking_timing.cc).
  int frames_with_more_markers = 0;
  double tip_rms_between_mm = 0.0;  // tracking's tips against the full search's, frames both report
};

// Runs both modes over `frames` in order (`repeats` times, a fresh tracker each time; times are the
// median over all calls). A reported pose is wrong when its tip (or, without a tip, its farthest
// marker) is more than wrong_pose_mm from the truth.
ModeComparison CompareRecognitionModes(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                                       const std::vector<SyntheticFrame>& frames,
                                       const TrackingModeOptions& options, int repeats = 1,
                                       double wrong_pose_mm = 2.0);

struct CrossingFigures {
  int first_visible = -1;              // truth: first frame with the tool's minimum in both views
  int first_full = -1, first_tracking = -1;       // first frame each mode reports it
  int last_visible = -1, last_full = -1, last_tracking = -1;
  int reported_not_visible_full = 0, reported_not_visible_tracking = 0;
};

// The frames of MakeCrossingFrames: when each mode first and last reports the crossing tool.
CrossingFigures CompareCrossing(const StereoRig& rig, const std::vector<ToolDefinition>& tools, int crossing,
                                const std::vector<SyntheticFrame>& frames, const TrackingModeOptions& options);

}  // namespace nir
