// The OpenIGTLink messages of a tracker, as PlusServer sends them (PLUS conventions,
// plustoolkit.github.io "Coordinate systems" and vtkPlusOpenIGTLinkServer):
//  - one TRANSFORM per tool per frame named <Tool>ToTracker, or <Tool>To<Reference> when poses are
//    expressed relative to a reference tool (the reference tool itself is then not sent: it would be
//    the identity);
//  - <Tool>TipTo<Tool> (tip offset in the tool frame) for tools with a tip, sent on connect;
//  - header-v2 clients get every tool with metadata TransformValid ("1"/"0", as PlusServer's
//    SetMetaDataElement(bool) writes it) and TransformStatus (OK, MISSING, OUT_OF_VIEW); header-v1
//    clients only get visible tools;
//  - TDATA (OpenIGTLink trackingdata.md) holds the visible tools only.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "Geometry/tool_definition.h"
#include "Geometry/tool_pose.h"

namespace nir {

// PLUS ToolStatus strings.
enum class TransformStatus { kOk, kMissing, kOutOfView };
const char* ToString(TransformStatus status);

constexpr std::size_t kMaxDeviceNameLength = 20;  // OpenIGTLink header DEVICE_NAME
constexpr const char* kTrackerDeviceName = "NIRTracker";

class TrackerMessages {
 public:
  // Throws std::invalid_argument when a device name would exceed 20 characters or the reference tool
  // is not among the tools.
  TrackerMessages(const std::vector<ToolDefinition>& tools,
                  std::optional<std::string> reference_tool = std::nullopt);

  // Device names of the per-frame TRANSFORMs and of the tip TRANSFORMs, in tool order.
  const std::vector<std::string>& transform_names() const { return transform_names_; }
  const std::vector<std::string>& tip_names() const { return tip_names_; }

  // One TRANSFORM per streamed tool, concatenated. A tool absent from `frame` is MISSING, a tool
  // present but not visible is OUT_OF_VIEW. Header v1: only visible tools (may be empty).
  std::string FrameTransforms(const TrackedFrame& frame, int header_version,
                              std::uint32_t message_id = 0) const;
  // Every streamed tool as not valid, status MISSING (identity matrix): sent to v2 clients when
  // frames stop arriving, so that no stale pose stays valid. Empty for header v1.
  std::string MissingTransforms(double timestamp, int header_version) const;
  // <Tool>TipTo<Tool> of every tool with a tip; empty if none.
  std::string TipTransforms(int header_version) const;
  // One TDATA message with the visible tools (possibly none).
  std::string TrackingData(const TrackedFrame& frame, int header_version) const;
  // RTS_TDATA answer to STT_TDATA / STP_TDATA (status 0 success, 1 error).
  static std::string TrackingDataReply(int status, int header_version);
  // STATUS (keep-alive and GET_STATUS reply); code per igtl::StatusMessage (1 = OK).
  static std::string Status(int code, const std::string& status_string, int header_version);

 private:
  struct Streamed {
    std::string tool;
    std::string device_name;
  };
  std::vector<Streamed> streamed_;
  std::vector<ToolDefinition> tips_;  // tools with a tip
  std::vector<std::string> transform_names_, tip_names_;
};

}  // namespace nir
