// How the right camera moves against the left while a scene plays (docs/simulation.md): sudden bumps
// (a rotation and a translation at a given time) and slow drift (thermal: an offset approached
// exponentially with a time constant). The renderer uses the moved camera; the rig file written with
// the sequence stays the one the scene started with, as a tracker's file does when its bar is bumped.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "Geometry/stereo_rig.h"

namespace nir {

// A move of the right camera, in its own frame (x across the image, y down, z along the optical axis):
// turned by the rotation vector rotation_deg (degrees, about its centre), its centre shifted by
// translation_mm.
struct RightCameraMove {
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();
};

struct RigBump {
  double time_s = 0.0;  // from this time on
  RightCameraMove move;
};

// The offset grows as move * (1 - exp(-(t - start_s) / time_constant_s)) from start_s on.
struct RigDrift {
  double start_s = 0.0;
  double time_constant_s = 120.0;
  RightCameraMove move;
};

struct RigMotion {
  std::vector<RigBump> bumps;  // applied in order of time, cumulatively
  std::vector<RigDrift> drifts;
  bool empty() const { return bumps.empty() && drifts.empty(); }
};

// The move as old_right_from_new_right: p_old = R p_new + t.
Eigen::Isometry3d OldRightFromNewRight(const RightCameraMove& move);
// `rig` with its right camera moved once by `move` (a bump that has happened).
StereoRig MovedRig(const StereoRig& rig, const RightCameraMove& move);
// The right camera's pose at time_s: new_right_from_left of the moved camera, given the rig's.
Eigen::Isometry3d MovedRightFromLeft(const RigMotion& motion, const Eigen::Isometry3d& right_from_left,
                                     double time_s);

// Parses the scene keys "rig_bumps" (an array of {"time_s", "rotation_deg", "translation_mm"}) and
// "rig_drift" (an object or an array of {"start_s", "time_constant_s", "rotation_deg",
// "translation_mm"}) of `scene`; absent keys give no motion. Throws std::invalid_argument naming the
// field, e.g. "rig_bumps[0].rotation_deg: expected [x, y, z]".
RigMotion ParseRigMotion(const nlohmann::json& scene);

}  // namespace nir
