// PLUS sequence metafiles (.igs.mha, .seq.mha, .mha; a detached .mhd header too): the format PlusServer
// records and Slicer's Sequences module opens as transform sequences (docs/plus-sequences.md).
//
// Followed: IGSIO SequenceIO/vtkIGSIOMetaImageSequenceIO.cxx (ReadImageHeader: "name = value" lines,
// frame fields "Seq_Frame<N>_<Field>", the header ends at ElementDataFile; WriteInitialImageHeader,
// AppendImagesToHeader, FinalizeHeader, UpdateDimensionsCustomStrings: padded DimSize and Kinds) and
// Slicer Libs/MRML/Core/vtkMRMLLinearTransformSequenceStorageNode.cxx (ReadSequenceFileTransforms: every
// frame field whose name holds "Transform" but not "Status" is a 4x4 row-major matrix, one sequence per
// name, indexed by Seq_Frame<N>_Timestamp; WriteSequenceMetafileTransforms: a tracker-only file is
// "DimSize = 0 0 N", ElementType MET_UCHAR, no pixel data).
//
// Reading keeps the header only: pixel data after ElementDataFile (or in a detached file) is skipped.
// A transform is valid only when its status is OK (PLUS ToolStatus); any other status (MISSING,
// OUT_OF_VIEW, OUT_OF_VOLUME, INVALID, ...) is read as "not visible".
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "Geometry/tool_definition.h"
#include "Geometry/tool_pose.h"

namespace nir {

// Every message is one line naming the file and the field (e.g. "run.igs.mha:12:
// Seq_Frame0003_StylusToTrackerTransform: 15 numbers, expected 16").
class PlusSequenceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One frame as read: its number (from the field names), and its fields without the "Seq_FrameNNNN_"
// prefix, with the line each came from.
struct PlusFrame {
  int number = 0;
  std::map<std::string, std::string> fields;
  std::map<std::string, int> lines;
};

struct PlusSequence {
  std::string path;
  std::map<std::string, std::string> header;  // non-frame fields ("NDims", "DimSize", ...)
  std::vector<PlusFrame> frames;              // ordered by frame number
  // "<From>To<To>" of every "<From>To<To>Transform" frame field, in order of first appearance.
  std::vector<std::string> transform_names;
  bool has_image_data = false;  // DimSize shows images (they were skipped)
};

// Reads the header of a PLUS sequence metafile. Throws PlusSequenceError (one line, naming the field)
// for a file that cannot be opened, has no "ObjectType = Image" first line, a line without '=', a frame
// field without a frame number, no ElementDataFile line (a truncated file), or no frame.
PlusSequence ReadPlusSequence(const std::string& path);

// A transform of one frame: nullopt when the frame has no such field or its status is not OK. Throws
// PlusSequenceError naming the field when the value is not 16 finite numbers, the last row is not
// 0 0 0 1, or the upper-left 3x3 is not a rotation within 1e-3. A rotation printed with few digits
// (off by more than 1e-9) is projected onto the nearest rotation; one written in full is kept exactly.
// transform_name: "StylusToTracker" (the field is "<name>Transform").
std::optional<Eigen::Isometry3d> PlusTransform(const PlusSequence& sequence, const PlusFrame& frame,
                                               const std::string& transform_name);

// A user's tool choice as a transform name: "Stylus" -> "StylusToTracker"; a name that already holds
// "To<Upper>" ("StylusToReference") is kept; a trailing "Transform" is dropped.
std::string PlusTransformNameForTool(const std::string& tool_or_transform);

// The tracked frames of a sequence. tools: tool or transform names (PlusTransformNameForTool); empty:
// every "<Tool>ToTracker" transform, except "<Tool>TipToTracker" of a tool also present (read as that
// tool's tip). Fields this project writes (FrameName, <Tool>Fre, <Tool>TipError, <Tool>Markers,
// StrayMarkers) are read back when present. Throws PlusSequenceError naming the field; a requested
// tool absent from every frame is an error too.
std::vector<TrackedFrame> PlusSequenceToTrackedFrames(const PlusSequence& sequence,
                                                      const std::vector<std::string>& tools = {});

// What the writer needs to know of a tool before the first frame.
struct PlusSequenceTool {
  std::string name;      // "Stylus": fields StylusToTrackerTransform, StylusToTrackerTransformStatus
  bool has_tip = false;  // also StylusTipToTrackerTransform (rotation of the tool, translation the tip)
};
std::vector<PlusSequenceTool> PlusSequenceTools(const std::vector<ToolDefinition>& tools);

// Incremental writer of a tracker-only PLUS sequence metafile, for live recordings.
//
//   PlusSequenceWriter writer("run.igs.mha", PlusSequenceTools(tools));  // creates the file
//   for (...) writer.Append(tracked_frame);                              // one frame at a time
//   writer.Close();                                                       // or let the destructor do it
//
// The file on disk is a complete, readable sequence after every Append: each frame's lines and the
// closing "ElementDataFile = LOCAL" go to the file in one write at the end of the frames, then the
// padded DimSize frame count is updated in place; so a process that stops (even killed) leaves every
// appended frame readable by PLUS, Slicer and ReadPlusSequence. Per frame and tool: <Tool>ToTracker
// transform and status (OK, or MISSING with the identity matrix: never a stale matrix marked OK), the
// tip transform for tools with a tip, and the fields Timestamp, FrameNumber, FrameName, <Tool>Fre,
// <Tool>TipError, <Tool>Markers, StrayMarkers. Numbers are written in the shortest form that reads
// back to the same double, so a round trip through JSON Lines is exact.
// Thread safety: none; call from one thread (a recorder's writer thread).
class PlusSequenceWriter {
 public:
  // Throws PlusSequenceError when the file cannot be created or a tool name is not a valid PLUS name.
  // reference: the frame the poses are in ("Tracker": StylusToTracker; "Ref" for poses relative to a
  // reference tool: StylusToRef).
  PlusSequenceWriter(const std::string& path, std::vector<PlusSequenceTool> tools,
                     const std::string& reference = "Tracker");
  ~PlusSequenceWriter();  // closes; never throws
  PlusSequenceWriter(const PlusSequenceWriter&) = delete;
  PlusSequenceWriter& operator=(const PlusSequenceWriter&) = delete;

  // Appends one frame. Tools of the frame are matched by name; a configured tool the frame lacks is
  // written MISSING; a frame tool not configured at construction is ignored. Throws PlusSequenceError
  // on a write error (the frames already written stay readable).
  void Append(const TrackedFrame& frame);
  // Flushes to disk (fsync) and closes; further Append calls throw. Idempotent.
  void Close();

  std::size_t frames_written() const { return frames_written_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<PlusSequenceTool> tools_;
  std::string to_reference_;  // "ToTracker"
  int fd_ = -1;
  std::int64_t dimsize_value_offset_ = 0;  // where the padded frame count of DimSize starts
  std::int64_t data_end_ = 0;              // end of the last frame's lines (start of ElementDataFile)
  std::size_t frames_written_ = 0;
};

// Writes a whole sequence at once (convert): the same file as PlusSequenceWriter.
void WritePlusSequence(const std::string& path, const std::vector<PlusSequenceTool>& tools,
                       const std::vector<TrackedFrame>& frames);

// Tools of a list of frames, in order of first appearance; has_tip when any frame gives that tool a tip.
std::vector<PlusSequenceTool> PlusSequenceToolsOf(const std::vector<TrackedFrame>& frames);

// True for a file name this project reads or writes as a PLUS sequence (.mha, .mhd: .igs.mha, .seq.mha).
bool IsPlusSequencePath(const std::string& path);

}  // namespace nir
