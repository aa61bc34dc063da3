// Recorded tool poses for pivot calibration (docs/interfaces.md, `nirtrack pivot`): a folder of 4x4
// text matrices (one per file), a CSV with 16 row-major values per line, a JSON Lines tracking
// output, or a PLUS sequence metafile (.igs.mha / .seq.mha; one tool chosen by name; frames where it is
// not visible, or its status is not OK, are skipped).
#pragma once

#include <Eigen/Geometry>
#include <stdexcept>
#include <string>
#include <vector>

namespace nir {

class PoseFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LoadedPoses {
  std::vector<Eigen::Isometry3d> tracker_from_tool;
  std::vector<std::string> labels;  // file name, "line N", or frame name, per pose
  int skipped_not_visible = 0;      // JSON Lines: frames where the tool was not visible
};

// Parses 16 numbers (row-major 4x4; separators: whitespace, commas, semicolons, brackets) into a
// rigid transform. The last row must be 0 0 0 1 and the rotation orthonormal within 1e-3 (then
// re-orthonormalised). Throws PoseFileError naming `where`.
Eigen::Isometry3d ParsePoseMatrix(const std::string& text, const std::string& where);

// path: a directory (every regular file inside, sorted by name, is one matrix), a .jsonl/.json file
// (tool_name required), a .mha/.mhd PLUS sequence (tool_name: "Stylus" for StylusToTracker, or a
// transform name; may be empty when the file has one <Tool>ToTracker transform), or any other file read as CSV (blank lines and lines starting with '#'
// skipped; a first line that is not numeric is taken as a header). Throws PoseFileError naming the
// file and line.
LoadedPoses LoadPoses(const std::string& path, const std::string& tool_name = "");

}  // namespace nir
