/*==============================================================================

  NIRTracker: what the module's MRML tests share: a CHECK that names the failing line, tracked
  frames built by hand, and attribute reads.

==============================================================================*/

#ifndef __nirMRMLTestSupport_h
#define __nirMRMLTestSupport_h

#include "Tracking/latest_pose_buffer.h"

#include <vtkMRMLNode.h>

#include <cmath>
#include <iostream>
#include <string>

#ifndef NIR_RESOURCES_DIR
#define NIR_RESOURCES_DIR "Resources"
#endif

#define NIR_CHECK(condition)                                                                  \
  if (!(condition))                                                                           \
  {                                                                                           \
    std::cerr << __FILE__ << ":" << __LINE__ << ": check failed: " #condition << std::endl;   \
    return EXIT_FAILURE;                                                                      \
  }

namespace nirtest
{

/// One frame reporting ToolA (and optionally ToolB) at a hand-chosen pose.
inline nir::TrackedFrame Frame(bool visible, double x, double angle = 0.5)
{
  nir::TrackedFrame frame;
  frame.frame = "000001";
  nir::ToolPose pose;
  pose.name = "ToolA";
  pose.visible = visible;
  pose.fre_mm = 0.12;
  pose.tip_error_mm = 0.34;
  pose.tracker_from_tool = Eigen::Translation3d(x, 20.0, 1500.0) * Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ());
  pose.markers.assign(6, std::nullopt);
  for (int i = 0; i < (visible ? 6 : 2); ++i)
  {
    pose.markers[i] = Eigen::Vector3d(i, 0, 0);
  }
  frame.tools.push_back(pose);
  return frame;
}

/// The attribute or "" when absent.
inline std::string Attribute(vtkMRMLNode* node, const char* name)
{
  const char* value = node ? node->GetAttribute(name) : nullptr;
  return value ? std::string(value) : std::string();
}

inline bool Near(double a, double b, double tolerance)
{
  return std::abs(a - b) <= tolerance;
}

} // namespace nirtest

#endif
