// Tool learning while tracking: tool_learning_session.h.
#include "Calibration/tool_learning_session.h"

#include <fmt/format.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "Geometry/tool_symmetry.h"

namespace nir {

ToolLearningSession::ToolLearningSession(std::vector<Eigen::Vector3d> camera_centres, int offer_every)
    : camera_centres_(std::move(camera_centres)), offer_every_(std::max(1, offer_every)) {}

void ToolLearningSession::Start(ToolLearningOptions options) {
  std::lock_guard<std::mutex> lock(mutex_);
  learner_ = std::make_unique<ToolLearner>(options);
  active_ = true;
  offered_ = 0;
}

void ToolLearningSession::Cancel() {
  std::lock_guard<std::mutex> lock(mutex_);
  active_ = false;
  learner_.reset();
}

void ToolLearningSession::Offer(const std::vector<Eigen::Vector3d>& stray_markers) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!active_ || !learner_) return;
  if (offered_++ % offer_every_ != 0) return;
  learner_->Add(stray_markers, camera_centres_);
}

ToolLearningStatus ToolLearningSession::Status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  ToolLearningStatus status;
  status.active = active_;
  if (learner_) {
    status.progress = learner_->Progress();
    status.done = learner_->Done();
  }
  return status;
}

LearnedTool ToolLearningSession::Finish(const std::string& name) {
  std::lock_guard<std::mutex> lock(mutex_);
  active_ = false;
  if (!learner_) throw ToolLearningError("no tool is being learned: start showing the tool first");
  return learner_->Finish(name);
}

void WriteLearnedToolFile(const ToolDefinition& tool, const std::string& path) {
  nlohmann::json written = ToolDefinitionToJson(tool);
  written["min_visible_markers"] = tool.min_visible_markers;
  std::ofstream file(path);
  file << written.dump(2) << "\n";
  if (!file) throw ToolFileError(path, "cannot write tool file");
}

LearnedToolCheck CheckLearnedTool(const ToolDefinition& learned, const std::vector<ToolDefinition>& known,
                                  double tolerance_mm) {
  std::vector<ToolDefinition> tools = known;
  tools.push_back(learned);
  const ToolSetReport report = CheckToolSet(tools, tolerance_mm);
  LearnedToolCheck check;
  for (const auto& c : report.coincidences) {
    if (c.first != learned.name && c.second != learned.name) continue;
    check.identifiable = check.identifiable && c.facing_distinguishes;
    check.findings.push_back(fmt::format("same rigid body: {} and {} (rms {:.3f} mm){}", c.first, c.second, c.rms_mm,
                                         c.facing_distinguishes ? ", told apart by the side seen" : ", NOT told apart"));
  }
  for (const auto& c : report.self_symmetries) {
    if (c.first != learned.name) continue;
    check.identifiable = check.identifiable && c.facing_distinguishes;
    check.findings.push_back(fmt::format("self-symmetric: {} (rms {:.3f} mm){}", c.first, c.rms_mm,
                                         c.facing_distinguishes ? ", told apart by the side seen"
                                                                : ", its pose is ambiguous"));
  }
  return check;
}

}  // namespace nir
