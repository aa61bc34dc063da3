// The capture options every front end shares (`nirtrack record`, `serve`, `view`, the Slicer module):
// pixel format, exposure, gain, frame rate, trigger mode and line, and when to give up on a camera
// that has gone. Plain values, no Aravis: a build without cameras still parses and validates them.
#pragma once

#include <optional>
#include <string>

namespace nir {

enum class TriggerMode {
  kFreeRun,   // the camera exposes at its own frame rate
  kSoftware,  // an exposure per SoftwareTrigger() call
  kHardware,  // an exposure per edge on `trigger_source` (e.g. a shared sync line)
};
// "free-run", "software", "hardware"; FromString throws std::invalid_argument naming the values.
const char* ToString(TriggerMode mode);
TriggerMode TriggerModeFromString(const std::string& name);

struct CaptureOptions {
  std::string pixel_format;              // GenICam PixelFormat ("Mono8", "Mono12", ...); empty: the camera's
  std::optional<double> frame_rate_hz;   // free-run rate; unset: the camera's
  std::optional<double> exposure_us;
  std::optional<double> gain;
  TriggerMode trigger = TriggerMode::kFreeRun;
  std::string trigger_source = "Line0";  // hardware trigger input
  // A camera that stays gone this long ends the run; 0: keep reopening it for ever.
  double give_up_after_s = 0.0;
};

// Refuses (std::invalid_argument, one line naming the option) values no camera can take: a rate,
// exposure or gain that is negative, zero where that makes no sense, or not finite; an empty trigger
// line; a negative give-up time. Range limits of a particular camera are its own (read back and
// reported by the camera).
void ValidateCaptureOptions(const CaptureOptions& options);

}  // namespace nir
