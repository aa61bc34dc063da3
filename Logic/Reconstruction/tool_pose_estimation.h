// Tool pose from a recognized ToolMatch (sec. 2.6 of Wang, Zhong & Zhu 2022, and its robust form):
//  - kRigidFit: least-squares rigid fit of every matched marker (Arun, Huang & Blostein 1987; Kabsch),
//    with per-marker error gating: the worst marker beyond the limit is dropped and the fit repeated
//    while at least the tool's min_visible_markers remain.
//  - kPaperFrame: the paper's eq. (18)-(21): n_x = (A2-A1)/|A2-A1|, n_y = (A4-A1)/|A4-A1|,
//    n_z = n_x x n_y, T = A1, tip = R P_ins + T. Needs markers 0, 1 and 3 (A1, A2, A4). The tip is
//    computed from the raw (not exactly orthonormal) R as printed; the reported matrix is its nearest
//    rotation.
//  - kRigidFit then tests the triangulated markers and the markers seen by one camera only (a
//    ToolMatch marker with a ray) together, dropping the one that disagrees with the others (Baarda's
//    data snooping with studentized residuals: Baarda, "A testing procedure for use in geodetic
//    networks", 1968; Foerstner & Wrobel, "Photogrammetric Computer Vision", 2016, 4.6), and the rays
//    kept refine the fit (ray_constrained_pose.h).
// Then: tip from the tool definition, its predicted error (target_registration_error.h) and gate, FRE,
// and optionally everything re-expressed relative to a reference tool
// (reference_from_tool = tracker_from_reference^-1 * tracker_from_tool).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "Geometry/tool_definition.h"
#include "Geometry/tool_pose.h"
#include "Recognition/tool_match.h"

namespace nir {

enum class PoseMethod { kRigidFit, kPaperFrame };
const char* ToString(PoseMethod method);
// "rigid" or "paper"; throws std::invalid_argument otherwise.
PoseMethod PoseMethodFromString(const std::string& name);

struct PoseOptions {
  PoseMethod method = PoseMethod::kRigidFit;
  // A tool whose fiducial registration error (RMS of the marker residuals) exceeds this is not visible.
  double max_fre_mm = 1.0;
  // Markers whose residual exceeds this are dropped (kRigidFit) or make the tool not visible
  // (kPaperFrame).
  double max_marker_error_mm = 2.0;
  // A tool whose tip's predicted RMS error (target_registration_error.h) exceeds this is not visible:
  // at 0.5 mm a tip more than 2 mm off is a 4-sigma event even along the worst axis. kRigidFit only,
  // and only where the recognizer gives marker covariances. <= 0 disables the gate.
  double max_tip_error_mm = 0.5;
  // Outlier test of the matched markers (kRigidFit, markers with covariances; see
  // DropInconsistentMarkers in the .cc): a marker that does not agree with where the others put it,
  // within the 99.9 % bound of their covariances plus marker_model_sigma_mm for what the covariances
  // leave out (tool manufacture, calibration), is dropped; when that would leave fewer than the tool's
  // min_visible_markers the tool is not visible.
  bool reject_marker_outliers = true;
  double marker_model_sigma_mm = 0.05;
  // Name of a configured tool: when set, every pose, tip, marker and stray marker is reported in that
  // tool's frame, and nothing is visible in a frame where the reference tool is not.
  std::optional<std::string> reference_tool;
};

// Pose of one tool from its match, in the tracker (left camera) frame. Returns a ToolPose with
// visible = false (and the matched markers still listed) when too few markers remain, the fit is
// degenerate, or the gates fail. markers of the result: definition order, nullopt where not matched
// or dropped by the gate.
ToolPose EstimateToolPose(const ToolDefinition& tool, const ToolMatch& match,
                          const PoseOptions& options = {});

// Every configured tool, in configuration order (not visible where there is no match), the stray
// markers, and the reference-tool re-expression. Throws std::invalid_argument if
// options.reference_tool names no configured tool.
TrackedFrame BuildTrackedFrame(const std::vector<ToolDefinition>& tools, const FrameMatches& matches,
                               const PoseOptions& options = {}, const std::string& frame_name = "",
                               double timestamp = 0.0);

}  // namespace nir
