// DescribeToolStatus (tool_status.h): the status rules of tracker_messages.h (a reported but hidden
// tool is OUT_OF_VIEW, an absent one MISSING, every tool MISSING once frames stop) applied to the
// latest-pose buffer's snapshot.
#include "Tracking/tool_status.h"

#include <iomanip>
#include <sstream>

namespace nir {

std::vector<ToolTrackingStatus> DescribeToolStatus(const PoseSnapshot& snapshot,
                                                   const std::vector<ToolDefinition>& tools,
                                                   double stale_after_s) {
  std::vector<ToolTrackingStatus> rows;
  rows.reserve(snapshot.tools.size());
  for (const ToolPoseStatus& tool : snapshot.tools) {
    const ToolDefinition* definition = nullptr;
    for (const auto& t : tools)
      if (t.name == tool.pose.name) definition = &t;
    ToolTrackingStatus row;
    row.name = tool.pose.name;
    row.valid = tool.valid;
    row.visible_rate_hz = tool.visible_rate_hz;
    for (const auto& marker : tool.pose.markers) row.markers_seen += marker ? 1 : 0;
    row.markers_total = definition ? static_cast<int>(definition->markers.size())
                                   : static_cast<int>(tool.pose.markers.size());
    if (tool.pose.visible) {
      row.fre_mm = tool.pose.fre_mm;
      row.tip_error_mm = tool.pose.tip_error_mm;
    }
    std::ostringstream reason;
    if (tool.valid) {
      row.status = kToolStatusOk;
    } else if (snapshot.error) {
      row.status = kToolStatusMissing;
      reason << *snapshot.error;
    } else if (tool.reports == 0) {
      row.status = kToolStatusMissing;
      reason << "no frame yet";
    } else if (tool.age_s > stale_after_s) {
      row.status = kToolStatusMissing;
      reason << "no frame for " << std::fixed << std::setprecision(2) << tool.age_s << " s";
    } else if (!tool.pose.reason.empty()) {
      row.status = kToolStatusOutOfView;  // located, but a check (the rig's health) says not valid
      reason << tool.pose.reason;
    } else {
      row.status = kToolStatusOutOfView;
      reason << row.markers_seen << " of " << row.markers_total << " markers located";
      if (definition) reason << " (needs " << definition->min_visible_markers << ")";
    }
    row.reason = reason.str();
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace nir
