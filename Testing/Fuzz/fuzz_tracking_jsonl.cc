// Tracking JSON Lines (docs/interfaces.md "Tracking output"; truth.jsonl of a simulated sequence, the
// output of `nirtrack track`, read back by `serve --input` tests and `pivot`): the bytes of the file.
// Every frame read must write and read back.
#include <nlohmann/json.hpp>

#include "Sequence/tracking_jsonl.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = nir::fuzz::ScratchDir() / "truth.jsonl";
  nir::fuzz::WriteFile(path, data, size);
  std::vector<nir::TrackedFrame> frames;
  try {
    frames = nir::ReadTrackedFrames(path.string());
  } catch (const std::runtime_error&) {
    return 0;
  }
  for (const nir::TrackedFrame& frame : frames) {
    for (const nir::ToolPose& tool : frame.tools)
      if (tool.visible && !tool.tracker_from_tool.matrix().allFinite())
        nir::fuzz::Broken("a visible tool with a non-finite matrix was accepted");
    try {
      nir::TrackedFrameFromJson(nlohmann::json::parse(nir::TrackedFrameToJsonLine(frame)));
    } catch (const std::exception& e) {
      nir::fuzz::Broken(std::string("a frame that was read does not read back: ") + e.what());
    }
  }
  return 0;
}
