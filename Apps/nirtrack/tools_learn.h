// nirtrack tools --learn --out NAME.json (command_tools_learn.cc): a new tool from the cameras, a
// recorded sequence or the simulated scene (Calibration/tool_learning.h; docs/tools.md).
#pragma once

#include <string>
#include <vector>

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
};

// Exit codes as `tools --import`: 0 written and identifiable, 3 written but ambiguous, 1 refused.
int RunToolLearning(const LearnArguments& args);

}  // namespace nirtrack
