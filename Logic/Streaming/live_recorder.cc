// Live recording into a sequence folder (see live_recorder.h).
#include "Streaming/live_recorder.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>

#include "Sequence/plus_sequence_file.h"
#include "Sequence/sequence_folder.h"
#include "Sequence/tracking_jsonl.h"

namespace nir {
namespace fs = std::filesystem;

namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// PLUS clients name a sequence file (vtkPlusVirtualCapture); the recording is a folder.
std::string WithoutPlusExtension(std::string name) {
  for (const char* ext : {".igs.mha", ".igs.mhd", ".igs.nrrd", ".seq.mha", ".mha", ".mhd", ".nrrd", ".nhdr"}) {
    if (EndsWith(name, ext)) {
      name.resize(name.size() - std::string(ext).size());
      break;
    }
  }
  return name;
}

std::string UtcName() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[64];
  std::strftime(buffer, sizeof buffer, "Recording_%Y%m%d_%H%M%S", &tm);
  return buffer;
}

}  // namespace

LiveRecorder::LiveRecorder(std::string root, StereoRig rig, std::vector<ToolDefinition> tools,
                           std::size_t queue_frames, std::string reference)
    : rig_(std::move(rig)),
      tools_(std::move(tools)),
      reference_(std::move(reference)),
      queue_frames_(std::max<std::size_t>(1, queue_frames)) {
  std::error_code error;
  if (root.empty() || !fs::is_directory(root, error))
    throw RecordingError("recordings folder '" + root + "' does not exist (create it first)");
  root_ = fs::canonical(root, error).string();
  if (error) throw RecordingError("recordings folder '" + root + "': " + error.message());
}

LiveRecorder::~LiveRecorder() {
  if (recording_) {
    try {
      Stop();
    } catch (const std::exception& e) {
      spdlog::error("recording: {}", e.what());
    }
  }
}

std::string LiveRecorder::ResolveFolder(const std::string& file_name) const {
  const std::string name = WithoutPlusExtension(file_name);
  if (name.empty()) throw RecordingError("the file name is empty");
  for (char c : name)
    if (static_cast<unsigned char>(c) < 0x20 || c == '\\')
      throw RecordingError("the file name '" + file_name + "' has a control character or a backslash");
  const fs::path relative(name);
  if (relative.is_absolute() || relative.has_root_name() || relative.has_root_directory())
    throw RecordingError("the file name '" + file_name + "' is an absolute path; give a name inside the recordings folder");
  for (const auto& part : relative)
    if (part == "..")
      throw RecordingError("the file name '" + file_name + "' leaves the recordings folder (..)");
  // Symbolic links inside the root could still lead out: compare the resolved paths.
  std::error_code error;
  const fs::path target = fs::weakly_canonical(fs::path(root_) / relative, error);
  if (error) throw RecordingError("the file name '" + file_name + "': " + error.message());
  const std::string root_prefix = root_ + "/";
  if (target.string().compare(0, root_prefix.size(), root_prefix) != 0)
    throw RecordingError("the file name '" + file_name + "' leaves the recordings folder");
  if (fs::exists(target, error))
    throw RecordingError("'" + target.string() + "' already exists (recordings are never overwritten)");
  return target.string();
}

std::string LiveRecorder::Start(const std::string& file_name) {
  std::lock_guard<std::mutex> control(control_mutex_);
  if (recording_) throw RecordingError("Recording to file is already in progress.");
  const std::string folder = ResolveFolder(file_name.empty() ? UtcName() : file_name);
  try {
    SequenceWriter writer(folder);  // left/, right/
    writer.WriteRig(rig_);
    writer.WriteTools(tools_);
  } catch (const std::exception& e) {
    throw RecordingError(std::string("cannot create the recording: ") + e.what());
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.clear();
    closing_ = false;
    write_error_.clear();
  }
  folder_ = folder;
  next_index_ = 0;
  accepted_ = dropped_ = written_ = 0;
  writer_ = std::thread([this, folder] { WriterLoop(folder); });
  recording_ = true;
  spdlog::info("recording into {}", folder);
  return folder;
}

RecordingSummary LiveRecorder::Stop() {
  std::lock_guard<std::mutex> control(control_mutex_);
  if (!recording_) throw RecordingError("No recording is in progress.");
  recording_ = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closing_ = true;
  }
  cv_.notify_all();
  if (writer_.joinable()) writer_.join();
  RecordingSummary summary;
  summary.folder = folder_;
  summary.frames_written = written_;
  summary.frames_dropped = dropped_;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    summary.error = write_error_;
  }
  spdlog::info("recording {}: {} frames written, {} dropped", folder_, summary.frames_written, summary.frames_dropped);
  return summary;
}

void LiveRecorder::Offer(const StereoFrame& stereo, const TrackedFrame& tracked) {
  if (!recording_) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closing_ || queue_.size() >= queue_frames_ || !write_error_.empty()) {
      ++dropped_;
      return;
    }
  }
  // Copied outside the lock: the source may reuse its buffers once Next() is called again.
  Item item;
  item.stereo.left = stereo.left.clone();
  item.stereo.right = stereo.right.clone();
  // The frame's time is its UTC capture time (the one the stream sent), for both images.
  item.stereo.timestamp_left = item.stereo.timestamp_right = tracked.timestamp;
  item.tracked = tracked;
  {
    // The writer holds the lock only to pop an item, never while writing. Only this thread adds, so
    // the room seen above is still there.
    std::lock_guard<std::mutex> lock(mutex_);
    if (closing_) {
      ++dropped_;
      return;
    }
    char name[32];
    std::snprintf(name, sizeof name, "%06llu", static_cast<unsigned long long>(next_index_));
    item.stereo.index = static_cast<std::int64_t>(next_index_++);
    item.stereo.name = name;
    item.tracked.frame = name;
    queue_.push_back(std::move(item));
    ++accepted_;
  }
  cv_.notify_one();
}

void LiveRecorder::WriterLoop(std::string folder) {
  std::unique_ptr<SequenceWriter> writer;
  std::unique_ptr<PlusSequenceWriter> plus;  // <name>.igs.mha beside the images: Slicer opens it
  std::ofstream tracking;
  try {
    writer = std::make_unique<SequenceWriter>(folder);
    tracking.open(fs::path(folder) / "tracking.jsonl");
    if (!tracking) throw SequenceError(folder + "/tracking.jsonl: cannot write");
    const std::string plus_path = (fs::path(folder) / (fs::path(folder).filename().string() + ".igs.mha")).string();
    plus = std::make_unique<PlusSequenceWriter>(plus_path, PlusSequenceTools(tools_), reference_);
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(mutex_);
    write_error_ = e.what();
    spdlog::error("recording: {}", write_error_);
    return;
  }
  while (true) {
    Item item;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return closing_ || !queue_.empty(); });
      if (queue_.empty()) break;  // closing and drained
      item = std::move(queue_.front());
      queue_.pop_front();
    }
    try {
      writer->Write(item.stereo);
      tracking << TrackedFrameToJsonLine(item.tracked) << "\n";
      tracking.flush();
      plus->Append(item.tracked);  // complete and readable after every frame
      ++written_;
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      write_error_ = e.what();
      dropped_ += queue_.size() + 1;  // the frame that failed and those queued behind it are lost
      queue_.clear();
      spdlog::error("recording stopped writing: {}", write_error_);
      break;
    }
  }
}

}  // namespace nir
