// Stereo image sequence folders (docs/interfaces.md): left/ and right/ with the same file names (PNG or
// TIFF, 8- or 16-bit mono), optional timestamps.csv, and for simulated sequences rig.yml, tools/*.json
// and truth.jsonl.
#pragma once

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Geometry/tool_pose.h"
#include "Sequence/stereo_frame.h"

namespace nir {

class SequenceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Reads a sequence folder lazily, frame by frame.
class SequenceReader {
 public:
  // Lists and pairs left/ and right/ by name; throws SequenceError when the folder or either side is
  // missing, a name has no partner, or timestamps.csv is malformed (line number in the message).
  explicit SequenceReader(const std::string& folder);

  const std::string& folder() const { return folder_; }
  std::size_t size() const { return names_.size(); }
  const std::vector<std::string>& frame_names() const { return names_; }  // without extension
  // Loads frame i (0-based). Throws SequenceError naming the file if it cannot be read or is not
  // mono 8/16-bit, or the two images differ in size.
  StereoFrame Read(std::size_t i) const;

  bool has_rig() const;
  StereoRig LoadRig() const;                     // folder/rig.yml (or rig.json)
  bool has_tools() const;
  std::vector<ToolDefinition> LoadTools() const; // folder/tools/*.json
  bool has_truth() const;
  std::vector<TrackedFrame> LoadTruth() const;   // folder/truth.jsonl

 private:
  std::string folder_;
  std::vector<std::string> names_;
  std::vector<std::string> left_files_, right_files_;
  std::vector<std::optional<std::pair<double, double>>> timestamps_;
};

// Writes a sequence folder. Frames are written as PNG (8- or 16-bit as given); timestamps.csv is
// written as frames arrive, so nothing already written is lost if the process stops.
class SequenceWriter {
 public:
  // Creates folder/left and folder/right; throws SequenceError if they cannot be created.
  explicit SequenceWriter(const std::string& folder);
  ~SequenceWriter();
  void Write(const StereoFrame& frame);          // uses frame.name, or a 6-digit index if empty
  void WriteRig(const StereoRig& rig);
  void WriteTools(const std::vector<ToolDefinition>& tools);
  void AppendTruth(const TrackedFrame& truth);   // one line of truth.jsonl, flushed
  const std::string& folder() const { return folder_; }

 private:
  struct Files;
  std::string folder_;
  std::unique_ptr<Files> files_;
  bool with_frame_ids_ = false;  // timestamps.csv carries the cameras' frame ids
};

}  // namespace nir
