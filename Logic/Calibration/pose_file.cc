// Pose files for pivot calibration: formats of docs/interfaces.md (`nirtrack pivot`).
#include "Calibration/pose_file.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "Sequence/plus_sequence_file.h"
#include "Sequence/tracking_jsonl.h"

namespace nir {
namespace {

namespace fs = std::filesystem;

std::vector<double> Numbers(const std::string& text, const std::string& where) {
  std::string cleaned = text;
  for (char& c : cleaned) {
    if (c == ',' || c == ';' || c == '[' || c == ']' || c == '\t' || c == '\r') c = ' ';
  }
  std::istringstream stream(cleaned);
  std::vector<double> values;
  std::string token;
  while (stream >> token) {
    try {
      std::size_t used = 0;
      values.push_back(std::stod(token, &used));
      if (used != token.size()) throw std::invalid_argument(token);
    } catch (const std::exception&) {
      throw PoseFileError(where + ": '" + token + "' is not a number");
    }
  }
  return values;
}

bool LooksNumeric(const std::string& line) {
  for (char c : line) {
    if (std::isalpha(static_cast<unsigned char>(c)) && c != 'e' && c != 'E') return false;
  }
  return true;
}

std::string ReadAll(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw PoseFileError(path + ": cannot be read");
  std::stringstream buffer;
  buffer << file.rdbuf();
  return buffer.str();
}

}  // namespace

Eigen::Isometry3d ParsePoseMatrix(const std::string& text, const std::string& where) {
  const std::vector<double> values = Numbers(text, where);
  if (values.size() != 16) {
    throw PoseFileError(where + ": " + std::to_string(values.size()) +
                        " numbers, expected 16 (a row-major 4x4 matrix)");
  }
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = values[i];
  if (!m.allFinite()) throw PoseFileError(where + ": non-finite value");
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9) {
    throw PoseFileError(where + ": last row must be 0 0 0 1");
  }
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double off = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > 1e-3 || r.determinant() <= 0.0) {
    std::ostringstream message;
    message << where << ": rotation part is not a rotation (max |R^T R - I| = " << off << ")";
    throw PoseFileError(message.str());
  }
  // Printed matrices carry rounding: project onto the nearest rotation (Higham 1989).
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = svd.matrixU() * svd.matrixV().transpose();
  pose.translation() = m.topRightCorner<3, 1>();
  return pose;
}

LoadedPoses LoadPoses(const std::string& path, const std::string& tool_name) {
  LoadedPoses loaded;
  std::error_code error;
  if (!fs::exists(path, error)) throw PoseFileError(path + ": no such file or folder");
  if (fs::is_directory(path, error)) {
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(path)) {
      if (entry.is_regular_file() && entry.path().filename().string()[0] != '.') {
        files.push_back(entry.path());
      }
    }
    std::sort(files.begin(), files.end());
    for (const auto& file : files) {
      loaded.tracker_from_tool.push_back(ParsePoseMatrix(ReadAll(file.string()), file.string()));
      loaded.labels.push_back(file.filename().string());
    }
    if (files.empty()) throw PoseFileError(path + ": folder holds no matrix files");
    return loaded;
  }
  if (IsPlusSequencePath(path)) {
    // PLUS sequence metafile: the tool's transform per frame; frames whose status is not OK skipped.
    try {
      const PlusSequence sequence = ReadPlusSequence(path);
      std::string tool = tool_name;
      if (tool.empty()) {
        std::vector<std::string> candidates;
        for (const auto& name : sequence.transform_names)
          if (name.size() > 9 && name.compare(name.size() - 9, 9, "ToTracker") == 0) candidates.push_back(name);
        if (candidates.size() != 1) {
          std::string listed;
          for (const auto& name : sequence.transform_names) listed += (listed.empty() ? "" : ", ") + name;
          throw PoseFileError(path + ": choose the transform with --tool (the file has: " + listed + ")");
        }
        tool = candidates.front();
      }
      const std::string transform = PlusTransformNameForTool(tool);
      if (std::find(sequence.transform_names.begin(), sequence.transform_names.end(), transform) ==
          sequence.transform_names.end())
        throw PoseFileError(path + ": no " + transform + "Transform field");
      for (const PlusFrame& frame : sequence.frames) {
        const auto pose = PlusTransform(sequence, frame, transform);
        if (!pose) {
          ++loaded.skipped_not_visible;
          continue;
        }
        loaded.tracker_from_tool.push_back(*pose);
        auto name = frame.fields.find("FrameName");
        loaded.labels.push_back(name != frame.fields.end() ? name->second : "frame " + std::to_string(frame.number));
      }
    } catch (const PlusSequenceError& e) {
      throw PoseFileError(e.what());
    }
    if (loaded.tracker_from_tool.empty()) throw PoseFileError(path + ": no frame where the tool is visible");
    return loaded;
  }
  const std::string extension = fs::path(path).extension().string();
  if (extension == ".jsonl" || extension == ".json") {
    if (tool_name.empty()) {
      throw PoseFileError(path + ": a JSON Lines tracking output needs the tool's name (--tool)");
    }
    std::vector<TrackedFrame> frames;
    try {
      frames = ReadTrackedFrames(path);
    } catch (const std::runtime_error& e) {  // names the file and line already
      throw PoseFileError(e.what());
    }
    bool tool_seen = false;
    for (const auto& frame : frames) {
      for (const auto& tool : frame.tools) {
        if (tool.name != tool_name) continue;
        tool_seen = true;
        if (!tool.visible) {
          ++loaded.skipped_not_visible;
          continue;
        }
        loaded.tracker_from_tool.push_back(tool.tracker_from_tool);
        loaded.labels.push_back(frame.frame);
      }
    }
    if (!tool_seen) throw PoseFileError(path + ": no tool named '" + tool_name + "'");
    return loaded;
  }
  std::ifstream file(path);
  if (!file) throw PoseFileError(path + ": cannot be read");
  std::string line;
  int line_number = 0;
  bool first_content = true;
  while (std::getline(file, line)) {
    ++line_number;
    const auto start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    if (first_content && !LooksNumeric(line)) {  // header
      first_content = false;
      continue;
    }
    first_content = false;
    const std::string where = path + ":" + std::to_string(line_number);
    loaded.tracker_from_tool.push_back(ParsePoseMatrix(line, where));
    loaded.labels.push_back("line " + std::to_string(line_number));
  }
  if (loaded.tracker_from_tool.empty()) throw PoseFileError(path + ": no poses");
  return loaded;
}

}  // namespace nir
