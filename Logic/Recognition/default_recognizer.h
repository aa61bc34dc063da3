// The default recognizer: any rigid tools (3-20 markers, planar or not, up to 25 at once) among loose
// spheres and ghosts. Pairs detections by the epipolar constraint, triangulates every candidate, and
// finds tools by geometry: distance signatures of marker triples, a rigid fit per hypothesis (Arun et al.
// 1987), completion with the other markers, gating on residuals, the facing side, negative evidence (a
// marker predicted in plain sight of both cameras but absent counts against its hypothesis), markers
// seen by one camera only (they break ties and go to the pose as rays), and the best global
// interpretation, in which every tool is in one place and a detection explains at most one marker; a
// tool is reported only when every best interpretation holds it (the "when unsure, not visible" rule).
// Tools not reported are searched again with three markers in both views completed by one-view ones.
// The approach is the classic geometric hashing / interpretation-tree idea of Grimson & Lozano-Perez
// (1987) restricted to rigid point sets, as used by optical trackers (e.g. the NDI Polaris tool files).
#pragma once

#include <memory>
#include <vector>

#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Recognition/guided_recognition.h"
#include "Recognition/recognizer.h"
#include "Recognition/stereo_candidates.h"

namespace nir {

struct DefaultRecognizerOptions {
  // Epipolar tolerance; <= 0 takes the rig's StereoRig::epipolar_tolerance_px().
  double epipolar_tolerance_px = 0.0;
  double min_depth_mm = 200.0;
  double max_depth_mm = 6000.0;
  double default_sigma_px = 0.1;     // centre uncertainty when a detection reports none
  // Per-marker gate: gate_sigmas * the candidate's depth sigma, clamped to [min, max].
  double gate_sigmas = 4.0;
  double min_marker_tolerance_mm = 0.5;
  double max_marker_tolerance_mm = 3.0;
  double max_rms_mm = 1.0;           // fit residual gate (FRE)
  // Markers are visible only from their facing side: the tool's facing direction must point at both
  // cameras within this angle (tools without "facing" skip the test).
  double max_facing_angle_deg = 80.0;
};

class DefaultRecognizer : public Recognizer {
 public:
  DefaultRecognizer(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                    DefaultRecognizerOptions options = {});
  ~DefaultRecognizer() override;
  FrameMatches Recognize(const ViewDetections& left, const ViewDetections& right) override;
  std::string name() const override { return "default"; }
  // Verifies the predicted tools and searches only the detections none of them explains
  // (guided_recognition.h). Reports exactly what a full search would when consistent. allow_lost: a
  // prediction the frame does not bear out is not an inconsistency; that tool is searched for among
  // the unexplained detections with the tools not tracked (for detections of the whole image only).
  GuidedRecognition RecognizeGuided(const ViewDetections& left, const ViewDetections& right,
                                    const std::vector<PredictedTool>& predicted, bool allow_lost = false);
  const std::vector<ToolDefinition>& tools() const;
  // Where the detections that decide a tracked tool's verification lie, in the tool's frame: its own
  // markers and the markers of each look-alike placed on it (RecognizeGuided weighs detections near
  // these only, besides those nothing explains). A look-alike's refitted pose moves its markers by
  // at most evidence_margin_mm() from these points.
  std::vector<Eigen::Vector3d> EvidencePoints(int tool);
  double evidence_margin_mm() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nir
