// A FrameSource from two Aravis cameras: both stream (free-run, a shared hardware trigger line, or a
// software trigger fired on both per frame) and their images are paired by host timestamp
// (TimestampPairer). A camera that stops delivering or loses its control connection ends the source
// with a SourceError naming the camera; it never delivers a half pair.
#pragma once

#ifdef NIR_HAVE_ARAVIS

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "Capture/aravis_camera.h"
#include "Capture/frame_source.h"
#include "Capture/timestamp_pairer.h"

namespace nir {

struct AravisStereoOptions {
  AravisCameraOptions camera;  // applied to both cameras
  // Largest |t_left - t_right| of a pair; 0 picks half the frame period (free-run/hardware) or
  // 50 ms (software trigger, where each pair is one trigger round).
  double pairing_tolerance_s = 0.0;
  // No complete pair for this long ends the source with a SourceError.
  double frame_timeout_s = 2.0;
};

class AravisStereoSource : public FrameSource {
 public:
  // Opens both cameras (see AravisCamera) and starts acquisition. Throws SourceError; refuses one
  // camera named twice.
  AravisStereoSource(const std::string& left_query, const std::string& right_query,
                     const AravisStereoOptions& options = {});
  ~AravisStereoSource() override;

  // Next pair; names are 6-digit indices, timestamps are host seconds since the first pair's
  // earlier image (so never negative).
  std::optional<StereoFrame> Next() override;
  std::string Describe() const override;

  const AravisCamera& left() const { return *left_; }
  const AravisCamera& right() const { return *right_; }
  const TimestampPairer& pairer() const { return *pairer_; }

 private:
  // Moves at most one image of `camera` into the pairer; returns whether one came.
  bool Pull(AravisCamera& camera, bool is_left, double timeout_s);
  void TriggerBoth();

  AravisStereoOptions options_;
  std::unique_ptr<AravisCamera> left_, right_;
  std::optional<TimestampPairer> pairer_;  // tolerance known once the cameras are open
  std::int64_t next_index_ = 0;
  std::optional<double> first_time_s_;
  std::chrono::steady_clock::time_point last_trigger_;
  std::chrono::steady_clock::time_point last_left_image_, last_right_image_;
};

}  // namespace nir

#endif  // NIR_HAVE_ARAVIS
