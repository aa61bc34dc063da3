// The stability baseline: a plain background-subtracted grey-level centroid,
// c = sum (I - b) x / sum (I - b) over a disc around each blob, with b the local background level; no
// noise cut of the weights and no lens-bias correction (the textbook centroid: Shortis, Clarke & Short,
// "A comparison of some techniques for the subpixel location of discrete target images", SPIE 2350,
// 1994). It is the default detector (Detection/blob_marker_detector.h) with those refinements turned
// off, so that blob finding, shape tests and undistortion are the same and only the centroid differs.
#pragma once

#include <memory>

#include "Detection/blob_marker_detector.h"

namespace nir {

BlobDetectorOptions PlainCentroidOptions();
std::unique_ptr<MarkerDetector> MakePlainCentroidDetector();

}  // namespace nir
