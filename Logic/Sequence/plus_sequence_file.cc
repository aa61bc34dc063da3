// PLUS sequence metafiles: header reader (IGSIO vtkIGSIOMetaImageSequenceIO::ReadImageHeader, Slicer
// vtkMRMLLinearTransformSequenceStorageNode::ReadSequenceFileTransforms) and an incremental tracker-only
// writer (the layout of Slicer's WriteSequenceMetafileTransforms, with PLUS's padded DimSize so the frame
// count can be updated in place, as vtkIGSIOMetaImageSequenceIO::UpdateFieldInImageHeader does).
#include "Sequence/plus_sequence_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

namespace nir {
namespace {

constexpr const char* kFramePrefix = "Seq_Frame";
constexpr const char* kTrailer = "ElementDataFile = LOCAL\n";
constexpr int kDimSizeCountWidth = 12;  // padded frame count, updated in place

std::string Trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

bool EqualsNoCase(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i])))
      return false;
  return true;
}

bool StartsWithNoCase(const std::string& text, const std::string& prefix) {
  return text.size() >= prefix.size() && EqualsNoCase(text.substr(0, prefix.size()), prefix);
}

bool EndsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() && text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Shortest text that reads back to the same double (std::to_chars), "nan" for NaN.
std::string Number(double value) {
  if (std::isnan(value)) return "nan";
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

std::string FramePrefix(std::size_t index) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%s%04zu_", kFramePrefix, index);
  return buffer;
}

std::string MatrixText(const Eigen::Matrix4d& m) {
  std::string text;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) text += (text.empty() ? "" : " ") + Number(m(r, c));
  return text;
}

// Whitespace-separated numbers; "nan" allowed only when allow_nan.
std::vector<double> ParseNumbers(const std::string& text, const std::string& where, bool allow_nan) {
  std::vector<double> values;
  std::istringstream stream(text);
  std::string token;
  while (stream >> token) {
    double value = 0;
    const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
    if (result.ec != std::errc() || result.ptr != token.data() + token.size())
      throw PlusSequenceError(where + ": '" + token + "' is not a number");
    if (std::isnan(value) ? !allow_nan : !std::isfinite(value))
      throw PlusSequenceError(where + ": '" + token + "' is not finite");
    values.push_back(value);
  }
  return values;
}

std::string Where(const PlusSequence& sequence, const PlusFrame& frame, const std::string& field) {
  auto line = frame.lines.find(field);
  char prefix[32];
  std::snprintf(prefix, sizeof prefix, "%s%04d_", kFramePrefix, frame.number);
  return sequence.path + (line != frame.lines.end() ? ":" + std::to_string(line->second) : "") + ": " + prefix +
         field;
}

const std::string* Field(const PlusFrame& frame, const std::string& name) {
  auto it = frame.fields.find(name);
  return it == frame.fields.end() ? nullptr : &it->second;
}

double NumberField(const PlusSequence& sequence, const PlusFrame& frame, const std::string& name) {
  const std::string* text = Field(frame, name);
  if (!text) throw PlusSequenceError(Where(sequence, frame, name) + ": missing");
  const std::vector<double> values = ParseNumbers(*text, Where(sequence, frame, name), false);
  if (values.size() != 1)
    throw PlusSequenceError(Where(sequence, frame, name) + ": expected one number, got " +
                            std::to_string(values.size()));
  return values[0];
}

std::vector<Eigen::Vector3d> PointsField(const PlusSequence& sequence, const PlusFrame& frame,
                                         const std::string& name, bool allow_nan) {
  const std::string* text = Field(frame, name);
  if (!text) return {};
  const std::vector<double> values = ParseNumbers(*text, Where(sequence, frame, name), allow_nan);
  if (values.size() % 3 != 0)
    throw PlusSequenceError(Where(sequence, frame, name) + ": " + std::to_string(values.size()) +
                            " numbers, expected x y z per point");
  std::vector<Eigen::Vector3d> points;
  for (std::size_t i = 0; i < values.size(); i += 3) points.emplace_back(values[i], values[i + 1], values[i + 2]);
  return points;
}

void WriteAllAt(int fd, const std::string& data, std::int64_t offset, const std::string& path) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::pwrite(fd, data.data() + done, data.size() - done, static_cast<off_t>(offset + done));
    if (n < 0) {
      if (errno == EINTR) continue;
      throw PlusSequenceError(path + ": write failed (" + std::strerror(errno) + ")");
    }
    done += static_cast<std::size_t>(n);
  }
}

// "StylusToTracker" -> "Stylus": what precedes the first "To" followed by an upper-case letter.
std::string ToolOfTransform(const std::string& transform) {
  for (std::size_t i = 1; i + 2 < transform.size(); ++i)
    if (transform.compare(i, 2, "To") == 0 && std::isupper(static_cast<unsigned char>(transform[i + 2])))
      return transform.substr(0, i);
  return transform;
}

std::string PaddedCount(std::size_t count) {
  std::string text = std::to_string(count);
  return std::string(kDimSizeCountWidth - text.size(), ' ') + text;
}

}  // namespace

bool IsPlusSequencePath(const std::string& path) {
  std::string lower = path;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  return EndsWith(lower, ".mha") || EndsWith(lower, ".mhd");
}

PlusSequence ReadPlusSequence(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw PlusSequenceError(path + ": cannot open");
  PlusSequence sequence;
  sequence.path = path;
  std::map<int, PlusFrame> frames;
  std::set<std::string> transform_seen;
  bool first = true;
  bool ended = false;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string where = path + ":" + std::to_string(number);
    if (line.size() > 1 << 20) throw PlusSequenceError(where + ": header line too long (not a sequence metafile?)");
    if (Trim(line).empty()) continue;
    const auto equal = line.find('=');
    if (equal == std::string::npos) {
      if (in.eof() && !first)  // a last line cut short
        throw PlusSequenceError(path + ": ElementDataFile: missing (the header is truncated at line " +
                                std::to_string(number) + ")");
      throw PlusSequenceError(where + ": expected 'name = value'" +
                              std::string(first ? " (not a MetaImage sequence file)" : ""));
    }
    const std::string name = Trim(line.substr(0, equal));
    const std::string value = Trim(line.substr(equal + 1));
    if (first) {
      if (name != "ObjectType" || value != "Image")
        throw PlusSequenceError(where + ": ObjectType: expected 'ObjectType = Image' as the first line");
      first = false;
    }
    if (!StartsWithNoCase(name, kFramePrefix)) {
      sequence.header[name] = value;
      if (name == "ElementDataFile") {  // the last header field: pixel data (if any) follows, skipped
        ended = true;
        break;
      }
      continue;
    }
    const std::string rest = name.substr(std::strlen(kFramePrefix));
    const auto underscore = rest.find('_');
    const std::string digits = rest.substr(0, underscore);
    if (underscore == std::string::npos || digits.empty() || underscore + 1 >= rest.size() ||
        !std::all_of(digits.begin(), digits.end(), [](unsigned char c) { return std::isdigit(c); }) ||
        digits.size() > 9)
      throw PlusSequenceError(where + ": " + name + ": expected Seq_Frame<number>_<field>");
    const int frame_number = std::stoi(digits);
    const std::string field = rest.substr(underscore + 1);
    PlusFrame& frame = frames[frame_number];
    frame.number = frame_number;
    if (!frame.fields.emplace(field, value).second)
      throw PlusSequenceError(where + ": " + name + ": given twice");
    frame.lines[field] = number;
    if (EndsWith(field, "Transform") && field.size() > 9) {
      const std::string transform = field.substr(0, field.size() - 9);
      if (transform_seen.insert(transform).second) sequence.transform_names.push_back(transform);
    }
  }
  if (first) throw PlusSequenceError(path + ": empty file (not a sequence metafile)");
  if (!ended) throw PlusSequenceError(path + ": ElementDataFile: missing (the header is truncated)");
  if (frames.empty()) throw PlusSequenceError(path + ": Seq_Frame fields: none (no frame)");
  for (auto& [number, frame] : frames) sequence.frames.push_back(std::move(frame));
  if (auto it = sequence.header.find("DimSize"); it != sequence.header.end()) {
    std::istringstream dims(it->second);
    long long x = 0, y = 0;
    if (dims >> x >> y) sequence.has_image_data = x > 0 && y > 0 && x * y > 1;
  }
  return sequence;
}

std::optional<Eigen::Isometry3d> PlusTransform(const PlusSequence& sequence, const PlusFrame& frame,
                                               const std::string& transform_name) {
  const std::string field = transform_name + "Transform";
  const std::string* value = Field(frame, field);
  if (!value) return std::nullopt;
  // IGSIO igsioTrackedFrame::GetFrameTransformStatus: a missing status is TOOL_INVALID.
  const std::string* status = Field(frame, field + "Status");
  if (!status || !EqualsNoCase(*status, "OK")) return std::nullopt;
  const std::string where = Where(sequence, frame, field);
  const std::vector<double> values = ParseNumbers(*value, where, false);
  if (values.size() != 16)
    throw PlusSequenceError(where + ": " + std::to_string(values.size()) + " numbers, expected 16 (row-major 4x4)");
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = values[i];
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
    throw PlusSequenceError(where + ": last row must be 0 0 0 1");
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double off = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > 1e-3 || r.determinant() <= 0) {
    char detail[96];
    std::snprintf(detail, sizeof detail, " (max |R^T R - I| = %.3g, det %.3g)", off, r.determinant());
    throw PlusSequenceError(where + ": status OK but not a rigid transform" + detail);
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  // Printed with few digits (PLUS writes 6), a rotation is off by up to ~1e-4: project it onto the
  // nearest rotation (Higham 1989, as Calibration/pose_file.cc does). Rotations written in full (this
  // project's files) are kept bit for bit.
  if (off > 1e-9) {
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
    pose.linear() = svd.matrixU() * svd.matrixV().transpose();
  } else {
    pose.linear() = r;
  }
  pose.translation() = m.topRightCorner<3, 1>();
  return pose;
}

std::string PlusTransformNameForTool(const std::string& tool_or_transform) {
  std::string name = tool_or_transform;
  if (EndsWith(name, "Transform") && name.size() > 9) name.resize(name.size() - 9);
  for (std::size_t i = 0; i + 2 < name.size(); ++i)
    if (name.compare(i, 2, "To") == 0 && std::isupper(static_cast<unsigned char>(name[i + 2]))) return name;
  return name + "ToTracker";
}

std::vector<TrackedFrame> PlusSequenceToTrackedFrames(const PlusSequence& sequence,
                                                      const std::vector<std::string>& tools) {
  std::vector<std::string> transforms;
  if (tools.empty()) {
    std::set<std::string> all(sequence.transform_names.begin(), sequence.transform_names.end());
    for (const std::string& name : sequence.transform_names) {
      if (!EndsWith(name, "ToTracker")) continue;
      const std::string tool = name.substr(0, name.size() - 9);
      if (EndsWith(tool, "Tip") && all.count(tool.substr(0, tool.size() - 3) + "ToTracker")) continue;
      transforms.push_back(name);
    }
    if (transforms.empty()) {
      std::string names;
      for (const auto& n : sequence.transform_names) names += (names.empty() ? "" : ", ") + n;
      throw PlusSequenceError(sequence.path + ": no <Tool>ToTrackerTransform field (transforms: " +
                              (names.empty() ? "none" : names) + ")");
    }
  } else {
    for (const std::string& tool : tools) {
      const std::string name = PlusTransformNameForTool(tool);
      if (std::find(sequence.transform_names.begin(), sequence.transform_names.end(), name) ==
          sequence.transform_names.end()) {
        std::string names;
        for (const auto& n : sequence.transform_names) names += (names.empty() ? "" : ", ") + n;
        throw PlusSequenceError(sequence.path + ": " + name + "Transform: in no frame (transforms: " +
                                (names.empty() ? "none" : names) + ")");
      }
      transforms.push_back(name);
    }
  }

  std::vector<TrackedFrame> result;
  result.reserve(sequence.frames.size());
  for (const PlusFrame& plus : sequence.frames) {
    TrackedFrame frame;
    if (const std::string* name = Field(plus, "FrameName")) {
      frame.frame = *name;
    } else {
      char buffer[16];
      std::snprintf(buffer, sizeof buffer, "%04d", plus.number);
      frame.frame = buffer;
    }
    frame.timestamp = NumberField(sequence, plus, "Timestamp");
    for (const std::string& transform : transforms) {
      const std::string tool = ToolOfTransform(transform);
      ToolPose pose;
      pose.name = tool;
      const auto tracker_from_tool = PlusTransform(sequence, plus, transform);
      pose.visible = tracker_from_tool.has_value();
      if (pose.visible) {
        pose.tracker_from_tool = *tracker_from_tool;
        const std::string reference = transform.substr(tool.size());  // "ToTracker"
        if (auto tip = PlusTransform(sequence, plus, tool + "Tip" + reference)) pose.tip = tip->translation();
        if (Field(plus, tool + "Fre")) pose.fre_mm = NumberField(sequence, plus, tool + "Fre");
        if (Field(plus, tool + "TipError")) pose.tip_error_mm = NumberField(sequence, plus, tool + "TipError");
      }
      for (const Eigen::Vector3d& marker : PointsField(sequence, plus, tool + "Markers", true)) {
        if (marker.array().isNaN().any())
          pose.markers.emplace_back(std::nullopt);
        else
          pose.markers.emplace_back(marker);
      }
      frame.tools.push_back(std::move(pose));
    }
    frame.stray_markers = PointsField(sequence, plus, "StrayMarkers", false);
    result.push_back(std::move(frame));
  }
  return result;
}

std::vector<PlusSequenceTool> PlusSequenceTools(const std::vector<ToolDefinition>& tools) {
  std::vector<PlusSequenceTool> result;
  for (const ToolDefinition& tool : tools) result.push_back({tool.name, tool.tip.has_value()});
  return result;
}

std::vector<PlusSequenceTool> PlusSequenceToolsOf(const std::vector<TrackedFrame>& frames) {
  std::vector<PlusSequenceTool> result;
  for (const TrackedFrame& frame : frames)
    for (const ToolPose& pose : frame.tools) {
      auto it = std::find_if(result.begin(), result.end(), [&](const auto& t) { return t.name == pose.name; });
      if (it == result.end()) it = result.insert(result.end(), PlusSequenceTool{pose.name, false});
      it->has_tip = it->has_tip || pose.tip.has_value();
    }
  return result;
}

PlusSequenceWriter::PlusSequenceWriter(const std::string& path, std::vector<PlusSequenceTool> tools,
                                       const std::string& reference)
    : path_(path), tools_(std::move(tools)), to_reference_("To" + reference) {
  if (!IsValidToolName(reference) && reference != "Tracker")
    throw PlusSequenceError(path + ": reference '" + reference + "' is not a PLUS frame name");
  std::set<std::string> names;
  for (const auto& tool : tools_) {
    if (!IsValidToolName(tool.name))
      throw PlusSequenceError(path + ": tool name '" + tool.name + "' is not a PLUS frame name");
    if (!names.insert(tool.name).second) throw PlusSequenceError(path + ": tool '" + tool.name + "' given twice");
  }
  std::string frame_fields = "FrameNumber Timestamp FrameName";
  for (const auto& tool : tools_) {
    frame_fields += " " + tool.name + to_reference_ + "Transform " + tool.name + to_reference_ + "TransformStatus";
    if (tool.has_tip)
      frame_fields += " " + tool.name + "Tip" + to_reference_ + "Transform " + tool.name + "Tip" + to_reference_ + "TransformStatus " +
                      tool.name + "TipError";
    frame_fields += " " + tool.name + "Fre " + tool.name + "Markers";
  }
  frame_fields += " StrayMarkers";
  // Field order of vtkIGSIOMetaImageSequenceIO::WriteInitialImageHeader: ObjectType, NDims first,
  // ElementDataFile last.
  std::string header =
      "ObjectType = Image\nNDims = 3\nAnatomicalOrientation = RAI\nBinaryData = True\n"
      "BinaryDataByteOrderMSB = False\nCompressedData = False\nCenterOfRotation = 0 0 0\n"
      "ElementSpacing = 1 1 1\nOffset = 0 0 0\nTransformMatrix = 1 0 0 0 1 0 0 0 1\n"
      "ElementType = MET_UCHAR\nKinds = domain domain list\n";
  header += tools_.empty() ? std::string("CustomFieldNames = \n")
                           : "CustomFieldNames = DefaultFrameTransformName\nDefaultFrameTransformName = " +
                                 tools_.front().name + to_reference_ + "Transform\n";
  header += "CustomFrameFieldNames = " + frame_fields + "\n";
  header += "DimSize = 0 0 ";
  dimsize_value_offset_ = static_cast<std::int64_t>(header.size());
  header += PaddedCount(0) + "\n";
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw PlusSequenceError(path + ": cannot create (" + std::strerror(errno) + ")");
  try {
    WriteAllAt(fd_, header + kTrailer, 0, path_);
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
  data_end_ = static_cast<std::int64_t>(header.size());
}

PlusSequenceWriter::~PlusSequenceWriter() {
  try {
    Close();
  } catch (...) {
  }
}

void PlusSequenceWriter::Append(const TrackedFrame& frame) {
  if (fd_ < 0) throw PlusSequenceError(path_ + ": sequence already closed");
  if (frame.frame.find_first_of("\r\n") != std::string::npos)
    throw PlusSequenceError(path_ + ": frame name holds a line break");
  if (!std::isfinite(frame.timestamp)) throw PlusSequenceError(path_ + ": frame " + frame.frame + ": timestamp not finite");
  const std::string prefix = FramePrefix(frames_written_);
  std::string block;
  block += prefix + "FrameNumber = " + std::to_string(frames_written_) + "\n";
  block += prefix + "Timestamp = " + Number(frame.timestamp) + "\n";
  if (!frame.frame.empty()) block += prefix + "FrameName = " + frame.frame + "\n";
  const std::string identity = MatrixText(Eigen::Matrix4d::Identity());
  for (const PlusSequenceTool& tool : tools_) {
    auto it = std::find_if(frame.tools.begin(), frame.tools.end(), [&](const ToolPose& p) { return p.name == tool.name; });
    const ToolPose* pose = it == frame.tools.end() ? nullptr : &*it;
    const bool visible = pose && pose->visible && pose->tracker_from_tool.matrix().allFinite();
    const std::string base = prefix + tool.name;
    block += base + to_reference_ + "Transform = " + (visible ? MatrixText(pose->tracker_from_tool.matrix()) : identity) + "\n";
    block += base + to_reference_ + "TransformStatus = " + (visible ? "OK" : "MISSING") + "\n";
    if (tool.has_tip) {
      const bool tip = visible && pose->tip && pose->tip->allFinite();
      Eigen::Matrix4d tip_matrix = Eigen::Matrix4d::Identity();
      if (tip) {
        tip_matrix = pose->tracker_from_tool.matrix();
        tip_matrix.topRightCorner<3, 1>() = *pose->tip;
      }
      block += base + "Tip" + to_reference_ + "Transform = " + MatrixText(tip_matrix) + "\n";
      block += base + "Tip" + to_reference_ + "TransformStatus = " + (tip ? "OK" : "MISSING") + "\n";
      if (tip && pose->tip_error_mm > 0.0) block += base + "TipError = " + Number(pose->tip_error_mm) + "\n";
    }
    if (visible) block += base + "Fre = " + Number(pose->fre_mm) + "\n";
    if (pose && !pose->markers.empty()) {
      std::string markers;
      for (const auto& marker : pose->markers) {
        for (int k = 0; k < 3; ++k)
          markers += (markers.empty() ? "" : " ") + (marker ? Number((*marker)[k]) : std::string("nan"));
      }
      block += base + "Markers = " + markers + "\n";
    }
  }
  if (!frame.stray_markers.empty()) {
    std::string stray;
    for (const auto& p : frame.stray_markers)
      for (int k = 0; k < 3; ++k) stray += (stray.empty() ? "" : " ") + Number(p[k]);
    block += prefix + "StrayMarkers = " + stray + "\n";
  }
  // One write puts the frame and the closing line after the previous frames; then the count.
  WriteAllAt(fd_, block + kTrailer, data_end_, path_);
  data_end_ += static_cast<std::int64_t>(block.size());
  ++frames_written_;
  WriteAllAt(fd_, PaddedCount(frames_written_), dimsize_value_offset_, path_);
}

void PlusSequenceWriter::Close() {
  if (fd_ < 0) return;
  const int fd = fd_;
  fd_ = -1;
  const bool synced = ::fsync(fd) == 0;
  const bool closed = ::close(fd) == 0;
  if (!synced || !closed) throw PlusSequenceError(path_ + ": closing failed (" + std::strerror(errno) + ")");
}

void WritePlusSequence(const std::string& path, const std::vector<PlusSequenceTool>& tools,
                       const std::vector<TrackedFrame>& frames) {
  PlusSequenceWriter writer(path, tools);
  for (const TrackedFrame& frame : frames) writer.Append(frame);
  writer.Close();
}

}  // namespace nir
