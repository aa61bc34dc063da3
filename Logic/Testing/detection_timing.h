// Stage timings for `nirtrack bench` and the detection benchmark: the detectors beside two
// references on the same image, one plain pass over the pixels (the floor any detector pays to look
// at every pixel once) and OpenCV's SimpleBlobDetector set up for bright blobs.
#pragma once

#include <opencv2/core.hpp>

#include "Detection/marker_detector.h"
#include "Geometry/camera_model.h"

namespace nir {

// Each returns the median wall time in milliseconds of `repeats` runs on the calling thread.
// One pass reading every pixel (their maximum and sum), kept from being optimised away.
double TimePixelPassMs(const cv::Mat& image, int repeats = 5);
// cv::SimpleBlobDetector with MakeBrightBlobDetectorParams(); 16-bit images are scaled to 8 bits
// first (inside the timing: SimpleBlobDetector needs 8 bits).
double TimeSimpleBlobDetectorMs(const cv::Mat& image, int repeats = 5);
double TimeDetectorMs(const MarkerDetector& detector, const cv::Mat& image, const CameraModel& camera,
                      int repeats = 5);

// The reference pass itself: returns max + sum so the caller can consume it.
double PixelPass(const cv::Mat& image);
// Number of keypoints OpenCV's SimpleBlobDetector finds with bright-blob settings.
int RunSimpleBlobDetector(const cv::Mat& image);

}  // namespace nir
