// Stereo image sequence folders (docs/interfaces.md, "Stereo image sequence"): file listing, pairing by
// name, timestamps.csv, and the simulated sequence's rig, tools and truth. Images via OpenCV imgcodecs.
#include "Sequence/sequence_folder.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "Sequence/tracking_jsonl.h"
#include "Sequence/sequence_messages.h"

namespace nir {
namespace fs = std::filesystem;

namespace {

constexpr const char* kTimestampsHeader = "name,left_timestamp_s,right_timestamp_s";

std::string LowerExtension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

bool IsImageFile(const fs::path& path) {
  const auto& accepted = AcceptedImageExtensions();
  return std::find(accepted.begin(), accepted.end(), LowerExtension(path)) != accepted.end();
}

bool StartsWithNoCase(const std::string& text, const std::string& prefix) {
  if (text.size() < prefix.size()) return false;
  for (std::size_t i = 0; i < prefix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(text[i])) != prefix[i]) return false;
  return true;
}

// The pairing name of an image: its stem, or what follows a leading side word ("left01" -> "01",
// "right_01" -> "01"), so that OpenCV's stereo samples (left01.jpg, right01.jpg) pair.
std::string PairName(const std::string& stem, const std::string& side) {
  if (!StartsWithNoCase(stem, side)) return stem;
  std::string rest = stem.substr(side.size());
  if (!rest.empty() && (rest[0] == '_' || rest[0] == '-' || rest[0] == '.')) rest.erase(0, 1);
  return rest.empty() ? stem : rest;
}

std::string AcceptedList() {
  std::string text;
  for (const auto& ext : AcceptedImageExtensions()) text += (text.empty() ? "" : " ") + ext;
  return text;
}

// pairing name -> file path, for one side (side: "left" or "right"). In a flat folder (no left/ and
// right/) only files whose name starts with the side word are taken. Two files with the same pairing
// name are an error; a folder with files but no accepted image says what it found.
std::map<std::string, std::string> ListImages(const fs::path& dir, const std::string& side, bool flat) {
  if (!fs::is_directory(dir)) throw SequenceError(dir.string() + ": missing folder");
  std::map<std::string, std::string> images;
  std::map<std::string, int> other_kinds;
  int other_files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    const std::string stem = entry.path().stem().string();
    if (flat && !StartsWithNoCase(stem, side)) continue;
    if (!stem.empty() && stem[0] == '.') continue;  // hidden files
    if (!IsImageFile(entry.path())) {
      ++other_files;
      ++other_kinds[LowerExtension(entry.path()).empty() ? "(no extension)" : LowerExtension(entry.path())];
      continue;
    }
    const std::string name = PairName(stem, side);
    if (!images.emplace(name, entry.path().string()).second)
      throw SequenceError(dir.string() + ": two images named '" + name + "' (different extensions)");
  }
  if (images.empty() && other_files > 0) {
    std::string found;
    for (const auto& [ext, count] : other_kinds)
      found += (found.empty() ? "" : ", ") + ext + ": " + std::to_string(count);
    throw SequenceError((flat ? (dir / (side + "*")).string() : dir.string()) + ": no image of a kind this reader accepts; found " +
                        std::to_string(other_files) + " file" + (other_files == 1 ? "" : "s") + " (" + found +
                        "); accepted: " + AcceptedList());
  }
  return images;
}

bool HasSideImages(const fs::path& root, const std::string& side) {
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(root, error))
    if (entry.is_regular_file() && StartsWithNoCase(entry.path().stem().string(), side)) return true;
  return false;
}

std::string Trim(std::string s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

bool ParseDouble(const std::string& text, double* value) {
  const std::string t = Trim(text);
  if (t.empty()) return false;
  std::size_t used = 0;
  try {
    *value = std::stod(t, &used);
  } catch (const std::exception&) {
    return false;
  }
  return used == t.size() && std::isfinite(*value);
}

cv::Mat ReadMono(const std::string& path, std::atomic<bool>* colour_notice_given) {
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw SequenceError(path + ": cannot read image (" + e.what() + ")");
  }
  if (image.empty()) throw SequenceError(path + ": cannot read image");
  if (image.depth() != CV_8U && image.depth() != CV_16U)
    throw SequenceError(path + ": not an 8- or 16-bit image (depth " + std::to_string(image.depth()) + ")");
  if (image.channels() == 1) return image;
  if (image.channels() != 3 && image.channels() != 4)
    throw SequenceError(path + ": " + std::to_string(image.channels()) +
                        " channels; expected mono, or colour (3 or 4 channels)");
  cv::Mat grey;
  cv::cvtColor(image, grey, image.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  if (!colour_notice_given->exchange(true))
    std::cerr << "notice: " << path << ": colour image converted to grey (and every other colour image of "
              << "this sequence)\n";
  return grey;
}

// Appends text to a file opened on first use (truncated then, appended to after a failure). A write
// that fails (disk full) is cut back to the file's previous size and thrown, so the lines already
// written stay whole and readable and the loss is reported.
void AppendText(std::ofstream& out, bool& started, const fs::path& path, const std::string& text) {
  if (!out.is_open()) {
    out.open(path, started ? std::ios::app : std::ios::trunc);
    if (!out) throw SequenceError(path.string() + ": cannot write (" + std::strerror(errno) + ")");
    started = true;
  }
  std::error_code error;
  const auto before = fs::file_size(path, error);
  out << text;
  out.flush();
  if (out) return;
  const int cause = errno;
  out.close();
  if (!error) fs::resize_file(path, before, error);
  throw SequenceError(path.string() + ": cannot write (" + std::strerror(cause) + "); earlier lines are kept");
}

}  // namespace

SequenceReader::SequenceReader(const std::string& folder) : folder_(folder) {
  const fs::path root(folder);
  if (!fs::is_directory(root)) throw SequenceError(folder + ": not a sequence folder (missing)");
  // left/ and right/, or a flat folder of left*/right* images (OpenCV's samples/data layout).
  const bool flat = !fs::exists(root / "left") && !fs::exists(root / "right") && HasSideImages(root, "left") &&
                    HasSideImages(root, "right");
  const auto left = ListImages(flat ? root : root / "left", "left", flat);
  const auto right = ListImages(flat ? root : root / "right", "right", flat);
  for (const auto& [name, path] : left)
    if (!right.count(name))
      throw SequenceError(path + ": no partner image '" + name + ".*' in " + (root / "right").string());
  for (const auto& [name, path] : right)
    if (!left.count(name))
      throw SequenceError(path + ": no partner image '" + name + ".*' in " + (root / "left").string());
  std::map<std::string, std::size_t> index_of;
  for (const auto& [name, path] : left) {  // std::map: lexicographic order
    index_of[name] = names_.size();
    names_.push_back(name);
    left_files_.push_back(path);
    right_files_.push_back(right.at(name));
  }
  timestamps_.assign(names_.size(), std::nullopt);

  const fs::path csv = root / "timestamps.csv";
  if (!fs::exists(csv)) return;
  std::ifstream in(csv);
  if (!in) throw SequenceError(csv.string() + ": cannot open");
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (Trim(line).empty()) continue;
    const std::string where = csv.string() + ":" + std::to_string(number) + ": ";
    std::vector<std::string> fields;
    std::stringstream ss(line);
    for (std::string field; std::getline(ss, field, ',');) fields.push_back(Trim(field));
    if (number == 1 && !fields.empty() && fields[0] == "name") continue;  // header
    // Live recordings add the cameras' frame ids: name,left_timestamp_s,right_timestamp_s,left_frame_id,right_frame_id.
    if (fields.size() != 3 && fields.size() != 5)
      throw SequenceError(where + "expected 3 fields '" + kTimestampsHeader + "' (or 5, with frame ids), got " +
                          std::to_string(fields.size()));
    double t_left = 0, t_right = 0;
    if (!ParseDouble(fields[1], &t_left)) throw SequenceError(where + "left_timestamp_s is not a number");
    if (!ParseDouble(fields[2], &t_right))
      throw SequenceError(where + "right_timestamp_s is not a number");
    std::string name = fields[0];
    if (!index_of.count(name)) name = fs::path(name).stem().string();  // "0007.png" is accepted too
    if (!index_of.count(name)) name = PairName(name, "left");         // "left07" too
    auto it = index_of.find(name);
    if (it == index_of.end())
      throw SequenceError(where + "frame '" + fields[0] + "' is not in left/ and right/");
    timestamps_[it->second] = std::make_pair(t_left, t_right);
  }
}

StereoFrame SequenceReader::Read(std::size_t i) const {
  if (i >= names_.size())
    throw SequenceError(folder_ + ": frame " + std::to_string(i) + " out of range (" +
                        std::to_string(names_.size()) + " frames)");
  StereoFrame frame;
  frame.name = names_[i];
  frame.index = static_cast<std::int64_t>(i);
  frame.left = ReadMono(left_files_[i], colour_notice_given_.get());
  frame.right = ReadMono(right_files_[i], colour_notice_given_.get());
  if (frame.left.size() != frame.right.size() || frame.left.type() != frame.right.type())
    throw SequenceError(right_files_[i] + ": size or depth differs from " + left_files_[i] + " (" +
                        std::to_string(frame.right.cols) + "x" + std::to_string(frame.right.rows) +
                        " vs " + std::to_string(frame.left.cols) + "x" +
                        std::to_string(frame.left.rows) + ")");
  if (timestamps_[i]) {
    frame.timestamp_left = timestamps_[i]->first;
    frame.timestamp_right = timestamps_[i]->second;
  }
  return frame;
}

bool SequenceReader::has_rig() const {
  return fs::exists(fs::path(folder_) / "rig.yml") || fs::exists(fs::path(folder_) / "rig.json");
}

StereoRig SequenceReader::LoadRig() const {
  const fs::path yml = fs::path(folder_) / "rig.yml";
  const fs::path json = fs::path(folder_) / "rig.json";
  if (fs::exists(yml)) return ::nir::LoadRig(yml.string());
  if (fs::exists(json)) return ::nir::LoadRig(json.string());
  throw SequenceError(folder_ + ": no rig.yml or rig.json");
}

bool SequenceReader::has_tools() const { return fs::is_directory(fs::path(folder_) / "tools"); }

std::vector<ToolDefinition> SequenceReader::LoadTools() const {
  const fs::path dir = fs::path(folder_) / "tools";
  if (!fs::is_directory(dir)) throw SequenceError(folder_ + ": no tools/ folder");
  return LoadToolDefinitions({dir.string()});
}

bool SequenceReader::has_truth() const { return fs::exists(fs::path(folder_) / "truth.jsonl"); }

std::vector<TrackedFrame> SequenceReader::LoadTruth() const {
  const fs::path path = fs::path(folder_) / "truth.jsonl";
  if (!fs::exists(path)) throw SequenceError(folder_ + ": no truth.jsonl");
  try {
    return ReadTrackedFrames(path.string());
  } catch (const std::runtime_error& e) {
    throw SequenceError(e.what());
  }
}

const std::vector<std::string>& AcceptedImageExtensions() {
  // What OpenCV's imgcodecs decodes (cv::imread documentation), less the float-only HDR/EXR/PFM kinds.
  static const std::vector<std::string> accepted = {".png", ".tif", ".tiff", ".jpg", ".jpeg", ".jpe", ".bmp", ".dib",
                                                    ".pgm", ".pbm", ".ppm", ".pnm", ".pxm", ".webp", ".jp2",
                                                    ".sr", ".ras"};
  return accepted;
}

std::string NoFramesMessage(const std::string& folder) {
  return folder + ": sequence has no frames (no image in left/ and right/; accepted: " + AcceptedList() + ")";
}

struct SequenceWriter::Files {
  std::ofstream timestamps;
  std::ofstream truth;
  bool timestamps_started = false, truth_started = false;
};

SequenceWriter::SequenceWriter(const std::string& folder) : folder_(folder), files_(new Files) {
  std::error_code error;
  for (const char* side : {"left", "right"}) {
    fs::create_directories(fs::path(folder) / side, error);
    if (error)
      throw SequenceError((fs::path(folder) / side).string() + ": cannot create (" + error.message() +
                          ")");
  }
}

SequenceWriter::~SequenceWriter() = default;

void SequenceWriter::Write(const StereoFrame& frame) {
  for (const cv::Mat* image : {&frame.left, &frame.right})
    if (image->empty() || image->channels() != 1 ||
        (image->depth() != CV_8U && image->depth() != CV_16U))
      throw SequenceError(folder_ + ": frame '" + frame.name + "' is not a mono 8- or 16-bit pair");
  std::string name = frame.name;
  if (name.empty()) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%06lld", static_cast<long long>(frame.index));
    name = buffer;
  }
  const fs::path root(folder_);
  // A frame is written whole or not at all: a failed image (disk full) takes its partner with it, so
  // that the folder stays a readable sequence of the frames before it.
  const auto remove_frame = [&] {
    std::error_code ignored;
    for (const char* side : {"left", "right"}) fs::remove(root / side / (name + ".png"), ignored);
  };
  for (const auto& [side, image] : {std::pair<const char*, const cv::Mat*>{"left", &frame.left},
                                    {"right", &frame.right}}) {
    const std::string path = (root / side / (name + ".png")).string();
    bool ok = false;
    try {
      ok = cv::imwrite(path, *image);
    } catch (const cv::Exception& e) {
      remove_frame();
      throw SequenceError(path + ": cannot write (" + e.what() + ")");
    }
    if (!ok) {
      remove_frame();
      throw SequenceError(path + ": cannot write (disk full?); earlier frames are kept");
    }
  }
  std::string header;
  if (!files_->timestamps_started) {
    with_frame_ids_ = frame.frame_id_left && frame.frame_id_right;
    header = std::string(kTimestampsHeader) + (with_frame_ids_ ? ",left_frame_id,right_frame_id" : "") + "\n";
  }
  char line[160];
  if (with_frame_ids_)
    std::snprintf(line, sizeof line, ",%.9f,%.9f,%llu,%llu\n", frame.timestamp_left, frame.timestamp_right,
                  static_cast<unsigned long long>(frame.frame_id_left.value_or(0)),
                  static_cast<unsigned long long>(frame.frame_id_right.value_or(0)));
  else
    std::snprintf(line, sizeof line, ",%.9f,%.9f\n", frame.timestamp_left, frame.timestamp_right);
  try {
    AppendText(files_->timestamps, files_->timestamps_started, root / "timestamps.csv", header + name + line);
  } catch (const SequenceError&) {
    remove_frame();
    throw;
  }
}

void SequenceWriter::WriteRig(const StereoRig& rig) {
  SaveRig(rig, (fs::path(folder_) / "rig.yml").string());
}

void SequenceWriter::WriteTools(const std::vector<ToolDefinition>& tools) {
  const fs::path dir = fs::path(folder_) / "tools";
  std::error_code error;
  fs::create_directories(dir, error);
  if (error) throw SequenceError(dir.string() + ": cannot create (" + error.message() + ")");
  for (const ToolDefinition& tool : tools)
    SaveToolDefinition(tool, (dir / (tool.name + ".json")).string());
}

void SequenceWriter::AppendTruth(const TrackedFrame& truth) {
  AppendText(files_->truth, files_->truth_started, fs::path(folder_) / "truth.jsonl",
             TrackedFrameToJsonLine(truth) + "\n");
}

}  // namespace nir
