// Full search against tracking mode on the same frames (tracking_timing.h); poses as the tracker
// reports them (Reconstruction/tool_pose_estimation.h) against the synthetic truth.
#include "Testing/tracking_timing.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include "Reconstruction/tool_pose_estimation.h"

namespace nir {
namespace {

// The pose the tracker reports for a match (Reconstruction/tool_pose_estimation.h: the markers seen by
// both cameras and, for a tool completed with markers seen by one, their rays); empty when not visible.
std::optional<Eigen::Isometry3d> TimingMatchPose(const ToolDefinition& tool, const ToolMatch& match) {
  const ToolPose pose = EstimateToolPose(tool, match);
  if (!pose.visible) return std::nullopt;
  return pose.tracker_from_tool;
}

// The point whose error decides a wrong pose: the tip, or the marker farthest from the centroid.
Eigen::Vector3d TimingCheckPoint(const ToolDefinition& tool) {
  if (tool.tip) return *tool.tip;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& m : tool.markers) centroid += m;
  centroid /= static_cast<double>(tool.markers.size());
  Eigen::Vector3d far = tool.markers.front();
  for (const auto& m : tool.markers)
    if ((m - centroid).norm() > (far - centroid).norm()) far = m;
  return far;
}

struct TimingTally {
  ModeFigures figures;
  double tip_sq = 0.0;
  int tip_n = 0;
  std::vector<double> ms;
};

// Scores one frame's matches against the truth; returns each reported tool's check-point position.
std::vector<std::optional<Eigen::Vector3d>> TimingScore(const std::vector<ToolDefinition>& tools, const SyntheticFrame& frame,
                                                        const FrameMatches& matches, double wrong_pose_mm, TimingTally* tally) {
  std::vector<std::optional<Eigen::Vector3d>> points(tools.size());
  std::vector<bool> reported(tools.size(), false);
  for (const ToolMatch& match : matches.tools) {
    const ToolDefinition& tool = tools[match.tool];
    const auto& truth = frame.truth_tracker_from_tool[match.tool];
    const auto pose = TimingMatchPose(tool, match);
    if (!pose) continue;
    const Eigen::Vector3d point = *pose * TimingCheckPoint(tool);
    points[match.tool] = point;
    const double error = truth ? (point - *truth * TimingCheckPoint(tool)).norm() : 1e9;
    if (error > wrong_pose_mm) {
      ++tally->figures.wrong;
      continue;
    }
    reported[match.tool] = true;
    if (tool.tip) {
      tally->tip_sq += error * error;
      ++tally->tip_n;
    }
  }
  for (std::size_t t = 0; t < tools.size(); ++t) {
    const int min_visible = std::clamp(tools[t].min_visible_markers, 3, static_cast<int>(tools[t].markers.size()));
    if (!frame.truth_tracker_from_tool[t] || frame.markers_seen_in_both[t] < min_visible) continue;
    ++tally->figures.tool_frames_visible;
    tally->figures.found += reported[t];
  }
  return points;
}

enum class TimingDifference { kSame, kMoreMarkers, kOther };

// How `tracking`'s matches differ from the full search's `full`: kMoreMarkers when they report the
// same tools and differ only where tracking mode matched in both views a marker the full search left
// unmatched or to one view, every marker the full search matched in both views being matched alike.
TimingDifference TimingCompareMatches(const FrameMatches& full, const FrameMatches& tracking) {
  if (full.tools.size() != tracking.tools.size()) return TimingDifference::kOther;
  bool more = false;
  for (std::size_t t = 0; t < full.tools.size(); ++t) {
    if (full.tools[t].tool != tracking.tools[t].tool) return TimingDifference::kOther;
    for (std::size_t m = 0; m < full.tools[t].markers.size(); ++m) {
      const MarkerMatch& a = full.tools[t].markers[m];
      const MarkerMatch& b = tracking.tools[t].markers[m];
      if (a.left == b.left && a.right == b.right) continue;
      if (a.point || !b.point) return TimingDifference::kOther;
      more = true;
    }
  }
  return more ? TimingDifference::kMoreMarkers : TimingDifference::kSame;
}

double TimingElapsedMs(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

ModeComparison CompareRecognitionModes(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                                       const std::vector<SyntheticFrame>& frames,
                                       const TrackingModeOptions& options, int repeats, double wrong_pose_mm) {
  ModeComparison out;
  out.frames = static_cast<int>(frames.size());
  TimingTally full, tracking;
  double between_sq = 0.0;
  int between_n = 0;
  for (int r = 0; r < std::max(1, repeats); ++r) {
    DefaultRecognizer full_search(rig, tools);
    TrackingRecognizer tracker(rig, tools, options);
    const bool score = r == 0;
    for (const SyntheticFrame& frame : frames) {
      auto start = std::chrono::steady_clock::now();
      const FrameMatches expected = full_search.Recognize(frame.left, frame.right);
      full.ms.push_back(TimingElapsedMs(start));
      start = std::chrono::steady_clock::now();
      const FrameMatches got = tracker.Recognize(frame.left, frame.right);
      tracking.ms.push_back(TimingElapsedMs(start));
      if (!score) continue;
      const auto full_points = TimingScore(tools, frame, expected, wrong_pose_mm, &full);
      const auto tracking_points = TimingScore(tools, frame, got, wrong_pose_mm, &tracking);
      const TimingDifference difference = TimingCompareMatches(expected, got);
      out.frames_differing += difference != TimingDifference::kSame;
      out.frames_with_more_markers += difference == TimingDifference::kMoreMarkers;
      for (std::size_t t = 0; t < tools.size(); ++t)
        if (tools[t].tip && full_points[t] && tracking_points[t]) {
          between_sq += (*full_points[t] - *tracking_points[t]).squaredNorm();
          ++between_n;
        }
    }
    if (score) {
      out.full_searches = tracker.counts().full_searches;
      out.inconsistencies = tracker.counts().inconsistencies;
      out.reasons = tracker.counts().reasons;
      out.tools_lost = tracker.counts().tools_lost;
    }
  }
  for (TimingTally* tally : {&full, &tracking}) {
    tally->figures.recognize = Summarize(tally->ms);
    tally->figures.tip_rms_mm = tally->tip_n ? std::sqrt(tally->tip_sq / tally->tip_n) : 0.0;
  }
  out.full = full.figures;
  out.tracking = tracking.figures;
  out.tip_rms_between_mm = between_n ? std::sqrt(between_sq / between_n) : 0.0;
  return out;
}

CrossingFigures CompareCrossing(const StereoRig& rig, const std::vector<ToolDefinition>& tools, int crossing,
                                const std::vector<SyntheticFrame>& frames, const TrackingModeOptions& options) {
  CrossingFigures out;
  DefaultRecognizer full_search(rig, tools);
  TrackingRecognizer tracker(rig, tools, options);
  const int min_visible = std::clamp(tools[crossing].min_visible_markers, 3, static_cast<int>(tools[crossing].markers.size()));
  for (int f = 0; f < static_cast<int>(frames.size()); ++f) {
    const bool visible = frames[f].markers_seen_in_both[crossing] >= min_visible;
    const auto has = [&](const FrameMatches& m) {
      return std::any_of(m.tools.begin(), m.tools.end(), [&](const ToolMatch& t) { return t.tool == crossing; });
    };
    const bool full = has(full_search.Recognize(frames[f].left, frames[f].right));
    const bool tracked = has(tracker.Recognize(frames[f].left, frames[f].right));
    if (visible) {
      if (out.first_visible < 0) out.first_visible = f;
      out.last_visible = f;
    }
    if (full) {
      if (out.first_full < 0) out.first_full = f;
      out.last_full = f;
    }
    if (tracked) {
      if (out.first_tracking < 0) out.first_tracking = f;
      out.last_tracking = f;
    }
    out.reported_not_visible_full += full && !visible;
    out.reported_not_visible_tracking += tracked && !visible;
  }
  return out;
}

}  // namespace nir
