// nirtrack tools --learn --out NAME.json (command_tools_learn.cc): a new tool from the cameras, a
// recorded sequence or the simulated scene (Calibration/tool_learning.h; docs/tools.md).
#pragma once

#include <string>
#include <vector>

#include "Calibration/pivot_calibration.h"

namespace nirtrack {

struct LearnArguments {
  std::string out;
  std::string name;                 // empty: the --out file's stem
  std::string input;                // source flags as serve's
  std::string cameras;
  bool simulate = false;
  std::string scene;
  std::string rig;
  std::vector<std::string> known;   // known tools (files or folders); empty: the source's own
  double target_uncertainty_mm = 0.02;
  double time_limit_s = 120.0;      // of frames offered (their timestamps), 0: none
  int max_frames = 0;               // 0: no limit
  double min_rotation_deg = 20.0;
  double tolerance_mm = 0.5;        // of the ambiguity check
  bool json = false;                // progress and the outcome as JSON Lines on stdout
  // The tip by pivoting: the frames after the learning stopped (--pivot), or another source.
  bool pivot = false;
  std::string pivot_input;          // a sequence folder
  std::string pivot_scene;          // a simulated scene
  double pivot_time_s = 30.0;       // of pivot frames, 0: to the source's end
  // min poses, min rotation, max error (the one-step method); a mean tip-to-pivot distance above
  // 1 mm is refused, so that frames in which the tool did not pivot never give a tip.
  nir::PivotOptions pivot_options = [] {
    nir::PivotOptions o;
    o.max_error_mm = 1.0;
    return o;
  }();
};

// Exit codes as `tools --import`: 0 written and identifiable, 3 written but ambiguous, 1 refused;
// 4 written without a tip (the pivot was refused).
int RunToolLearning(const LearnArguments& args);

}  // namespace nirtrack
