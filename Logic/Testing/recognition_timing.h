// Recognition timing on synthetic detections (Testing/synthetic_detections.h), for `nirtrack bench`
// and the benchmarks: the paper's Table 4 protocol (1, 2, 3 tools with 4 loose interfering spheres)
// and beyond (10, 25 tools). The same frames are given to every recognizer.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Recognition/recognizer.h"
#include "Testing/synthetic_detections.h"

namespace nir {

// `count` tools: the paper's A, B, C first, then generated distinct six-marker tools (planar plate,
// facing +z, markers at least 20 mm apart; seeded, so always the same set). Names "ToolA"... "Gen07".
std::vector<ToolDefinition> TimingTools(int count);

struct TimingFrameOptions {
  int frames = 50;
  int loose_spheres = 4;
  int glints_per_view = 0;
  double noise_px = 0.02;
  double min_depth_mm = 1200.0, max_depth_mm = 1800.0;
  double max_angle_deg = 50.0;
  std::uint32_t seed = 1;
};

// Frames with every tool placed at random facing the rig (no two tools' images within 30 px; the
// depth range widens when the tools do not fit), plus loose spheres inside the working volume.
std::vector<SyntheticFrame> MakeTimingFrames(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                                             const TimingFrameOptions& options);

struct TimingSummary {
  double median_ms = 0.0, p90_ms = 0.0, mean_ms = 0.0, max_ms = 0.0;
  int samples = 0;
  double tools_found_per_frame = 0.0;  // mean number of tools reported
};

// Calls recognizer.Recognize on every frame `repetitions` times (steady_clock, per call).
TimingSummary TimeRecognizer(Recognizer& recognizer, const std::vector<SyntheticFrame>& frames,
                             int repetitions = 1);

// Median / p90 / mean / max of samples in ms.
TimingSummary Summarize(std::vector<double> samples_ms);

}  // namespace nir
