// PLUS-convention TRANSFORM / TDATA / STATUS messages (see tracker_messages.h), packed with
// libopenigtlink and given header v2 by igtl_header_v2.
#include "Streaming/tracker_messages.h"

#include <igtlStatusMessage.h>
#include <igtlTimeStamp.h>
#include <igtlTrackingDataMessage.h>
#include <igtlTransformMessage.h>

#include <map>
#include <stdexcept>

#include "Streaming/igtl_header_v2.h"

namespace nir {
namespace {

// <Tool>TipTo<Tool>: the tip offset, and the tip frame's orientation when a spin calibration gave one
// (tool definition key "tip_orientation"); identity rotation otherwise.
Eigen::Isometry3d ToolFromTip(const ToolDefinition& tool) {
  Eigen::Isometry3d tool_from_tip = Eigen::Isometry3d::Identity();
  if (tool.tip_orientation) tool_from_tip.linear() = *tool.tip_orientation;
  tool_from_tip.translation() = *tool.tip;
  return tool_from_tip;
}

void ToIgtlMatrix(const Eigen::Isometry3d& m, igtl::Matrix4x4 out) {
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out[r][c] = static_cast<float>(m.matrix()(r, c));
}

igtl::TimeStamp::Pointer Stamp(double seconds) {
  auto ts = igtl::TimeStamp::New();
  ts->SetTime(seconds < 0 ? 0.0 : seconds);
  return ts;
}

std::string TransformMessage(const std::string& device, const Eigen::Isometry3d& matrix,
                             double timestamp, int header_version, TransformStatus status,
                             std::uint32_t message_id, int dof = 6) {
  auto msg = igtl::TransformMessage::New();
  msg->SetDeviceName(device.c_str());
  igtl::Matrix4x4 m;
  ToIgtlMatrix(matrix, m);
  msg->SetMatrix(m);
  auto ts = Stamp(timestamp);
  msg->SetTimeStamp(ts);
  msg->Pack();
  if (header_version < 2) return igtl2::Encode(*msg, 1);
  const bool valid = status == TransformStatus::kOk;
  igtl2::Metadata metadata = {{"TransformStatus", ToString(status)}, {"TransformValid", valid ? "1" : "0"}};
  // A 5-DOF tool's pose (Geometry/axis_pose.h): Z along its axis, the roll a convention.
  if (dof == 5) metadata.insert(metadata.begin(), {kDegreesOfFreedomKey, "5"});
  return igtl2::Encode(*msg, 2, metadata, message_id);
}

}  // namespace

const char* ToString(TransformStatus status) {
  switch (status) {
    case TransformStatus::kOk: return "OK";
    case TransformStatus::kMissing: return "MISSING";
    case TransformStatus::kOutOfView: return "OUT_OF_VIEW";
  }
  return "MISSING";
}

TrackerMessages::TrackerMessages(const std::vector<ToolDefinition>& tools,
                                 std::optional<std::string> reference_tool) {
  if (reference_tool) {
    bool found = false;
    for (const auto& t : tools) found = found || t.name == *reference_tool;
    if (!found) throw std::invalid_argument("reference tool '" + *reference_tool + "' is not a configured tool");
  }
  auto check = [](const std::string& name) {
    if (name.size() > kMaxDeviceNameLength)
      throw std::invalid_argument("OpenIGTLink device name '" + name + "' has " +
                                  std::to_string(name.size()) + " characters (at most 20)");
  };
  for (const auto& tool : tools) {
    if (reference_tool && tool.name == *reference_tool) continue;
    const std::string device = tool.name + "To" + (reference_tool ? *reference_tool : "Tracker");
    check(device);
    streamed_.push_back({tool.name, device});
    transform_names_.push_back(device);
  }
  for (const auto& tool : tools) {
    if (!tool.tip) continue;
    const std::string device = tool.name + "TipTo" + tool.name;
    check(device);
    tips_.push_back(tool);
    tip_names_.push_back(device);
  }
}

static const ToolPose* FindPose(const TrackedFrame& frame, const std::string& tool) {
  for (const auto& p : frame.tools)
    if (p.name == tool) return &p;
  return nullptr;
}

TransformStatus TrackerMessages::StatusOf(const TrackedFrame& frame, const std::string& tool) const {
  const ToolPose* pose = FindPose(frame, tool);
  return !pose ? TransformStatus::kMissing : pose->visible ? TransformStatus::kOk : TransformStatus::kOutOfView;
}

std::optional<std::string> TrackerMessages::ToolOfTransform(const std::string& device) const {
  for (const auto& s : streamed_)
    if (s.device_name == device) return s.tool;
  return std::nullopt;
}

std::optional<Eigen::Isometry3d> TrackerMessages::TipTransform(const std::string& device) const {
  for (std::size_t i = 0; i < tips_.size(); ++i) {
    if (tip_names_[i] != device) continue;
    return ToolFromTip(tips_[i]);
  }
  return std::nullopt;
}

std::string TrackerMessages::FrameTransforms(const TrackedFrame& frame, int header_version,
                                             std::uint32_t message_id, bool send_invalid) const {
  std::string out;
  for (const auto& s : streamed_) {
    const ToolPose* pose = FindPose(frame, s.tool);
    const TransformStatus status = StatusOf(frame, s.tool);
    // PlusServer's SendValidTransformsOnly: nothing for an invalid tool; a v1 client could not tell
    // an identity sent for an invalid tool from a pose.
    if (status != TransformStatus::kOk && (!send_invalid || header_version < 2)) continue;
    // A pose that is not valid is never sent with its (meaningless or stale) matrix.
    const Eigen::Isometry3d matrix =
        status == TransformStatus::kOk ? pose->tracker_from_tool : Eigen::Isometry3d::Identity();
    out += TransformMessage(s.device_name, matrix, frame.timestamp, header_version, status, message_id,
                            pose ? pose->dof : 6);
  }
  return out;
}

std::string TrackerMessages::MissingTransforms(double timestamp, int header_version) const {
  if (header_version < 2) return "";
  std::string out;
  for (const auto& s : streamed_)
    out += TransformMessage(s.device_name, Eigen::Isometry3d::Identity(), timestamp, header_version,
                            TransformStatus::kMissing, 0);
  return out;
}

std::string TrackerMessages::TipTransforms(int header_version) const {
  std::string out;
  igtl::TimeStamp::Pointer now = igtl::TimeStamp::New();
  now->GetTime();
  for (std::size_t i = 0; i < tips_.size(); ++i) {
    out += TransformMessage(tip_names_[i], ToolFromTip(tips_[i]), now->GetTimeStamp(), header_version,
                            TransformStatus::kOk, 0);
  }
  return out;
}

std::string TrackerMessages::TrackingData(const TrackedFrame& frame, int header_version, bool send_invalid) const {
  auto msg = igtl::TrackingDataMessage::New();
  auto ts = Stamp(frame.timestamp);
  msg->SetTimeStamp(ts);
  std::map<std::string, std::string> metadata;  // key order, as igtl's MetaDataMap
  int index = 0;
  for (const auto& s : streamed_) {
    const TransformStatus status = StatusOf(frame, s.tool);
    metadata[s.device_name + "Status"] = ToString(status);
    if (status != TransformStatus::kOk && !send_invalid) continue;
    auto element = igtl::TrackingDataElement::New();
    element->SetName(s.device_name.c_str());
    const ToolPose* pose = FindPose(frame, s.tool);
    const bool five_dof = pose && pose->dof == 5;
    // OpenIGTLink's TDATA type for an instrument whose tip and axis are defined but not its roll.
    element->SetType(five_dof ? igtl::TrackingDataElement::TYPE_5D : igtl::TrackingDataElement::TYPE_6D);
    if (five_dof) metadata[s.device_name + kDegreesOfFreedomKey] = "5";
    igtl::Matrix4x4 m;
    ToIgtlMatrix(status == TransformStatus::kOk ? FindPose(frame, s.tool)->tracker_from_tool
                                                : Eigen::Isometry3d::Identity(), m);
    element->SetMatrix(m);
    msg->AddTrackingDataElement(element);
    metadata[s.device_name + "Index"] = std::to_string(index++);
  }
  // vtkPlusIgtlMessageCommon::PackTrackingDataMessage names the message by its element count.
  msg->SetDeviceName(("TDATA_" + std::to_string(index) + "Elem").c_str());
  msg->Pack();
  if (header_version < 2) return igtl2::Encode(*msg, 1);
  return igtl2::Encode(*msg, 2, igtl2::Metadata(metadata.begin(), metadata.end()));
}

std::string TrackerMessages::TrackingDataReply(int status, int header_version) {
  auto msg = igtl::RTSTrackingDataMessage::New();
  msg->SetDeviceName(kTrackerDeviceName);
  msg->SetStatus(static_cast<igtlUint8>(status));
  auto now = igtl::TimeStamp::New();
  now->GetTime();
  msg->SetTimeStamp(now);
  msg->Pack();
  return igtl2::Encode(*msg, header_version >= 2 ? 2 : 1);
}

std::string TrackerMessages::Status(int code, const std::string& status_string, int header_version,
                                    const std::string& error_name) {
  auto msg = igtl::StatusMessage::New();
  msg->SetDeviceName(kTrackerDeviceName);
  msg->SetCode(code);
  msg->SetSubCode(0);
  msg->SetErrorName(error_name.substr(0, 19).c_str());
  auto now = igtl::TimeStamp::New();
  now->GetTime();
  msg->SetTimeStamp(now);
  msg->SetStatusString(status_string.c_str());
  msg->Pack();
  return igtl2::Encode(*msg, header_version >= 2 ? 2 : 1);
}

}  // namespace nir
