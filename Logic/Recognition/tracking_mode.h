// Tracking-mode recognition: the tools found in the previous frame are verified first, at poses
// predicted by constant velocity (the previous two poses; Bar-Shalom, Li & Kirubarajan, "Estimation
// with Applications to Tracking and Navigation", 2001, 6.3: the constant-velocity model), and only the
// detections none of them explains are searched (DefaultRecognizer::RecognizeGuided). A full search
// runs every `full_search_every` frames, on the first frame, whenever nothing is tracked, and on any
// inconsistency (a look-alike as good, a hypothesis among the unexplained detections). A prediction the
// frame does not bear out (the tool left the view, turned away or is hidden) is searched for among the
// unexplained detections with the tools not tracked, on detections of the whole image; found there, it
// is an inconsistency. What is reported is always what the full search's rules accept: a
// prediction only seeds the match; identity never comes from the previous frame (the paper's A and B,
// one plate seen from its two sides, are told apart by the facing test in every frame).
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "Recognition/default_recognizer.h"
#include "Recognition/recognizer.h"

namespace nir {

struct TrackingModeOptions {
  // A full search at least every this many frames (1: every frame, i.e. tracking mode off). At
  // 210 Hz, 20 frames are 95 ms: the longest a tool entering the view waits when the search of the
  // unexplained detections alone cannot find it (e.g. three markers in both views and more in one).
  int full_search_every = 20;
  // How far a marker may lie from its predicted position: without a velocity (the frame after a full
  // search found the tool) window_mm (12 mm per frame: 2.5 m/s at 210 Hz); with one, base_window_mm
  // plus half of the predicted step, at most window_mm.
  double window_mm = 12.0;
  double base_window_mm = 3.0;
};

struct TrackingModeCounts {
  int frames = 0;
  int full_searches = 0;      // of which periodic, first or nothing tracked
  int inconsistencies = 0;    // guided frames that fell back to a full search
  int tools_lost = 0;         // predictions not borne out, searched for among the unexplained detections
  std::map<std::string, int> reasons;  // inconsistencies by reason (GuidedRecognition::inconsistency less the tool)
};

class TrackingRecognizer : public Recognizer {
 public:
  // Throws std::invalid_argument as DefaultRecognizer does, or when full_search_every < 1.
  TrackingRecognizer(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                     TrackingModeOptions options = {}, DefaultRecognizerOptions recognizer_options = {});
  // Keeps the tracked tools between calls: frames must come in order, from one thread at a time.
  // TryTracked, then SearchFully when it declines.
  FrameMatches Recognize(const ViewDetections& left, const ViewDetections& right) override;
  std::string name() const override { return "tracking"; }

  // The two halves of Recognize, for a caller that detects only around the predictions
  // (Tracking/detection_windows.h) and must detect the whole image before a full search.
  // The predictions the next frame is verified against; empty when it is searched fully (the period
  // is due, or nothing is tracked).
  std::vector<PredictedTool> PlannedPredictions() const;
  // Counts the frame and verifies the predictions: the matches when consistent; nullopt when the
  // frame must be searched fully (the period is due, nothing is tracked, or an inconsistency, whose
  // reason is kept). Then call SearchFully for the same frame, on detections of the whole image.
  // whole_image false (detections of windows only): a tool lost from its windows may lie elsewhere,
  // so that declines too, with needs_whole_image(): call TryTracked again for the same frame with the
  // whole image's detections (it is counted once), then SearchFully if that declines.
  std::optional<FrameMatches> TryTracked(const ViewDetections& left, const ViewDetections& right,
                                         bool whole_image = true);
  bool needs_whole_image() const { return retry_whole_image_; }
  // The full search of this frame (after TryTracked declined it).
  FrameMatches SearchFully(const ViewDetections& left, const ViewDetections& right);
  // Per tool, where the detections deciding its verification lie, tool frame
  // (DefaultRecognizer::EvidencePoints), and how far a look-alike's refit may move them.
  const std::vector<std::vector<Eigen::Vector3d>>& evidence_points() const { return evidence_points_; }
  double evidence_margin_mm() const { return recognizer_.evidence_margin_mm(); }

  // Forgets every tracked tool: the next frame is searched fully.
  void Reset();
  bool last_was_full_search() const { return last_full_; }
  // Why the last guided frame fell back to a full search; empty when it did not.
  const std::string& last_inconsistency() const { return last_inconsistency_; }
  const TrackingModeCounts& counts() const { return counts_; }

 private:
  struct Track {
    bool seen = false;
    bool has_previous = false;  // seen in the frame before too: a velocity
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    Eigen::Isometry3d previous = Eigen::Isometry3d::Identity();
    int markers = 0;  // matched in both views
  };
  std::vector<PredictedTool> Predictions() const;
  void Update(const FrameMatches& matches, const std::vector<Eigen::Isometry3d>* poses);

  DefaultRecognizer recognizer_;
  TrackingModeOptions options_;
  std::vector<Track> tracks_;
  int frames_since_full_ = 0;
  bool last_full_ = true;
  bool retry_whole_image_ = false;  // TryTracked declined a windowed frame for a lost tool
  std::string last_inconsistency_;
  TrackingModeCounts counts_;
  std::vector<std::vector<Eigen::Vector3d>> evidence_points_;
};

}  // namespace nir
