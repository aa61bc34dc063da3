// The OpenIGTLink messages of a tracker, as PlusServer sends them (PLUS conventions,
// plustoolkit.github.io "Coordinate systems"; PlusLib src/PlusOpenIGTLink/vtkPlusIgtlMessageFactory.cxx
// PackTransformMessage / PackTrackingDataMessage and vtkPlusIgtlMessageCommon.cxx, which they call):
//  - one TRANSFORM per tool per frame named <Tool>ToTracker, or <Tool>To<Reference> when poses are
//    expressed relative to a reference tool (the reference tool itself is then not sent: it would be
//    the identity);
//  - <Tool>TipTo<Tool> (tip offset in the tool frame) for tools with a tip;
//  - a tool that is not valid in a frame gets no TRANSFORM at all (PlusServer's default,
//    SendValidTransformsOnly true, whatever the header version). With send_invalid (PlusServer's
//    SendValidTransformsOnly false) header-v2 clients get it as the identity with TransformValid 0;
//    header-v1 clients, who cannot read validity, never get an invalid tool;
//  - header-v2 TRANSFORMs carry metadata TransformStatus (OK, MISSING, OUT_OF_VIEW) and
//    TransformValid ("1"/"0", as SetMetaDataElement(bool) writes it), in key order (igtl's MetaDataMap
//    is a std::map);
//  - TDATA named TDATA_<n>Elem with one element per valid tool (every tool with send_invalid) and, for
//    header v2, metadata <Name>Index (element position) and <Name>Status. Unlike PlusServer, the
//    status of every configured tool is in the metadata, also of tools left out of the elements.
//  - a 5-DOF tool ("dof": 5, Geometry/axis_pose.h) is sent like any tool, TransformStatus OK when
//    seen, with the extra header-v2 metadata DegreesOfFreedom "5" (TDATA: <Name>DegreesOfFreedom "5"
//    and element type TYPE_5D). PlusServer has no such key: vtkPlusNDITracker passes an Aurora 5-DOF
//    sensor's transform on as any tool's (ToolTimeStampedUpdate with TOOL_OK, the roll NDI's choice).
//  - Timestamps are the frame's (UTC seconds of its capture time, Tracking/pipeline.h).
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
constexpr const char* kDegreesOfFreedomKey = "DegreesOfFreedom";

class TrackerMessages {
 public:
  // Throws std::invalid_argument when a device name would exceed 20 characters or the reference tool
  // is not among the tools.
  TrackerMessages(const std::vector<ToolDefinition>& tools,
                  std::optional<std::string> reference_tool = std::nullopt);

  // Device names of the per-frame TRANSFORMs and of the tip TRANSFORMs, in tool order.
  const std::vector<std::string>& transform_names() const { return transform_names_; }
  const std::vector<std::string>& tip_names() const { return tip_names_; }

  // One TRANSFORM per valid streamed tool, concatenated (may be empty). A tool absent from `frame`
  // is MISSING, a tool present but not visible is OUT_OF_VIEW. With send_invalid, header-v2 clients
  // also get the tools that are not valid (identity, TransformValid 0).
  std::string FrameTransforms(const TrackedFrame& frame, int header_version, std::uint32_t message_id = 0,
                              bool send_invalid = false) const;
  // The status of one streamed tool in `frame`.
  TransformStatus StatusOf(const TrackedFrame& frame, const std::string& tool) const;
  // Every streamed tool as not valid, status MISSING (identity matrix): sent to v2 clients when
  // frames stop arriving, so that no stale pose stays valid. Empty for header v1.
  std::string MissingTransforms(double timestamp, int header_version) const;
  // <Tool>TipTo<Tool> of every tool with a tip; empty if none.
  std::string TipTransforms(int header_version) const;
  // One TDATA message with the valid tools (possibly none); every tool with send_invalid.
  std::string TrackingData(const TrackedFrame& frame, int header_version, bool send_invalid = false) const;
  // Streamed device name -> tool name, for GetTransform; nullopt if `device` is not streamed.
  std::optional<std::string> ToolOfTransform(const std::string& device) const;
  // Tip device name -> tool_from_tip; nullopt if `device` is not a tip transform.
  std::optional<Eigen::Isometry3d> TipTransform(const std::string& device) const;
  // RTS_TDATA answer to STT_TDATA / STP_TDATA (status 0 success, 1 error).
  static std::string TrackingDataReply(int status, int header_version);
  // STATUS (keep-alive and GET_STATUS reply); code per igtl::StatusMessage (1 = OK).
  static std::string Status(int code, const std::string& status_string, int header_version,
                            const std::string& error_name = "");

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
