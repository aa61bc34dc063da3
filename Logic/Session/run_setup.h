// One description of a tracking run, used by every front end (`nirtrack serve`, `track`, `view`,
// `detect`, `bench` and the Slicer module): where the frames come from, the rig and tools that go
// with them, and the processing options. Defaults and refusals live here once, so the CLI and the
// module cannot disagree about them.
//
// Sources (docs/interfaces.md, "source flags as serve"):
//   - a recorded sequence folder: rig = --rig or the folder's rig.yml (refused when neither);
//     tools = --tools or the folder's tools/ (refused when neither);
//   - two Aravis cameras: rig required (a live rig cannot be guessed); tools = --tools or
//     Resources/Tools;
//   - the simulated scene (the default): rig = the scene's (--rig refused); tools = --tools or the
//     scene's.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "Capture/capture_health.h"
#include "Capture/capture_options.h"
#include "Capture/frame_source.h"
#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Tracking/frame_processor.h"

namespace nir {

struct ServeConfig;
class SequenceReader;

struct RunRequest {
  std::string input;                 // sequence folder, or empty
  std::vector<std::string> cameras;  // LEFT_ID, RIGHT_ID, or empty
  std::string scene;                 // simulated scene file; empty: the built-in default scene
  std::string rig;                   // rig file; a sequence's own rig.yml when empty
  std::vector<std::string> tools;    // tool files or folders; the source's own when empty
  double rate_hz = 60.0;             // 0: as fast as possible (sequence and simulation)
  bool loop = false;                 // replay: start again after the last frame
  bool preload = false;              // replay: decode every frame at start, replay from memory
  std::optional<std::uint64_t> seed; // simulation: override the scene's seed
  FrameProcessorOptions processor;   // detector, recognizer, pose method and gates, reference tool
  // Cameras: pixel format, exposure, gain, frame rate (unset: the camera's own; rate_hz is the
  // simulation's and replay's), trigger, and when to give up on a camera that has gone.
  CaptureOptions capture;
};

struct RunSetup {
  std::unique_ptr<FrameSource> source;
  StereoRig rig;
  std::vector<ToolDefinition> tools;
  FrameProcessorOptions processor;
  // Cameras only: their state and losses as the capture thread sees them (null for other sources),
  // the settings each camera took, and warnings to show before tracking starts (clamped settings).
  std::shared_ptr<const CaptureHealth> capture_health;
  std::vector<std::string> capture_settings;
  std::vector<std::string> warnings;

  std::vector<std::string> tool_names() const;
  std::shared_ptr<FrameProcessor> MakeProcessor() const;
};

// Opens the source and loads rig and tools by the rules above. Cameras are checked before anything
// listens: both names resolving to one device, a camera in use by another program, the image size
// against the rig's, the serial numbers against the rig's camera_serials (each a SourceError). Throws std::invalid_argument (missing
// rig or tools, a flag that does not apply, "LEFT,RIGHT" malformed) or std::runtime_error (cameras
// requested from a build without Aravis, a file that cannot be read).
RunSetup OpenRun(const RunRequest& request);

// "LEFT_ID,RIGHT_ID" -> {LEFT_ID, RIGHT_ID}; empty -> empty. Throws std::invalid_argument.
std::vector<std::string> ParseCameraPair(const std::string& cameras);

// The rig of a recorded sequence: `rig_file` when given, else the folder's rig.yml; refused otherwise.
StereoRig ResolveSequenceRig(const std::string& rig_file, const SequenceReader& reader);
// The tools of a recorded sequence: `tool_files` when given, else the folder's tools/.
std::vector<ToolDefinition> ResolveSequenceTools(const std::vector<std::string>& tool_files,
                                                 const SequenceReader& reader);

// Processing options from their command-line / config names (validated by PoseMethodFromString).
FrameProcessorOptions MakeProcessorOptions(const std::string& detector, const std::string& recognizer,
                                           const std::string& pose_method, double max_tip_error_mm,
                                           double marker_allowance_mm, const std::string& reference_tool);
// The capture options of a serve configuration (its rate only when it was given).
CaptureOptions CaptureOptionsFromServeConfig(const ServeConfig& config);
// The run a serve configuration describes (source, rig, tools, processing options).
RunRequest RunRequestFromServeConfig(const ServeConfig& config);

}  // namespace nir
