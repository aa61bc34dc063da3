// The default marker detector: bright regions found by a sparse threshold scan, then analysed only in
// small windows around them (no full-image filter). Sub-pixel centre by a background-subtracted,
// intensity-weighted centroid, corrected for the lens's second-order bias, then undistorted.
// The choice of centroid and its measured accuracy are in docs/detection.md.
#pragma once

#include "Detection/marker_detector.h"

namespace nir {

enum class CentroidMethod {
  kWeighted,  // sum (I - b - cut) x / sum (I - b - cut) over a disc around the blob (default)
  kBinary,    // mean position of the pixels above half maximum
};

struct BlobDetectorOptions {
  // Marker and working range: the accepted image sizes follow from the camera's focal length.
  double sphere_diameter_mm = 11.5;
  double near_mm = 1200.0;
  double far_mm = 2000.0;
  double size_tolerance = 0.35;  // relative widening of the diameter range (distortion, blur)
  // Seeding: every seed_row_step-th row is scanned; blobs shorter than that may be missed, which is
  // far below the smallest marker (about 10 px at 2 m for the paper's cameras; the smallest accepted,
  // 0.65 of that, is still 6.5 px).
  int seed_row_step = 4;
  // Regions grown run by run (scanline_fill.h) from a block-maximum seed scan (threshold_scan.h);
  // false: the pixel-by-pixel flood fill and 32-pixel scan they replaced, which find the same regions
  // (kept as the reference for tests and benchmarks).
  bool run_length_regions = true;
  // Detection threshold above the background: max(threshold_sigmas * noise, min_contrast * full scale).
  double threshold_sigmas = 10.0;
  double min_contrast_fraction = 0.08;
  // Centroid weights: intensity minus local background minus weight_cut_sigmas * noise, clipped at 0.
  CentroidMethod centroid = CentroidMethod::kWeighted;
  double weight_cut_sigmas = 3.0;
  double window_margin_px = 2.5;  // centroid disc radius beyond the half-maximum boundary
  // Shape tests, on the pixels above half maximum.
  double min_axis_ratio = 0.8;     // sqrt(lambda_min / lambda_max) of the second moments
  double max_radial_rmse = 0.15;   // normalised RMSE of boundary radii (the paper's circularity)
  double merged_waist_ratio = 0.85;  // merged: narrowest central width < this * widest width
  // Merged blobs of two spheres are still rejected as a whole (and reported so), but each side whose
  // half-maximum edge is a clean arc of more than half a circle gives a marker, centred by a circle fit.
  bool split_merged = true;
  double split_waist_exclusion_px = 1.5;  // edge points this close to the waist belong to neither side
  double split_max_rms_px = 0.25;         // edge residual of a clean arc
  double split_sigma_floor_px = 0.05;     // least centre uncertainty claimed for a split marker
  // Saturated when the peak reaches this fraction of full scale (255 for 8-bit images; for 16-bit
  // ones the smallest 2^b - 1 at or above the brightest scanned pixel: 10-, 12- and 16-bit sensors).
  double saturation_fraction = 0.995;
  // Uncertainty model (sigma_px): pixel variance = background noise^2 + shot * (I - background) in
  // DN^2, with shot in DN^2 per DN on an 8-bit scale (1 / (electrons per DN): 255 / 10000 for a 10 ke-
  // full well, the simulator's default sensor), plus a floor for the method's own error (noiseless
  // renders: 0.002 px at the centre of the frame, docs/detection.md).
  double shot_noise_dn2_per_dn = 0.0255;
  double sigma_floor_px = 0.003;
  // Correct the centroid for the lens's curvature over the blob (second order; see docs).
  bool correct_distortion_bias = true;
};

class BlobMarkerDetector : public MarkerDetector {
 public:
  explicit BlobMarkerDetector(BlobDetectorOptions options = {});
  ViewDetections Detect(const cv::Mat& image, const CameraModel& camera) const override;
  // Only the scanned rows' stretches inside the windows are searched; the background is still sampled
  // over the whole image (about 4 000 pixels), so the levels are Detect's (for 16-bit images the
  // full scale comes from the windows' brightest pixel).
  ViewDetections DetectInWindows(const cv::Mat& image, const CameraModel& camera,
                                 const std::vector<cv::Rect>& windows) const override;
  std::string name() const override { return "default"; }
  const BlobDetectorOptions& options() const { return options_; }

 private:
  BlobDetectorOptions options_;
};

// Background level and noise (1 sigma) of a mostly dark image from a sparse sample (median, MAD).
struct BackgroundEstimate {
  double level = 0.0;
  double noise = 0.0;
};
BackgroundEstimate EstimateBackground(const cv::Mat& image, int first_row = 8, int row_step = 16);

}  // namespace nir
