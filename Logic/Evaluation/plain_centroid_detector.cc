// Plain background-subtracted centroid (see plain_centroid_detector.h).
#include "Evaluation/plain_centroid_detector.h"

namespace nir {

BlobDetectorOptions PlainCentroidOptions() {
  BlobDetectorOptions options;
  options.centroid = CentroidMethod::kWeighted;
  options.weight_cut_sigmas = 0.0;         // weights I - b, not I - b - k sigma
  options.correct_distortion_bias = false;  // centre of the distorted blob, then undistorted
  return options;
}

std::unique_ptr<MarkerDetector> MakePlainCentroidDetector() {
  return std::make_unique<BlobMarkerDetector>(PlainCentroidOptions());
}

}  // namespace nir
