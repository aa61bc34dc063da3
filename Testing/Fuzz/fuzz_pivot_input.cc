// Pivot input (docs/interfaces.md `nirtrack pivot --input`): the first byte picks the form, the rest is
// the file: 0 a folder of 4x4 text matrices (files separated by a form feed), 1 a CSV of 16 values per
// line, 2 a JSON Lines tracking output (tool "ToolA"). Poses that load are pivot-calibrated with every
// method; the result, when there is one, must be finite.
#include "Calibration/pivot_calibration.h"
#include "Calibration/pose_file.h"
#include "fuzz_support.h"

namespace fs = std::filesystem;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);
  const fs::path dir = nir::fuzz::ScratchDir();
  fs::path input;
  switch (data[0] % 3) {
    case 0: {
      input = dir / "matrices";
      fs::remove_all(input);
      fs::create_directories(input);
      int n = 0;
      for (std::string_view part : nir::fuzz::Split(text, "\f")) {
        char name[16];
        std::snprintf(name, sizeof name, "%04d.txt", n++);
        nir::fuzz::WriteFile(input / name, part);
      }
      break;
    }
    case 1:
      input = dir / "poses.csv";
      nir::fuzz::WriteFile(input, text);
      break;
    default:
      input = dir / "poses.jsonl";
      nir::fuzz::WriteFile(input, text);
      break;
  }
  nir::LoadedPoses poses;
  try {
    poses = nir::LoadPoses(input.string(), "ToolA");
  } catch (const nir::PoseFileError&) {
    return 0;
  }
  if (poses.labels.size() != poses.tracker_from_tool.size()) nir::fuzz::Broken("one label per pose");
  for (const auto& pose : poses.tracker_from_tool)
    if (!pose.matrix().allFinite()) nir::fuzz::Broken("a non-finite pose was accepted");
  if (poses.tracker_from_tool.size() > 200) return 0;  // time per input
  for (const char* method : {"aos", "two-step", "sphere", "ransac"}) {
    nir::PivotOptions options;
    options.method = nir::PivotMethodFromString(method);
    try {
      const nir::PivotResult result = nir::CalibratePivot(poses.tracker_from_tool, options);
      if (!result.tip_in_tool.allFinite() || !result.pivot_in_tracker.allFinite())
        nir::fuzz::Broken(std::string("non-finite pivot result from ") + method);
    } catch (const nir::PivotCalibrationError&) {
    }
  }
  return 0;
}
