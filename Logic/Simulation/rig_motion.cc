// Right-camera moves of a scene (rig_motion.h). A camera turned about its own centre by the rotation
// vector w and shifted by t maps a point from its new frame to its old one by p_old = R(w) p_new + t,
// so new_right_from_left = (old_right_from_new_right)^-1 * right_from_left.
#include "Simulation/rig_motion.h"

#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace nir {
namespace {

using nlohmann::json;

[[noreturn]] void RigMotionFail(const std::string& where, const std::string& what) {
  throw std::invalid_argument(where + ": " + what);
}

void CheckRigMotionKeys(const json& object, const std::string& where, std::initializer_list<const char*> allowed) {
  if (!object.is_object()) RigMotionFail(where, "expected an object");
  for (const auto& item : object.items()) {
    bool ok = false;
    for (const char* key : allowed) ok = ok || item.key() == key;
    if (!ok) RigMotionFail(where + "." + item.key(), "unknown key");
  }
}

double RigMotionNumber(const json& object, const char* key, const std::string& where, double fallback, double min,
                       double max) {
  const auto it = object.find(key);
  if (it == object.end()) return fallback;
  if (!it->is_number()) RigMotionFail(where + "." + key, "expected a number");
  const double value = it->get<double>();
  if (!std::isfinite(value) || value < min || value > max)
    RigMotionFail(where + "." + key, "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  return value;
}

Eigen::Vector3d RigMotionVector(const json& object, const char* key, const std::string& where, double limit) {
  const auto it = object.find(key);
  if (it == object.end()) return Eigen::Vector3d::Zero();
  if (!it->is_array() || it->size() != 3) RigMotionFail(where + "." + key, "expected [x, y, z]");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    if (!(*it)[i].is_number()) RigMotionFail(where + "." + key, "expected numbers");
    v[i] = (*it)[i].get<double>();
    if (!std::isfinite(v[i]) || std::abs(v[i]) > limit)
      RigMotionFail(where + "." + key, "each component must be within +-" + std::to_string(limit));
  }
  return v;
}

RightCameraMove ParseMove(const json& object, const std::string& where) {
  RightCameraMove move;
  move.rotation_deg = RigMotionVector(object, "rotation_deg", where, 10.0);
  move.translation_mm = RigMotionVector(object, "translation_mm", where, 100.0);
  return move;
}

Eigen::Isometry3d Scaled(const RightCameraMove& move, double fraction) {
  RightCameraMove scaled;
  scaled.rotation_deg = fraction * move.rotation_deg;
  scaled.translation_mm = fraction * move.translation_mm;
  return OldRightFromNewRight(scaled);
}

}  // namespace

Eigen::Isometry3d OldRightFromNewRight(const RightCameraMove& move) {
  Eigen::Isometry3d old_from_new = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d w = move.rotation_deg * M_PI / 180.0;
  if (w.norm() > 0.0) old_from_new.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  old_from_new.translation() = move.translation_mm;
  return old_from_new;
}

StereoRig MovedRig(const StereoRig& rig, const RightCameraMove& move) {
  StereoRig moved = rig;
  moved.right_from_left = OldRightFromNewRight(move).inverse() * rig.right_from_left;
  return moved;
}

Eigen::Isometry3d MovedRightFromLeft(const RigMotion& motion, const Eigen::Isometry3d& right_from_left,
                                     double time_s) {
  // Drift first (slow, about the calibrated pose), then every bump that has happened, in order.
  Eigen::Isometry3d old_from_new = Eigen::Isometry3d::Identity();
  for (const RigDrift& drift : motion.drifts) {
    if (time_s <= drift.start_s) continue;
    const double fraction = 1.0 - std::exp(-(time_s - drift.start_s) / drift.time_constant_s);
    old_from_new = old_from_new * Scaled(drift.move, fraction);
  }
  for (const RigBump& bump : motion.bumps)
    if (time_s >= bump.time_s) old_from_new = old_from_new * OldRightFromNewRight(bump.move);
  return old_from_new.inverse() * right_from_left;
}

RigMotion ParseRigMotion(const json& scene) {
  RigMotion motion;
  if (const auto it = scene.find("rig_bumps"); it != scene.end()) {
    if (!it->is_array()) RigMotionFail("rig_bumps", "expected an array");
    for (std::size_t i = 0; i < it->size(); ++i) {
      const std::string where = "rig_bumps[" + std::to_string(i) + "]";
      const json& item = (*it)[i];
      CheckRigMotionKeys(item, where, {"time_s", "rotation_deg", "translation_mm"});
      if (!item.contains("time_s")) RigMotionFail(where + ".time_s", "missing");
      RigBump bump;
      bump.time_s = RigMotionNumber(item, "time_s", where, 0.0, 0.0, 1e7);
      bump.move = ParseMove(item, where);
      if (!motion.bumps.empty() && bump.time_s < motion.bumps.back().time_s)
        RigMotionFail(where + ".time_s", "bumps must be given in order of time");
      motion.bumps.push_back(bump);
    }
  }
  if (const auto it = scene.find("rig_drift"); it != scene.end()) {
    const bool single = it->is_object();
    if (!single && !it->is_array()) RigMotionFail("rig_drift", "expected an object or an array of objects");
    const std::size_t count = single ? 1 : it->size();
    for (std::size_t i = 0; i < count; ++i) {
      const std::string where = single ? "rig_drift" : "rig_drift[" + std::to_string(i) + "]";
      const json& item = single ? *it : (*it)[i];
      CheckRigMotionKeys(item, where, {"start_s", "time_constant_s", "rotation_deg", "translation_mm"});
      RigDrift drift;
      drift.start_s = RigMotionNumber(item, "start_s", where, 0.0, 0.0, 1e7);
      drift.time_constant_s = RigMotionNumber(item, "time_constant_s", where, 120.0, 1e-3, 1e7);
      drift.move = ParseMove(item, where);
      motion.drifts.push_back(drift);
    }
  }
  return motion;
}

}  // namespace nir
