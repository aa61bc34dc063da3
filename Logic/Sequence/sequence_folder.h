// Stereo image sequence folders (docs/interfaces.md): left/ and right/ with the same file names (any
// image kind OpenCV's imgcodecs reads: PNG, TIFF, JPEG, BMP, PNM, ...; 8- or 16-bit, mono or colour,
// colour converted to grey with a notice), optional timestamps.csv, and for simulated sequences rig.yml,
// tools/*.json and truth.jsonl. Names that start with the side ("left01.jpg" / "right01.jpg", OpenCV's
// stereo samples) pair by what follows; a folder without left/ and right/ whose images are named
// left*/right* is read as one.
#pragma once

#include <atomic>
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
  // missing, a side holds files but none of an accepted kind (the message says what it found and what
  // is accepted), a name has no partner, or timestamps.csv is malformed (line number in the message).
  explicit SequenceReader(const std::string& folder);

  const std::string& folder() const { return folder_; }
  std::size_t size() const { return names_.size(); }
  const std::vector<std::string>& frame_names() const { return names_; }  // without extension
  // Loads frame i (0-based) as mono 8- or 16-bit; colour images are converted to grey (one notice per
  // reader, on standard error). Throws SequenceError naming the file if it cannot be read, is not 8- or
  // 16-bit, or the two images differ in size.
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
  std::shared_ptr<std::atomic<bool>> colour_notice_given_ = std::make_shared<std::atomic<bool>>(false);
};

// Image file extensions a sequence folder accepts (lower case, with the dot).
const std::vector<std::string>& AcceptedImageExtensions();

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
