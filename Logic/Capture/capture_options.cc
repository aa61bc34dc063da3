// Capture option names and validation (see capture_options.h).
#include "Capture/capture_options.h"

#include <cmath>
#include <stdexcept>

namespace nir {

const char* ToString(TriggerMode mode) {
  switch (mode) {
    case TriggerMode::kFreeRun: return "free-run";
    case TriggerMode::kSoftware: return "software";
    case TriggerMode::kHardware: return "hardware";
  }
  return "free-run";
}

TriggerMode TriggerModeFromString(const std::string& name) {
  if (name == "free-run") return TriggerMode::kFreeRun;
  if (name == "software") return TriggerMode::kSoftware;
  if (name == "hardware") return TriggerMode::kHardware;
  throw std::invalid_argument("unknown trigger mode '" + name +
                              "' (expected free-run, software or hardware)");
}

void ValidateCaptureOptions(const CaptureOptions& o) {
  auto number = [](double v) { return std::isfinite(v) ? std::to_string(v) : std::string("not finite"); };
  if (o.frame_rate_hz && !(std::isfinite(*o.frame_rate_hz) && *o.frame_rate_hz > 0.0))
    throw std::invalid_argument("frame rate must be > 0 Hz, not " + number(*o.frame_rate_hz));
  if (o.exposure_us && !(std::isfinite(*o.exposure_us) && *o.exposure_us > 0.0))
    throw std::invalid_argument("exposure must be > 0 us, not " + number(*o.exposure_us));
  if (o.gain && !(std::isfinite(*o.gain) && *o.gain >= 0.0))
    throw std::invalid_argument("gain must be >= 0, not " + number(*o.gain));
  if (o.trigger == TriggerMode::kHardware && o.trigger_source.empty())
    throw std::invalid_argument("hardware trigger needs a trigger source line (e.g. Line0)");
  if (!(std::isfinite(o.give_up_after_s) && o.give_up_after_s >= 0.0))
    throw std::invalid_argument("give-up-after must be >= 0 s (0: never), not " + number(o.give_up_after_s));
}

}  // namespace nir
