// A FrameSource that renders a scene live (StereoSimulator), paced at a frame rate like a camera pair.
// The ground truth of the frame last delivered is available beside it.
#pragma once

#include <chrono>
#include <optional>
#include <string>

#include "Capture/frame_source.h"
#include "Simulation/stereo_simulator.h"

namespace nir {

struct SimulatedSourceOptions {
  double rate_hz = -1.0;       // < 0: the scene's frame_rate_hz; 0: unpaced (as fast as pulled)
  std::int64_t frames = -1;    // < 0: the scene's frame count; 0: endless
};

class SimulatedSource : public FrameSource {
 public:
  explicit SimulatedSource(Scene scene, SimulatedSourceOptions options = {});
  std::optional<StereoFrame> Next() override;
  std::string Describe() const override;
  // Truth of the frame last returned by Next() (empty before the first).
  const std::optional<TrackedFrame>& last_truth() const { return last_truth_; }
  const Scene& scene() const { return simulator_.scene(); }

 private:
  StereoSimulator simulator_;
  double rate_hz_;
  std::int64_t frames_;
  std::int64_t next_ = 0;
  std::optional<std::chrono::steady_clock::time_point> start_;
  std::optional<TrackedFrame> last_truth_;
};

}  // namespace nir
