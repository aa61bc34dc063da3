// One stereo exposure as it leaves a frame source: two mono images and their timestamps.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

namespace nir {

struct StereoFrame {
  std::string name;              // e.g. "0007": sequence file name without extension
  std::int64_t index = 0;        // position in the source, from 0
  double timestamp_left = 0.0;   // seconds, from the source
  double timestamp_right = 0.0;
  cv::Mat left;                  // CV_8UC1 or CV_16UC1
  cv::Mat right;
  // Camera frame ids (live cameras), so that gaps can be checked afterwards; unset otherwise.
  std::optional<std::uint64_t> frame_id_left, frame_id_right;
  double timestamp() const { return 0.5 * (timestamp_left + timestamp_right); }
};

}  // namespace nir
