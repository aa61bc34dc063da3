// The capture flags `nirtrack record` and `view` share with `serve` (whose flags also have config keys):
// --pixel-format, --exposure, --gain, --rate, --trigger, --trigger-source, --give-up-after.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "Capture/capture_options.h"

namespace nirtrack {

struct CaptureFlags {
  std::string pixel_format;
  double exposure_us = 0.0;  // 0: the camera's
  double gain = -1.0;        // < 0: the camera's
  double rate_hz = 0.0;
  std::string trigger = "free-run";
  std::string trigger_source = "Line0";
  double give_up_after_s = 0.0;
  CLI::Option* rate_option = nullptr;
  CLI::Option* gain_option = nullptr;
};

// `rate_help` differs per command (serve's and view's rate also paces the simulation and replays).
// `rate_names` / `give_up_names`: record keeps its older names as aliases ("--rate,--frame-rate").
inline void AddCaptureFlags(CLI::App& app, CaptureFlags& f, const std::string& rate_help, double give_up_default,
                            const std::string& rate_names = "--rate",
                            const std::string& give_up_names = "--give-up-after") {
  f.give_up_after_s = give_up_default;
  app.add_option("--pixel-format", f.pixel_format, "Cameras: GenICam PixelFormat, e.g. Mono8, Mono12, Mono16 (default: the camera's)");
  app.add_option("--exposure", f.exposure_us, "Cameras: exposure time, microseconds (default: the camera's)");
  f.gain_option = app.add_option("--gain", f.gain, "Cameras: gain, camera units (default: the camera's)");
  f.rate_option = app.add_option(rate_names, f.rate_hz, rate_help);
  app.add_option("--trigger", f.trigger, "Cameras: free-run | software | hardware")
      ->capture_default_str()
      ->check(CLI::IsMember({"free-run", "software", "hardware"}));
  app.add_option("--trigger-source", f.trigger_source, "Cameras: hardware trigger input line")->capture_default_str();
  app.add_option(give_up_names, f.give_up_after_s,
                 "Cameras: seconds a camera may stay gone (being reopened) before the run ends with an error; 0: never")
      ->capture_default_str();
}

// Validated (std::invalid_argument naming the flag's value).
inline nir::CaptureOptions ToCaptureOptions(const CaptureFlags& f) {
  nir::CaptureOptions o;
  o.pixel_format = f.pixel_format;
  if (f.rate_option && f.rate_option->count() > 0) o.frame_rate_hz = f.rate_hz;
  if (f.exposure_us != 0.0) o.exposure_us = f.exposure_us;
  if (f.gain_option && f.gain_option->count() > 0) o.gain = f.gain;
  o.trigger = nir::TriggerModeFromString(f.trigger);
  o.trigger_source = f.trigger_source;
  o.give_up_after_s = f.give_up_after_s;
  nir::ValidateCaptureOptions(o);
  return o;
}

}  // namespace nirtrack
