// The frame source of `serve` and `view` ("source flags as serve", docs/interfaces.md): a recorded
// sequence, two Aravis cameras, or the simulated scene (the default), with the rig and tools that go
// with it.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "Capture/frame_source.h"
#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"

namespace nir::app {

struct FrameSourceRequest {
  std::string input;                 // sequence folder, or empty
  std::vector<std::string> cameras;  // LEFT_ID, RIGHT_ID, or empty
  std::string scene;                 // simulated scene file; empty: the built-in default scene
  std::string rig;                   // rig file; a sequence's own rig.yml when empty
  std::vector<std::string> tools;    // tool files or folders; the source's own when empty
  double rate_hz = 60.0;             // 0: as fast as possible (sequence and simulation)
  bool loop = false;                 // replay: start again after the last frame
  std::optional<std::uint64_t> seed; // simulation: override the scene's seed
};

struct FrameSourceSetup {
  std::unique_ptr<FrameSource> source;
  StereoRig rig;
  std::vector<ToolDefinition> tools;
};

// Throws std::invalid_argument (missing rig or tools, a flag that does not apply) or
// std::runtime_error (cameras requested from a build without Aravis).
FrameSourceSetup MakeFrameSource(const FrameSourceRequest& request);

}  // namespace nir::app
