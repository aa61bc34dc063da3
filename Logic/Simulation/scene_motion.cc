// Scene motions (see scene_motion.h). Smooth random motion is a sum of sinusoids with seeded random
// frequencies and phases (a band-limited random trajectory, as in e.g. Perlin-style motion for testing
// trackers); uniform directions in a cone by inverse-CDF sampling of cos(angle) (Marsaglia-style).
#include "Simulation/scene_motion.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <vector>

#include "Simulation/sensor_model.h"

namespace nir {
namespace {

using nlohmann::json;

[[noreturn]] void Fail(const std::string& where, const std::string& what) {
  throw std::invalid_argument(where + ": " + what);
}

double Number(const json& object, const char* key, const std::string& where, std::optional<double> fallback,
              double min = -1e300, double max = 1e300) {
  auto it = object.find(key);
  if (it == object.end()) {
    if (!fallback) Fail(where + "." + key, "missing");
    return *fallback;
  }
  if (!it->is_number()) Fail(where + "." + key, "expected a number");
  const double value = it->get<double>();
  if (!std::isfinite(value) || value < min || value > max)
    Fail(where + "." + key, "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  return value;
}

Eigen::Vector3d Vector(const json& value, const std::string& where) {
  if (!value.is_array() || value.size() != 3) Fail(where, "expected [x, y, z]");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    if (!value[i].is_number() || !std::isfinite(value[i].get<double>())) Fail(where, "expected finite numbers");
    v[i] = value[i].get<double>();
  }
  return v;
}

Eigen::Vector3d Vector(const json& object, const char* key, const std::string& where,
                       std::optional<Eigen::Vector3d> fallback = std::nullopt) {
  auto it = object.find(key);
  if (it == object.end()) {
    if (!fallback) Fail(where + "." + key, "missing");
    return *fallback;
  }
  return Vector(*it, where + "." + key);
}

void CheckKeys(const json& object, const std::string& where, std::initializer_list<const char*> allowed) {
  for (const auto& item : object.items()) {
    bool ok = false;
    for (const char* key : allowed) ok = ok || item.key() == key;
    if (!ok) Fail(where + "." + item.key(), "unknown key");
  }
}

// A pose: position of the tool origin or of its tip, and an orientation (facing the rig by default).
struct PoseSpec {
  std::optional<Eigen::Vector3d> position, tip;
  std::optional<Eigen::Matrix3d> rotation;  // explicit
  double roll_rad = 0.0, tilt_x_rad = 0.0, tilt_y_rad = 0.0;
};

const std::initializer_list<const char*> kPoseKeys = {"position", "tip", "rotation", "axis_angle_deg",
                                                     "roll_deg", "tilt_deg"};

PoseSpec ParsePose(const json& object, const std::string& where, const MotionContext& context) {
  PoseSpec pose;
  const bool has_position = object.contains("position"), has_tip = object.contains("tip");
  if (has_position == has_tip) Fail(where, "give exactly one of \"position\" and \"tip\"");
  if (has_position) pose.position = Vector(object, "position", where);
  if (has_tip) {
    if (!context.tool_tip) Fail(where + ".tip", "the object has no tip (tool definition without \"tip\")");
    pose.tip = Vector(object, "tip", where);
  }
  if (object.contains("rotation") && object.contains("axis_angle_deg"))
    Fail(where, "give at most one of \"rotation\" and \"axis_angle_deg\"");
  if (auto it = object.find("rotation"); it != object.end()) {
    if (!it->is_array() || it->size() != 3) Fail(where + ".rotation", "expected a 3x3 array of rows");
    Eigen::Matrix3d r;
    for (int i = 0; i < 3; ++i) r.row(i) = Vector((*it)[i], where + ".rotation").transpose();
    if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || r.determinant() < 0)
      Fail(where + ".rotation", "not a rotation matrix");
    pose.rotation = r;
  }
  if (auto it = object.find("axis_angle_deg"); it != object.end()) {
    if (!it->is_array() || it->size() != 4) Fail(where + ".axis_angle_deg", "expected [ax, ay, az, degrees]");
    Eigen::Vector4d v;
    for (int i = 0; i < 4; ++i) {
      if (!(*it)[i].is_number()) Fail(where + ".axis_angle_deg", "expected numbers");
      v[i] = (*it)[i].get<double>();
    }
    if (!(v.head<3>().norm() > 0)) Fail(where + ".axis_angle_deg", "axis must be non-zero");
    pose.rotation = Eigen::AngleAxisd(v[3] * M_PI / 180, v.head<3>().normalized()).toRotationMatrix();
  }
  pose.roll_rad = Number(object, "roll_deg", where, 0.0) * M_PI / 180;
  if (auto it = object.find("tilt_deg"); it != object.end()) {
    if (!it->is_array() || it->size() != 2 || !(*it)[0].is_number() || !(*it)[1].is_number())
      Fail(where + ".tilt_deg", "expected [about tool x, about tool y] in degrees");
    pose.tilt_x_rad = (*it)[0].get<double>() * M_PI / 180;
    pose.tilt_y_rad = (*it)[1].get<double>() * M_PI / 180;
  }
  return pose;
}

Eigen::Isometry3d ResolvePose(const PoseSpec& spec, const MotionContext& context) {
  const Eigen::Vector3d anchor = spec.position ? *spec.position : *spec.tip;
  Eigen::Matrix3d rotation;
  if (spec.rotation) {
    rotation = *spec.rotation;
  } else {
    rotation = FacingRotation((context.rig_centre - anchor).normalized(), context.tool_facing, spec.roll_rad) *
               Eigen::AngleAxisd(spec.tilt_x_rad, Eigen::Vector3d::UnitX()).toRotationMatrix() *
               Eigen::AngleAxisd(spec.tilt_y_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotation;
  pose.translation() = spec.position ? *spec.position : Eigen::Vector3d(*spec.tip - rotation * *context.tool_tip);
  return pose;
}

class StaticMotion : public SceneMotion {
 public:
  explicit StaticMotion(Eigen::Isometry3d pose) : pose_(pose) {}
  Eigen::Isometry3d PoseAt(std::int64_t, double, std::uint64_t) const override { return pose_; }

 private:
  Eigen::Isometry3d pose_;
};

struct Box {
  Eigen::Vector3d centre, extent;
};

Box ParseBox(const json& object, const std::string& where) {
  Box box{Vector(object, "centre", where), Vector(object, "extent", where)};
  if ((box.extent.array() < 0).any()) Fail(where + ".extent", "must be >= 0");
  return box;
}

class RandomFacingMotion : public SceneMotion {
 public:
  RandomFacingMotion(Box box, double max_angle_rad, double roll_min, double roll_max, MotionContext context)
      : box_(box), max_angle_(max_angle_rad), roll_min_(roll_min), roll_max_(roll_max), context_(context) {}
  Eigen::Isometry3d PoseAt(std::int64_t index, double, std::uint64_t seed) const override {
    std::uint64_t state = MixSeed(seed, static_cast<std::uint64_t>(index));
    Eigen::Vector3d position;
    for (int i = 0; i < 3; ++i) position[i] = box_.centre[i] + box_.extent[i] * (UniformRandom(state) - 0.5);
    const Eigen::Vector3d facing =
        RandomDirectionInCone((context_.rig_centre - position).normalized(), max_angle_, state);
    const double roll = roll_min_ + (roll_max_ - roll_min_) * UniformRandom(state);
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = FacingRotation(facing, context_.tool_facing, roll);
    pose.translation() = position;
    return pose;
  }

 private:
  Box box_;
  double max_angle_, roll_min_, roll_max_;
  MotionContext context_;
};

class CmmStepsMotion : public SceneMotion {
 public:
  CmmStepsMotion(Eigen::Isometry3d start, Eigen::Vector3d axis, double step_mm, int steps, int frames_per_step)
      : start_(start), axis_(axis), step_mm_(step_mm), steps_(steps), frames_per_step_(frames_per_step) {}
  Eigen::Isometry3d PoseAt(std::int64_t index, double, std::uint64_t) const override {
    const std::int64_t k = (index / frames_per_step_) % (steps_ + 1);
    Eigen::Isometry3d pose = start_;
    pose.translation() += axis_ * (step_mm_ * static_cast<double>(k));
    return pose;
  }

 private:
  Eigen::Isometry3d start_;
  Eigen::Vector3d axis_;
  double step_mm_;
  int steps_, frames_per_step_;
};

// A smooth random signal in [-1, 1]: normalized sum of sinusoids, frequencies in [0.5, 1.5] / period.
class SmoothSignal {
 public:
  SmoothSignal() = default;
  SmoothSignal(std::uint64_t& state, double period_s) {
    for (int k = 0; k < 3; ++k) {
      frequency_[k] = (0.5 + UniformRandom(state)) / period_s;
      phase_[k] = 2.0 * M_PI * UniformRandom(state);
      weight_[k] = 0.5 + 0.5 * UniformRandom(state);
    }
    const double total = weight_[0] + weight_[1] + weight_[2];
    for (double& w : weight_) w /= total;
  }
  double operator()(double t) const {
    double value = 0.0;
    for (int k = 0; k < 3; ++k) value += weight_[k] * std::sin(2.0 * M_PI * frequency_[k] * t + phase_[k]);
    return value;
  }

 private:
  double frequency_[3] = {0, 0, 0}, phase_[3] = {0, 0, 0}, weight_[3] = {0, 0, 0};
};

class SmoothRandomMotion : public SceneMotion {
 public:
  SmoothRandomMotion(Box box, double max_angle_rad, double roll_rad, double period_s, MotionContext context)
      : box_(box), max_angle_(max_angle_rad), roll_(roll_rad), period_(period_s), context_(context) {}
  Eigen::Isometry3d PoseAt(std::int64_t, double t, std::uint64_t seed) const override {
    std::uint64_t state = MixSeed(seed, 0x5300);
    SmoothSignal signals[6];
    for (auto& s : signals) s = SmoothSignal(state, period_);
    Eigen::Vector3d position;
    for (int i = 0; i < 3; ++i) position[i] = box_.centre[i] + 0.5 * box_.extent[i] * signals[i](t);
    // Tilt of the facing axis away from the rig: a 2-D smooth signal kept within max_angle.
    Eigen::Vector2d tilt(signals[3](t), signals[4](t));
    if (tilt.norm() > 1.0) tilt.normalize();
    tilt *= max_angle_;
    Eigen::Matrix3d rotation = FacingRotation((context_.rig_centre - position).normalized(),
                                              context_.tool_facing, roll_ * signals[5](t));
    const Eigen::Vector3d axis = rotation * Eigen::Vector3d(tilt.x(), tilt.y(), 0.0);
    if (tilt.norm() > 0) rotation = Eigen::AngleAxisd(tilt.norm(), axis.normalized()).toRotationMatrix() * rotation;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = rotation;
    pose.translation() = position;
    return pose;
  }

 private:
  Box box_;
  double max_angle_, roll_, period_;
  MotionContext context_;
};

// Rotation about a fixed tip: the facing axis sweeps a cone about the direction from the tip to the rig.
class PivotMotion : public SceneMotion {
 public:
  PivotMotion(Eigen::Vector3d tip, double max_angle_rad, double roll_rad, double period_s, MotionContext context)
      : tip_(tip), max_angle_(max_angle_rad), roll_(roll_rad), period_(period_s), context_(context) {}
  Eigen::Isometry3d PoseAt(std::int64_t, double t, std::uint64_t seed) const override {
    std::uint64_t state = MixSeed(seed, 0x9170);
    const SmoothSignal cone(state, 2.7 * period_), roll(state, 1.9 * period_);
    const double angle = max_angle_ * (0.65 + 0.35 * cone(t));
    const double azimuth = 2.0 * M_PI * t / period_ + 2.0 * M_PI * UniformRandom(state);
    const Eigen::Vector3d base = (context_.rig_centre - tip_).normalized();
    const Eigen::Matrix3d base_rotation = FacingRotation(base, context_.tool_facing, roll_ * roll(t));
    const Eigen::Vector3d axis =
        base_rotation * Eigen::Vector3d(std::cos(azimuth), std::sin(azimuth), 0.0);
    const Eigen::Matrix3d rotation = Eigen::AngleAxisd(angle, axis).toRotationMatrix() * base_rotation;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = rotation;
    pose.translation() = tip_ - rotation * *context_.tool_tip;
    return pose;
  }

 private:
  Eigen::Vector3d tip_;
  double max_angle_, roll_, period_;
  MotionContext context_;
};

class KeyframeMotion : public SceneMotion {
 public:
  struct Key {
    double time_s;
    Eigen::Isometry3d pose;
  };
  KeyframeMotion(std::vector<Key> keys, bool loop) : keys_(std::move(keys)), loop_(loop) {}
  Eigen::Isometry3d PoseAt(std::int64_t, double t, std::uint64_t) const override {
    if (loop_ && keys_.back().time_s > keys_.front().time_s) {
      const double span = keys_.back().time_s - keys_.front().time_s;
      t = keys_.front().time_s + std::fmod(std::max(0.0, t - keys_.front().time_s), span);
    }
    if (t <= keys_.front().time_s) return keys_.front().pose;
    if (t >= keys_.back().time_s) return keys_.back().pose;
    std::size_t k = 1;
    while (keys_[k].time_s < t) ++k;
    const Key& a = keys_[k - 1];
    const Key& b = keys_[k];
    const double f = (t - a.time_s) / (b.time_s - a.time_s);
    const Eigen::Quaterniond qa(a.pose.linear()), qb(b.pose.linear());
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = qa.slerp(f, qb).toRotationMatrix();
    pose.translation() = (1.0 - f) * a.pose.translation() + f * b.pose.translation();
    return pose;
  }

 private:
  std::vector<Key> keys_;
  bool loop_;
};

}  // namespace

double UniformRandom(std::uint64_t& state) { return static_cast<double>(SplitMix64(state) >> 11) * 0x1.0p-53; }

Eigen::Vector3d RandomDirectionInCone(const Eigen::Vector3d& axis, double max_angle_rad, std::uint64_t& state) {
  const double cos_max = std::cos(max_angle_rad);
  const double cos_angle = 1.0 - UniformRandom(state) * (1.0 - cos_max);
  const double sin_angle = std::sqrt(std::max(0.0, 1.0 - cos_angle * cos_angle));
  const double phi = 2.0 * M_PI * UniformRandom(state);
  const Eigen::Vector3d a = axis.normalized();
  const Eigen::Vector3d e1 = a.unitOrthogonal(), e2 = a.cross(e1);
  return cos_angle * a + sin_angle * (std::cos(phi) * e1 + std::sin(phi) * e2);
}

Eigen::Matrix3d FacingRotation(const Eigen::Vector3d& facing_tracker, const Eigen::Vector3d& tool_facing,
                               double roll_rad) {
  auto frame = [](const Eigen::Vector3d& z_axis, const Eigen::Vector3d& up) {
    const Eigen::Vector3d z = z_axis.normalized();
    Eigen::Vector3d y = up - up.dot(z) * z;
    if (y.norm() < 1e-6) y = z.unitOrthogonal();
    y.normalize();
    Eigen::Matrix3d m;
    m.col(0) = y.cross(z);
    m.col(1) = y;
    m.col(2) = z;
    return m;
  };
  const Eigen::Matrix3d tracker_frame = frame(facing_tracker, Eigen::Vector3d::UnitY());
  const Eigen::Matrix3d tool_frame = frame(tool_facing, Eigen::Vector3d::UnitY());
  return Eigen::AngleAxisd(roll_rad, facing_tracker.normalized()).toRotationMatrix() * tracker_frame *
         tool_frame.transpose();
}

std::shared_ptr<const SceneMotion> ParseMotion(const json& object, const std::string& where,
                                               const MotionContext& context) {
  if (!object.is_object()) Fail(where, "expected an object");
  auto type_it = object.find("type");
  if (type_it == object.end()) Fail(where + ".type", "missing");
  if (!type_it->is_string()) Fail(where + ".type", "expected a string");
  const std::string type = type_it->get<std::string>();
  const double deg = M_PI / 180.0;
  if (type == "static") {
    CheckKeys(object, where, {"type", "position", "tip", "rotation", "axis_angle_deg", "roll_deg", "tilt_deg"});
    return std::make_shared<StaticMotion>(ResolvePose(ParsePose(object, where, context), context));
  }
  if (type == "random_facing") {
    CheckKeys(object, where, {"type", "centre", "extent", "max_angle_deg", "roll_deg"});
    const Box box = ParseBox(object, where);
    const double max_angle = Number(object, "max_angle_deg", where, 30.0, 0.0, 89.0) * deg;
    double roll_min = 0.0, roll_max = 2.0 * M_PI;
    if (auto it = object.find("roll_deg"); it != object.end()) {
      if (!it->is_array() || it->size() != 2 || !(*it)[0].is_number() || !(*it)[1].is_number())
        Fail(where + ".roll_deg", "expected [min, max] in degrees");
      roll_min = (*it)[0].get<double>() * deg;
      roll_max = (*it)[1].get<double>() * deg;
    }
    return std::make_shared<RandomFacingMotion>(box, max_angle, roll_min, roll_max, context);
  }
  if (type == "cmm_steps") {
    CheckKeys(object, where, {"type", "start", "axis", "step_mm", "steps", "frames_per_step"});
    auto start_it = object.find("start");
    if (start_it == object.end() || !start_it->is_object()) Fail(where + ".start", "missing pose object");
    CheckKeys(*start_it, where + ".start", kPoseKeys);
    const Eigen::Isometry3d start = ResolvePose(ParsePose(*start_it, where + ".start", context), context);
    const Eigen::Vector3d axis = Vector(object, "axis", where);
    if (!(axis.norm() > 0)) Fail(where + ".axis", "must be non-zero");
    const double step = Number(object, "step_mm", where, std::nullopt, -1e4, 1e4);
    const int steps = static_cast<int>(Number(object, "steps", where, std::nullopt, 1, 1e6));
    const int frames_per_step = static_cast<int>(Number(object, "frames_per_step", where, 1.0, 1, 1e9));
    return std::make_shared<CmmStepsMotion>(start, axis.normalized(), step, steps, frames_per_step);
  }
  if (type == "smooth_random") {
    CheckKeys(object, where, {"type", "centre", "extent", "max_angle_deg", "roll_deg", "period_s"});
    return std::make_shared<SmoothRandomMotion>(ParseBox(object, where),
                                                Number(object, "max_angle_deg", where, 25.0, 0, 89) * deg,
                                                Number(object, "roll_deg", where, 30.0, 0, 180) * deg,
                                                Number(object, "period_s", where, 6.0, 1e-3, 1e6), context);
  }
  if (type == "pivot") {
    CheckKeys(object, where, {"type", "tip", "max_angle_deg", "roll_deg", "period_s"});
    if (!context.tool_tip) Fail(where + ".type", "pivot needs a tool with a tip");
    return std::make_shared<PivotMotion>(Vector(object, "tip", where),
                                         Number(object, "max_angle_deg", where, 30.0, 0, 80) * deg,
                                         Number(object, "roll_deg", where, 20.0, 0, 180) * deg,
                                         Number(object, "period_s", where, 8.0, 1e-3, 1e6), context);
  }
  if (type == "keyframes") {
    CheckKeys(object, where, {"type", "keyframes", "loop"});
    auto it = object.find("keyframes");
    if (it == object.end() || !it->is_array() || it->empty())
      Fail(where + ".keyframes", "expected a non-empty array");
    std::vector<KeyframeMotion::Key> keys;
    for (std::size_t i = 0; i < it->size(); ++i) {
      const std::string key_where = where + ".keyframes[" + std::to_string(i) + "]";
      const json& key = (*it)[i];
      if (!key.is_object()) Fail(key_where, "expected an object");
      CheckKeys(key, key_where, {"time_s", "position", "tip", "rotation", "axis_angle_deg", "roll_deg", "tilt_deg"});
      const double time = Number(key, "time_s", key_where, std::nullopt);
      if (!keys.empty() && time <= keys.back().time_s) Fail(key_where + ".time_s", "times must increase");
      keys.push_back({time, ResolvePose(ParsePose(key, key_where, context), context)});
    }
    bool loop = false;
    if (auto loop_it = object.find("loop"); loop_it != object.end()) {
      if (!loop_it->is_boolean()) Fail(where + ".loop", "expected true or false");
      loop = loop_it->get<bool>();
    }
    return std::make_shared<KeyframeMotion>(std::move(keys), loop);
  }
  Fail(where + ".type", "unknown motion '" + type +
                            "' (expected static, random_facing, cmm_steps, smooth_random, pivot, keyframes)");
}

}  // namespace nir
