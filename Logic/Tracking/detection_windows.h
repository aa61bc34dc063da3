// Where tracking mode detects on the frames it verifies: around each tracked tool's predicted evidence
// points (its markers and the markers of its look-alikes placed on it, TrackingRecognizer::
// evidence_points), in both views, wide enough to hold every detection the verification weighs there
// (within the prediction window, and a look-alike's refit). So a tracked tool is verified on the
// detections it would have had in the whole image; what lies elsewhere (a tool entering the view)
// waits for the next full search, which always detects the whole image.
#pragma once

#include <optional>
#include <opencv2/core/types.hpp>
#include <vector>

#include "Geometry/stereo_rig.h"
#include "Recognition/guided_recognition.h"

namespace nir {

struct DetectionWindows {
  std::vector<cv::Rect> left, right;  // pixel rectangles, clipped to each image: one per point and view
  double area_fraction = 0.0;         // the windows' area over both images' (overlaps counted twice)
};

struct DetectionWindowOptions {
  double evidence_margin_mm = 6.0;   // TrackingRecognizer::evidence_margin_mm()
  double sphere_radius_mm = 5.75;    // a marker's own radius: its whole image is inside
  double margin_px = 6.0;            // beyond the projected ball: the lens and the seed rows' spacing
  double min_depth_mm = 100.0;       // a ball reaching nearer a camera than this: no windows
};

// nullopt when a prediction cannot be windowed safely (a ball that reaches behind or too near a camera,
// or an unknown tool): the caller detects the whole image.
// evidence_points: per configured tool, in its frame. A ball of radius window_mm + evidence_margin_mm +
// sphere_radius_mm around each predicted point, in each view.
std::optional<DetectionWindows> PredictedDetectionWindows(const StereoRig& rig,
                                                          const std::vector<std::vector<Eigen::Vector3d>>& evidence_points,
                                                          const std::vector<PredictedTool>& predicted,
                                                          const DetectionWindowOptions& options);

}  // namespace nir
