// Recording of the live stream into a sequence folder (docs/interfaces.md, "Stereo image sequence"),
// started and stopped by the StartRecording / StopRecording commands (PlusLib
// src/PlusServer/Commands/vtkPlusStartStopRecordingCommand.cxx; PlusServer's VirtualCapture device).
//
// A recording is <root>/<name>/ with left/, right/, timestamps.csv (the frames' UTC capture times,
// the same times the OpenIGTLink stream carries), rig.yml, tools/ and tracking.jsonl (the tracked
// frames as `nirtrack track` writes them), so `nirtrack track --input` and `view` replay it, and
// <name>.igs.mha, the same poses as a PLUS sequence metafile that Slicer's Sequences module opens
// (Sequence/plus_sequence_file.h; complete after every frame).
// <name> is the client's file name, PLUS extensions (.igs.mha, .mha, .nrrd, ...) removed; it must
// stay inside <root> and must not exist yet.
//
// Offer() is called on the pipeline's processing thread and never blocks on the disk: frames go into
// a bounded queue drained by a writer thread; a frame that finds the queue full is dropped and
// counted.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Geometry/tool_pose.h"
#include "Sequence/stereo_frame.h"

namespace nir {

class RecordingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RecordingSummary {
  std::string folder;               // absolute path of the recording
  std::uint64_t frames_written = 0;
  std::uint64_t frames_dropped = 0;  // the queue was full
  std::string error;                 // a write failure that ended the recording early, if any
};

class LiveRecorder {
 public:
  // `root` must be an existing folder (checked here: RecordingError otherwise). `reference`: the frame
  // the poses are in, for the PLUS sequence's transform names ("Tracker", or the reference tool).
  LiveRecorder(std::string root, StereoRig rig, std::vector<ToolDefinition> tools, std::size_t queue_frames = 64,
               std::string reference = "Tracker");
  ~LiveRecorder();  // stops a recording in progress
  LiveRecorder(const LiveRecorder&) = delete;
  LiveRecorder& operator=(const LiveRecorder&) = delete;

  // The folder a file name maps to, or RecordingError saying why it is refused (empty, absolute, ..,
  // outside the root, already there).
  std::string ResolveFolder(const std::string& file_name) const;
  // Creates the folder, writes rig.yml and tools/, starts the writer. Empty `file_name`: a name from
  // the current UTC time. Throws RecordingError (already recording, refused name, cannot write).
  std::string Start(const std::string& file_name);
  // Waits for the queued frames to be written and closes the recording. Throws RecordingError when
  // nothing is being recorded.
  RecordingSummary Stop();
  bool recording() const { return recording_; }
  std::uint64_t frames_accepted() const { return accepted_; }
  const std::string& root() const { return root_; }

  // Pipeline thread: queues one frame (images copied) if a recording is in progress.
  void Offer(const StereoFrame& stereo, const TrackedFrame& tracked);

 private:
  struct Item {
    StereoFrame stereo;
    TrackedFrame tracked;
  };
  void WriterLoop(std::string folder);

  std::string root_;
  StereoRig rig_;
  std::vector<ToolDefinition> tools_;
  std::string reference_;
  std::size_t queue_frames_;
  std::mutex control_mutex_;  // Start / Stop
  std::atomic<bool> recording_{false};
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Item> queue_;
  bool closing_ = false;
  std::thread writer_;
  std::string folder_;
  std::uint64_t next_index_ = 0;
  std::atomic<std::uint64_t> accepted_{0}, dropped_{0}, written_{0};
  std::string write_error_;  // guarded by mutex_
};

}  // namespace nir
