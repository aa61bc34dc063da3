// Live simulated source: renders on demand, paced by absolute steady-clock deadlines (no drift).
#include "Simulation/simulated_source.h"

#include <cmath>
#include <thread>

namespace nir {

SimulatedSource::SimulatedSource(Scene scene, SimulatedSourceOptions options)
    : simulator_(std::move(scene)),
      rate_hz_(options.rate_hz < 0 ? simulator_.scene().frame_rate_hz : options.rate_hz),
      frames_(options.frames < 0 ? simulator_.scene().frames : options.frames) {
  if (!std::isfinite(rate_hz_)) throw SourceError("simulated source: frame rate must be finite");
}

std::optional<StereoFrame> SimulatedSource::Next() {
  if (frames_ > 0 && next_ >= frames_) return std::nullopt;
  if (rate_hz_ > 0.0) {
    const auto now = std::chrono::steady_clock::now();
    if (!start_) start_ = now;
    const auto deadline = *start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                        std::chrono::duration<double>(next_ / rate_hz_));
    if (deadline > now) std::this_thread::sleep_until(deadline);
  }
  SimulatedFrame rendered = simulator_.Render(next_++);
  last_truth_ = std::move(rendered.truth);
  return std::move(rendered.frame);
}

std::string SimulatedSource::Describe() const {
  std::string text = "simulated rig (" + simulator_.scene().source + ", " +
                     std::to_string(simulator_.scene().tools.size()) + " tools";
  text += rate_hz_ > 0 ? ", " + std::to_string(rate_hz_) + " Hz" : ", unpaced";
  text += frames_ > 0 ? ", " + std::to_string(frames_) + " frames)" : ", endless)";
  return text;
}

}  // namespace nir
