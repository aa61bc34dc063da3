// JSON Lines form of tracked frames (docs/interfaces.md, "Tracking output"): used by nirtrack track,
// truth.jsonl of simulated sequences, and tests.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "Geometry/tool_pose.h"

namespace nir {

nlohmann::json TrackedFrameToJson(const TrackedFrame& frame);
// Throws std::runtime_error naming the missing or malformed key.
TrackedFrame TrackedFrameFromJson(const nlohmann::json& json);
// One compact line, no trailing newline.
std::string TrackedFrameToJsonLine(const TrackedFrame& frame);
// Reads every line; throws std::runtime_error naming the file and line number on a bad line.
std::vector<TrackedFrame> ReadTrackedFrames(const std::string& path);

}  // namespace nir
