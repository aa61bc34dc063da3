// One interface for the recognizers: the paper's (sec. 2.4-2.5) and the default.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "Detection/marker_observation.h"
#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Recognition/tool_match.h"

namespace nir {

class Recognizer {
 public:
  virtual ~Recognizer() = default;
  // Stateless per frame ("tracking" keeps the previous frame's tools); one thread at a time.
  virtual FrameMatches Recognize(const ViewDetections& left, const ViewDetections& right) = 0;
  virtual std::string name() const = 0;
};

// "default", "tracking" (the default recognizer in tracking mode, tracking_mode.h), "paper" or
// "paper-px"; throws std::invalid_argument otherwise.
std::unique_ptr<Recognizer> MakeRecognizer(const std::string& name, const StereoRig& rig,
                                           const std::vector<ToolDefinition>& tools);

}  // namespace nir
