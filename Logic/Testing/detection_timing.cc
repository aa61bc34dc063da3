// Stage timings (see detection_timing.h). Wall clock, std::chrono::steady_clock, median of runs.
#include "Testing/detection_timing.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <functional>
#include <opencv2/features2d.hpp>
#include <vector>

namespace nir {
namespace {

double MedianMs(int repeats, const std::function<void()>& run) {
  std::vector<double> times;
  for (int i = 0; i < std::max(1, repeats); ++i) {
    const auto start = std::chrono::steady_clock::now();
    run();
    const auto stop = std::chrono::steady_clock::now();
    times.push_back(std::chrono::duration<double, std::milli>(stop - start).count());
  }
  std::nth_element(times.begin(), times.begin() + times.size() / 2, times.end());
  return times[times.size() / 2];
}

volatile double g_sink = 0.0;  // results are stored here so the compiler cannot drop the work

template <typename T>
double PassTyped(const cv::Mat& image) {
  std::uint64_t sum = 0;
  T maximum = 0;
  for (int y = 0; y < image.rows; ++y) {
    const T* row = image.ptr<T>(y);
    std::uint32_t row_sum = 0;
    for (int x = 0; x < image.cols; ++x) {
      row_sum += row[x];
      maximum = std::max(maximum, row[x]);
    }
    sum += row_sum;
  }
  return static_cast<double>(sum) + maximum;
}

}  // namespace

double PixelPass(const cv::Mat& image) {
  return image.depth() == CV_16U ? PassTyped<std::uint16_t>(image) : PassTyped<std::uint8_t>(image);
}

int RunSimpleBlobDetector(const cv::Mat& image) {
  cv::SimpleBlobDetector::Params params;
  params.filterByColor = true;
  params.blobColor = 255;  // bright markers on a dark background
  params.minThreshold = 40;
  params.maxThreshold = 220;
  params.thresholdStep = 20;
  params.filterByArea = true;
  params.minArea = 30;
  params.maxArea = 600;
  params.filterByCircularity = true;
  params.minCircularity = 0.7f;
  params.filterByInertia = true;
  params.minInertiaRatio = 0.5f;
  params.filterByConvexity = true;
  params.minConvexity = 0.85f;
  cv::Mat image8;
  if (image.depth() == CV_16U) {
    image.convertTo(image8, CV_8U, 255.0 / 65535.0);
  } else {
    image8 = image;
  }
  std::vector<cv::KeyPoint> keypoints;
  cv::SimpleBlobDetector::create(params)->detect(image8, keypoints);
  return static_cast<int>(keypoints.size());
}

double TimePixelPassMs(const cv::Mat& image, int repeats) {
  return MedianMs(repeats, [&] { g_sink = g_sink + PixelPass(image); });
}

double TimeSimpleBlobDetectorMs(const cv::Mat& image, int repeats) {
  return MedianMs(repeats, [&] { g_sink = g_sink + RunSimpleBlobDetector(image); });
}

double TimeDetectorMs(const MarkerDetector& detector, const cv::Mat& image, const CameraModel& camera,
                      int repeats) {
  return MedianMs(repeats, [&] {
    g_sink = g_sink + static_cast<double>(detector.Detect(image, camera).markers.size());
  });
}

}  // namespace nir
