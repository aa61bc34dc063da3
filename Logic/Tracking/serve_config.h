// Everything `nirtrack serve` can be told, as one value: each command-line flag has a JSON key of the
// same name (dashes as underscores) in a config file (`--config serve.json`); flags given on the
// command line override the file. Unknown keys are errors, so a typo never goes unnoticed.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace nir {

class ServeConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ServeConfig {
  // Source: exactly one of these (none = the built-in simulated scene).
  bool simulate = false;
  std::string input;                 // sequence folder to replay
  std::vector<std::string> cameras;  // LEFT_ID, RIGHT_ID (Aravis)
  std::string scene;                 // simulated scene file; default: the built-in scene

  std::string rig;                   // rig file; default: the sequence's rig.yml, or the paper rig
  std::vector<std::string> tools;    // tool files or folders; default: the sequence's tools, or A, B, C
  std::string reference;             // reference tool name: poses sent as <Tool>To<Reference>
  std::string detector = "default";
  std::string recognizer = "default";
  int full_search_every = 20;        // tracking mode: a full search at least every N frames (1: every frame)
  bool whole_image = false;          // tracking mode: detect the whole image every frame, not its windows
  std::string pose_method = "rigid";
  double max_tip_error = 0.5;        // mm, predicted tip RMS error beyond which a tool is not visible (0: off)
  double marker_allowance = 0.05;    // mm, per-marker error the covariances leave out (PoseOptions::marker_model_sigma_mm)

  std::string host = "127.0.0.1";
  int port = 18944;                  // 0: any free port (the bound port is printed)
  double rate = 60.0;                // frames per second of the simulated scene / replay pacing, (0, 210]
  bool loop = false;                 // replay: start again after the last frame
  bool preload = false;              // replay: decode every frame at start, replay from memory
  bool exit_at_end = false;          // finite source: exit once every frame is sent
  std::int64_t max_frames = 0;       // 0: no limit
  int wait_clients = 0;              // start the source once this many clients are connected
  double metrics_interval = 5.0;     // seconds between metrics lines (0: only on exit)
  std::size_t client_queue = 16;     // frames per client before the oldest is dropped
  double keepalive = 0.5;            // seconds without data before a STATUS keep-alive
  double stale_after = 0.25;         // seconds without a frame before v2 clients get MISSING (send_invalid)
  bool send_invalid = false;         // PlusServer SendValidTransformsOnly false: invalid tools as identity + metadata
  std::size_t max_clients = 32;      // one more client is refused and closed
  std::string recordings;            // folder StartRecording writes into (empty: recording disabled)
  // Cameras (docs/hardware.md): the same capture options as `nirtrack record`.
  std::string pixel_format;          // GenICam PixelFormat, e.g. Mono8; empty: the camera's
  double exposure = 0.0;             // us; 0: the camera's
  double gain = -1.0;                // camera units; < 0: the camera's
  std::string trigger = "free-run";  // free-run, software or hardware
  std::string trigger_source = "Line0";
  double give_up_after = 0.0;        // s a camera may stay gone before the run ends; 0: never
  bool rate_given = false;           // `rate` was set (flag or key): cameras are set to it, else keep theirs
  std::uint64_t seed = 1;            // simulated scene
  bool json = false;                 // final metrics as one JSON object on stdout
  // Calibration health (Tracking/rig_health.h): "on" checks the rig against the tracked tools every
  // frame (no tool valid until checked, none while BUMPED); "off" trusts the rig file.
  std::string rig_check = "on";
  // Refinement of a rig the check no longer trusts, from the tracked tools (Calibration/
  // live_rig_refinement.h): "ask" proposes it and applies it on the ApplyRigRefinement command, "auto"
  // applies it, "off" never refines. Needs rig_check "on".
  std::string refine = "ask";

  std::string source_name() const;   // "simulate", "input" or "cameras"
};

// Throws ServeConfigError naming the key (and `source`, e.g. the file) on an unknown key, a wrong
// type or a value out of range.
ServeConfig ServeConfigFromJson(const nlohmann::json& json, const std::string& source = "");
ServeConfig LoadServeConfig(const std::string& path);
nlohmann::json ServeConfigToJson(const ServeConfig& config);
// Range and consistency checks (one source, rate in (0, 210], port 0..65535, ...).
void ValidateServeConfig(const ServeConfig& config, const std::string& source = "");

}  // namespace nir
