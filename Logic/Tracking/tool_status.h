// Why each tool is or is not tracked, from a latest-pose snapshot: the PLUS ToolStatus the
// OpenIGTLink server sends for it (OK, OUT_OF_VIEW, MISSING; Streaming/tracker_messages.h) and a
// one-line reason for the operator. Used by the Slicer module for its nodes' TransformStatus and
// its tool table; MRML-free so that the rules are tested here.
//   OK          valid: visible in a fresh frame, the producer running;
//   OUT_OF_VIEW the latest (fresh) frame reports the tool, not visible: "<n> of <m> markers located
//               (needs <k>)";
//   MISSING     no frame yet, no frame for longer than stale_after_s (as `serve` sends every tool
//               MISSING when frames stop), or the producer failed or stopped (its message).
#pragma once

#include <string>
#include <vector>

#include "Geometry/tool_definition.h"
#include "Tracking/latest_pose_buffer.h"

namespace nir {

constexpr const char* kToolStatusOk = "OK";
constexpr const char* kToolStatusOutOfView = "OUT_OF_VIEW";
constexpr const char* kToolStatusMissing = "MISSING";

struct ToolTrackingStatus {
  std::string name;
  std::string status;        // kToolStatus*
  bool valid = false;        // status == OK
  double fre_mm = 0.0;       // of the latest pose when visible, else 0
  double tip_error_mm = 0.0; // predicted tip error of the latest pose when visible, else 0
  int markers_seen = 0;      // markers located in the latest report
  int markers_total = 0;     // of the tool's definition (or the report's count without one)
  double visible_rate_hz = 0.0;
  std::string reason;        // empty when valid
};

// One entry per snapshot tool, in snapshot order. `tools` (may be empty) gives marker counts and
// each tool's min_visible_markers for the reason.
std::vector<ToolTrackingStatus> DescribeToolStatus(const PoseSnapshot& snapshot,
                                                   const std::vector<ToolDefinition>& tools,
                                                   double stale_after_s);

}  // namespace nir
