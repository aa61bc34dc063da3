// Tracking-mode recognition (tracking_mode.h): constant-velocity prediction of the tracked tools
// (Bar-Shalom et al. 2001, 6.3), verification by DefaultRecognizer::RecognizeGuided, full search
// (default_recognizer.h) at a fixed period and on any inconsistency.
#include "Recognition/tracking_mode.h"

#include <algorithm>
#include <stdexcept>

#include "Geometry/rigid_fit.h"

namespace nir {

TrackingRecognizer::TrackingRecognizer(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                                       TrackingModeOptions options, DefaultRecognizerOptions recognizer_options)
    : recognizer_(rig, tools, recognizer_options), options_(options), tracks_(tools.size()) {
  if (options_.full_search_every < 1)
    throw std::invalid_argument("full_search_every must be at least 1 (got " +
                                std::to_string(options_.full_search_every) + ")");
  if (!(options_.window_mm > 0.0) || !(options_.base_window_mm > 0.0))
    throw std::invalid_argument("tracking-mode windows must be positive");
  for (std::size_t t = 0; t < tools.size(); ++t) evidence_points_.push_back(recognizer_.EvidencePoints(static_cast<int>(t)));
}

void TrackingRecognizer::Reset() {
  tracks_.assign(tracks_.size(), Track{});
  frames_since_full_ = 0;
  retry_whole_image_ = false;
}

std::vector<PredictedTool> TrackingRecognizer::Predictions() const {
  const auto& tools = recognizer_.tools();
  std::vector<PredictedTool> predicted;
  for (std::size_t t = 0; t < tracks_.size(); ++t) {
    const Track& track = tracks_[t];
    if (!track.seen) continue;
    PredictedTool p;
    p.tool = static_cast<int>(t);
    // A marker lost since the last frame (merged with a stray, hidden) needs no full search: its
    // absence is weighed by the negative evidence and the look-alikes as the full search weighs it.
    p.min_markers = 0;
    if (track.has_previous) {
      // Constant velocity: this frame's motion is the last one's, tracker frame.
      p.tracker_from_tool = track.pose * track.previous.inverse() * track.pose;
      double step = 0.0;
      for (const Eigen::Vector3d& marker : tools[t].markers)
        step = std::max(step, (p.tracker_from_tool * marker - track.pose * marker).norm());
      p.window_mm = std::min(options_.window_mm, options_.base_window_mm + 0.5 * step);
      p.still_tracker_from_tool = track.pose;
      p.still_window_mm = options_.window_mm;
    } else {
      p.tracker_from_tool = track.pose;
      p.window_mm = options_.window_mm;
    }
    predicted.push_back(p);
  }
  return predicted;
}

void TrackingRecognizer::Update(const FrameMatches& matches, const std::vector<Eigen::Isometry3d>* poses) {
  const auto& tools = recognizer_.tools();
  std::vector<Track> next(tracks_.size());
  for (std::size_t i = 0; i < matches.tools.size(); ++i) {
    const ToolMatch& match = matches.tools[i];
    Track& track = next[match.tool];
    std::vector<Eigen::Vector3d> source, target;
    for (std::size_t m = 0; m < match.markers.size(); ++m)
      if (match.markers[m].point) {
        source.push_back(tools[match.tool].markers[m]);
        target.push_back(*match.markers[m].point);
      }
    track.markers = static_cast<int>(source.size());
    if (poses) {
      track.pose = (*poses)[i];
    } else {
      const auto fit = TryFitRigid(source, target);
      if (!fit) continue;  // not trackable; the next frame searches for it
      track.pose = fit->target_from_source;
    }
    track.seen = true;
    track.has_previous = tracks_[match.tool].seen;
    track.previous = tracks_[match.tool].pose;
  }
  tracks_ = std::move(next);
}

std::vector<PredictedTool> TrackingRecognizer::PlannedPredictions() const {
  if (frames_since_full_ + 1 >= options_.full_search_every) return {};
  return Predictions();
}

std::optional<FrameMatches> TrackingRecognizer::TryTracked(const ViewDetections& left, const ViewDetections& right,
                                                           bool whole_image) {
  if (!retry_whole_image_) ++counts_.frames;  // a retry is the same frame
  retry_whole_image_ = false;
  last_inconsistency_.clear();
  const std::vector<PredictedTool> predicted = PlannedPredictions();
  if (predicted.empty()) return std::nullopt;
  GuidedRecognition guided = recognizer_.RecognizeGuided(left, right, predicted, /*allow_lost=*/true);
  if (guided.consistent && !guided.lost.empty() && !whole_image) {
    retry_whole_image_ = true;
    return std::nullopt;
  }
  if (!guided.consistent) {
    ++counts_.inconsistencies;
    last_inconsistency_ = guided.inconsistency;
    ++counts_.reasons[last_inconsistency_.substr(0, last_inconsistency_.find(':'))];
    return std::nullopt;
  }
  ++frames_since_full_;
  last_full_ = false;
  counts_.tools_lost += static_cast<int>(guided.lost.size());
  Update(guided.matches, &guided.tracker_from_tool);
  return std::move(guided.matches);
}

FrameMatches TrackingRecognizer::SearchFully(const ViewDetections& left, const ViewDetections& right) {
  ++counts_.full_searches;
  retry_whole_image_ = false;
  frames_since_full_ = 0;
  last_full_ = true;
  FrameMatches matches = recognizer_.Recognize(left, right);
  Update(matches, nullptr);
  return matches;
}

FrameMatches TrackingRecognizer::Recognize(const ViewDetections& left, const ViewDetections& right) {
  if (std::optional<FrameMatches> tracked = TryTracked(left, right)) return std::move(*tracked);
  return SearchFully(left, right);
}

}  // namespace nir
