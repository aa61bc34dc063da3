// The paper's recognizer (Wang, Zhong & Zhu 2022, sec. 2.4-2.5), faithfully: per view, every triplet of
// centres is a tool side candidate when the back-projected plane fit leaves a small residual (eq. 9-11,
// t_s = 0.009), sides are classed by the symmetry ratio of their ray angles (eq. 12-13), one symmetric
// and two asymmetric sides sharing end points form a tool, ordered A1..A6 from the image positions of
// A1 and A4 (Fig. 8a), typed by L1/L2 and L3/L4 (Table 3), matched between views by type and order,
// and triangulated with the closed form of eq. (14)-(17). Addition: when a view holds several groups of
// one type, only stereo pairings whose triangulated distances are the tool's are kept. It only knows tools of the paper's layout
// (six markers: A1 the hypotenuse midpoint, A3 and A5 on the legs); other configured tools are never
// reported by it.
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <vector>

#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Recognition/recognizer.h"

namespace nir {

struct PaperRecognizerOptions {
  // Triplet test threshold, eq. (9)-(11), in squared image-plane units; the image plane is at
  // z = f = focal_px * pixel_unit (normalized coordinates times that). The paper does not state the
  // unit. pixel_unit = 4.8e-3 (the MV-CA013-21UM's pixel pitch, default) reads t_s in sensor mm^2 as
  // eq. (9) suggests: 0.009 mm^2 = 390 px^2, loose (20 % of false triplets pass) but tolerant of the
  // paper detector's centre noise. pixel_unit = 1 reads it in px^2: it keeps every true side of
  // accurate centres (0.02 px) and passes 0.07 % of false triplets, but loses a third of the true
  // sides at 0.1 px noise. Measured in docs/recognition.md ("paper-px" selects it).
  double plane_threshold = 0.009;
  double pixel_unit = 4.8e-3;
  double symmetric_min = 0.9, symmetric_max = 1.0;     // eq. (12)
  double asymmetric_min = 0.35, asymmetric_max = 0.58; // eq. (13)
  double epipolar_tolerance_px = 0.0;  // for the stray markers only; <= 0: the rig's tolerance
  // Stereo pairings of same-type groups are kept when every inter-marker distance is the tool's
  // within this (an addition: the paper leaves several same-type groups in a view undefined).
  double distance_tolerance_mm = 3.0;
};

// One view's result, exposed for tests and the threshold study.
struct PaperViewTool {
  char type = '?';                 // 'A', 'B' or 'C'
  std::array<int, 6> markers{};    // detection index of A1..A6
};
struct PaperViewResult {
  int triplets_tested = 0;
  int sides_accepted = 0;          // passed the plane test
  int symmetric_sides = 0, asymmetric_sides = 0;
  std::vector<PaperViewTool> tools;
};

// Sum of squared distances of the three image-plane points {x f, y f, f} to the plane fitted through
// their rays' intersections with z = 0.5 f and z = 4 f: the paper's S_{i=012}, in units of f squared.
double PaperPlaneResidual(const std::array<Eigen::Vector2d, 3>& normalized, double focal);
// Type of a tool definition of the paper's layout from its 3-D markers ('A', 'B', 'C'), '?' otherwise.
char PaperToolType(const ToolDefinition& tool);

class PaperRecognizer : public Recognizer {
 public:
  PaperRecognizer(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                  PaperRecognizerOptions options = {});
  ~PaperRecognizer() override;
  FrameMatches Recognize(const ViewDetections& left, const ViewDetections& right) override;
  std::string name() const override { return "paper"; }
  // Recognition in one view (left: true uses the left camera's focal length).
  PaperViewResult RecognizeView(const ViewDetections& view, bool left) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nir
