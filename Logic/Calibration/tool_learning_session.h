// Learning a new tool while the tracker runs (the Slicer module's "New tool" step): the tracker's
// thread offers every frame's unexplained markers, the user's thread starts, watches and finishes.
// A ToolLearner (tool_learning.h) underneath, behind a mutex; one tool at a time. What a learned tool's
// file holds and how it is checked against the known tools is shared with `nirtrack tools --learn`
// (WriteLearnedToolFile, CheckLearnedTool).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "Calibration/tool_learning.h"

namespace nir {

struct ToolLearningStatus {
  bool active = false;          // collecting
  bool done = false;            // target uncertainty reached with enough views and rotation
  ToolLearningProgress progress;
};

class ToolLearningSession {
 public:
  // camera_centres: the left and right cameras' centres in the tracker frame (the side a tool is seen
  // from). offer_every: one frame in this many is kept (a learner refits over every frame it holds,
  // and neighbouring frames at 60 Hz add little).
  explicit ToolLearningSession(std::vector<Eigen::Vector3d> camera_centres, int offer_every = 4);

  // Starts collecting afresh (what was collected before is forgotten).
  void Start(ToolLearningOptions options = {});
  void Cancel();
  // Tracker thread: one frame's unexplained markers (TrackedFrame::stray_markers); ignored unless
  // collecting.
  void Offer(const std::vector<Eigen::Vector3d>& stray_markers);
  ToolLearningStatus Status() const;
  // Stops collecting and learns the tool named `name`. Throws ToolLearningError with the reason (also
  // when nothing was collected).
  LearnedTool Finish(const std::string& name);

 private:
  const std::vector<Eigen::Vector3d> camera_centres_;
  const int offer_every_;
  mutable std::mutex mutex_;
  std::unique_ptr<ToolLearner> learner_;
  bool active_ = false;
  long long offered_ = 0;
};

// The tool file of a learned tool (with a tip, when one was added), written to `path`
// (min_visible_markers written even at its default, so the file says what it was learned with).
// Throws ToolFileError when it cannot be written.
void WriteLearnedToolFile(const ToolDefinition& tool, const std::string& path);

// The learned tool against the known tools and itself (tool_symmetry.h): a line per rigid coincidence
// or symmetry that involves it, and whether its poses can be told apart.
struct LearnedToolCheck {
  std::vector<std::string> findings;  // "same rigid body: ToolC and New (rms 0.012 mm), NOT told apart"
  bool identifiable = true;
};
LearnedToolCheck CheckLearnedTool(const ToolDefinition& learned, const std::vector<ToolDefinition>& known,
                                  double tolerance_mm = 0.5);

}  // namespace nir
