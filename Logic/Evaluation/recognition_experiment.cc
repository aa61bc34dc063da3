// Experiment 1, recognition (paper sec. 3.2: two tools placed at random, 100 images, with and without
// four interfering loose spheres; 96 % and 95 %). Two of the paper's tools A, B, C are placed per frame
// (the third is absent), facing the rig within 50 degrees at 1.2-1.8 m; all three are configured, so
// mistaking A for its mirror B is possible and counted. A reported pose is wrong when its tool is not in
// the frame or its tip is more than 2 mm from the truth.
#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "Evaluation/experiments.h"
#include "Evaluation/pose_sampling.h"
#include "Evaluation/pose_sequence_motion.h"
#include "Geometry/rigid_fit.h"
#include "Simulation/stereo_simulator.h"

namespace nir {
namespace {

constexpr double kWrongTipMm = 2.0;

// The calibrated rig's left-camera frame is itself an estimate: its principal point and orientation
// errors turn the whole reconstruction by a fraction of a milliradian about the camera, about 1-2 mm
// at 1.8 m. Like the paper's CMM (moves, not absolute positions) and any navigation system (which
// registers the tracker to the patient), absolute poses are compared after one rigid registration of
// the tracker frame to the truth per run: a least-squares fit of every reported marker (Arun et al.
// 1987, Geometry/rigid_fit.h), refitted once without the markers more than 1 mm off (wrong poses).
Eigen::Isometry3d RegisterToTruth(const std::vector<Eigen::Vector3d>& reported,
                                  const std::vector<Eigen::Vector3d>& truth) {
  if (reported.size() < 3) return Eigen::Isometry3d::Identity();
  RigidFitResult fit = FitRigid(reported, truth);
  std::vector<Eigen::Vector3d> kept_reported, kept_truth;
  for (std::size_t i = 0; i < reported.size(); ++i)
    if (fit.residuals[i] <= 1.0) {
      kept_reported.push_back(reported[i]);
      kept_truth.push_back(truth[i]);
    }
  if (kept_reported.size() >= 3) fit = FitRigid(kept_reported, kept_truth);
  return fit.target_from_source;
}

RecognitionResult RunCondition(const ExperimentSetup& setup, int frames, int loose_count,
                               std::uint64_t seed) {
  const std::vector<ToolDefinition> tools = {PaperTool('A'), PaperTool('B'), PaperTool('C')};
  PlacementLimits limits;
  limits.max_facing_angle_deg = 50.0;
  std::uint64_t rng = seed;
  std::vector<std::vector<Eigen::Isometry3d>> poses(tools.size());
  std::vector<std::vector<Eigen::Vector3d>> loose(loose_count);
  for (int f = 0; f < frames; ++f) {
    const int absent = static_cast<int>(UniformRandom(rng) * 3.0) % 3;
    std::vector<Eigen::Vector3d> placed;
    for (int t = 0; t < 3; ++t) {
      if (t == absent) {
        poses[t].push_back(AbsentPose());
        continue;
      }
      auto pose = SampleToolPlacement(setup.true_rig, tools[t], limits, rng, placed, 230.0);
      if (!pose) throw std::runtime_error("recognition: the rig cannot see a tool at 1.2-1.8 m");
      placed.push_back(*pose * MarkerCentroid(tools[t]));
      poses[t].push_back(*pose);
    }
    for (int s = 0; s < loose_count; ++s) {
      // Anywhere in the working volume the tools occupy, at least 20 mm from every tool marker.
      for (int attempt = 0; attempt < 1000; ++attempt) {
        const Eigen::Vector3d direction =
            RandomDirectionInCone(RigViewingAxis(setup.true_rig), 14.0 * M_PI / 180.0, rng);
        const Eigen::Vector3d p =
            RigCentre(setup.true_rig) + (1200.0 + 600.0 * UniformRandom(rng)) * direction;
        bool clear = true;
        for (int t = 0; t < 3; ++t)
          for (const auto& m : tools[t].markers) clear = clear && (poses[t].back() * m - p).norm() > 20.0;
        if (clear || attempt == 999) {
          loose[s].push_back(p);
          break;
        }
      }
    }
  }
  StereoSimulator simulator(MakeReplayScene(setup, tools, poses, loose, MixSeed(seed, 7)));
  std::vector<EvaluationArm> arms =
      MakeArms({"default", "paper"}, setup.true_rig, setup.calibrated_rig, tools);
  RecognitionResult result;
  result.frames = frames;
  result.loose_spheres = loose_count;
  result.counts.resize(arms.size());
  for (const auto& arm : arms) {
    result.arms.push_back(arm.key());
    result.arm_labels.push_back(arm.label());
  }
  // Per arm and tool-frame, what was reported; counted after the calibrated arms' frame registration.
  struct Record {
    bool truth_visible = false, present = false, all_markers = false, reported = false;
    std::optional<Eigen::Vector3d> tip;
    Eigen::Vector3d true_tip = Eigen::Vector3d::Zero();
  };
  std::vector<std::vector<Record>> records(arms.size());
  std::vector<std::vector<Eigen::Vector3d>> reported_markers(arms.size()), true_markers(arms.size());
  for (int f = 0; f < frames; ++f) {
    const SimulatedFrame frame = simulator.Render(f);
    for (std::size_t a = 0; a < arms.size(); ++a) {
      const TrackedFrame tracked = arms[a].Track(frame.frame);
      for (std::size_t t = 0; t < tools.size(); ++t) {
        const ToolPose& truth = frame.truth.tools[t];
        const ToolPose& reported = tracked.tools[t];
        Record r;
        r.truth_visible = truth.visible;
        r.present = poses[t][f].translation().z() > 0.0;
        int markers_seen = 0;
        for (const auto& m : truth.markers) markers_seen += m.has_value();
        r.all_markers = markers_seen == static_cast<int>(tools[t].markers.size());
        r.reported = reported.visible;
        if (reported.visible) r.tip = reported.tip;
        r.true_tip = frame.state.tracker_from_tool[t] * *tools[t].tip;
        if (reported.visible && r.present)
          for (std::size_t m = 0; m < reported.markers.size(); ++m)
            if (reported.markers[m]) {
              reported_markers[a].push_back(*reported.markers[m]);
              true_markers[a].push_back(frame.state.tracker_from_tool[t] * tools[t].markers[m]);
            }
        records[a].push_back(r);
      }
    }
    if (setup.progress && (f + 1) % 25 == 0)
      setup.progress("recognition (" + std::to_string(loose_count) + " loose spheres): frame " +
                     std::to_string(f + 1) + "/" + std::to_string(frames));
  }
  for (std::size_t a = 0; a < arms.size(); ++a) {
    RecognitionCounts& c = result.counts[a];
    const Eigen::Isometry3d true_from_tracker =
        arms[a].rig_label() == "calibrated" ? RegisterToTruth(reported_markers[a], true_markers[a])
                                            : Eigen::Isometry3d::Identity();
    c.registration_rotation_deg = Eigen::AngleAxisd(true_from_tracker.linear()).angle() * 180.0 / M_PI;
    c.registration_translation_mm = true_from_tracker.translation().norm();
    for (const Record& r : records[a]) {
      const std::optional<double> tip_error =
          r.tip ? std::optional<double>((true_from_tracker * *r.tip - r.true_tip).norm()) : std::nullopt;
      const bool tip_ok = r.reported && tip_error && *tip_error <= kWrongTipMm;
      if (r.truth_visible) {
        ++c.tool_frames_visible;
        c.tool_frames_all_markers += r.all_markers;
        if (tip_ok) {
          ++c.found;
          c.found_all_markers += r.all_markers;
          c.max_found_tip_error_mm = std::max(c.max_found_tip_error_mm, *tip_error);
        }
        if (!r.reported) ++c.missed;
      }
      if (r.reported && !tip_ok) {
        ++c.wrong;
        if (!r.present) {
          ++c.wrong_identity;
        } else {
          ++c.wrong_tip;
          c.wrong_tip_errors_mm.push_back(tip_error.value_or(-1.0));
        }
      }
    }
  }
  return result;
}

}  // namespace

std::vector<RecognitionResult> RunRecognitionExperiment(const ExperimentSetup& setup, int frames) {
  return {RunCondition(setup, frames, 0, MixSeed(setup.seed, 101)),
          RunCondition(setup, frames, 4, MixSeed(setup.seed, 102))};
}

nlohmann::json ToJson(const RecognitionResult& r) {
  nlohmann::json arms = nlohmann::json::object();
  for (std::size_t a = 0; a < r.arms.size(); ++a) {
    const RecognitionCounts& c = r.counts[a];
    arms[r.arms[a]] = {{"label", r.arm_labels[a]},
                       {"tool_frames_visible", c.tool_frames_visible},
                       {"tool_frames_all_markers", c.tool_frames_all_markers},
                       {"found", c.found},
                       {"found_all_markers", c.found_all_markers},
                       {"missed", c.missed},
                       {"wrong", c.wrong},
                       {"wrong_identity", c.wrong_identity},
                       {"wrong_tip", c.wrong_tip},
                       {"wrong_tip_errors_mm", c.wrong_tip_errors_mm},
                       {"max_found_tip_error_mm", c.max_found_tip_error_mm},
                       {"frame_registration_rotation_deg", c.registration_rotation_deg},
                       {"frame_registration_translation_mm", c.registration_translation_mm},
                       {"success_rate", c.rate()}};
  }
  return {{"frames", r.frames},
          {"loose_spheres", r.loose_spheres},
          {"paper_success_rate", r.loose_spheres ? 0.95 : 0.96},
          {"arms", arms}};
}

}  // namespace nir
