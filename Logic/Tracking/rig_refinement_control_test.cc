// Refinement while tracking (rig_refinement_control.h) on a simulated sequence: synthetic detections
// (Testing/synthetic_detections.h) projected through the true rig, whose right camera is turned at
// 1 s by the scene key `rig_bumps` (Simulation/rig_motion.h), tracked with the rig file written before
// the bump and checked by the rig health monitor, as serve and the Slicer module wire them. Truth: the
// moved right camera the simulator projected through. Frames come every 10 ms, as from a camera, so
// that the bundle adjustment on its worker thread finishes while frames keep coming.
#include "Tracking/rig_refinement_control.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <random>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

#include "Simulation/rig_motion.h"
#include "Testing/synthetic_detections.h"
#include "Tracking/frame_processor.h"
#include "Tracking/rig_health.h"

namespace nir {
namespace {

namespace fs = std::filesystem;

constexpr double kFrameRateHz = 30.0;

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

double AngleDeg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear() * b.linear().transpose()).angle() * 180.0 / M_PI;
}

std::vector<fs::path> RefinedFiles(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().filename().string().rfind("rig-refined-", 0) == 0) files.push_back(entry.path());
  return files;
}

// The rig file, the tracker wired to it, and the simulated scene's moving right camera.
class BumpedRig {
 public:
  BumpedRig(const std::string& name, RigRefinementMode mode)
      : file_rig_(PaperRig()), tools_({PaperTool('A'), PaperTool('C')}), rng_(8) {
    dir_ = fs::path(NIR_TEST_TMP_DIR) / "rig_refinement_control" / name;
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    rig_path_ = dir_ / "rig.yml";
    SaveRig(file_rig_, rig_path_.string());
    old_bytes_ = ReadBytes(rig_path_);
    motion_ = ParseRigMotion(nlohmann::json::parse(R"({"rig_bumps": [{"time_s": 1.0, "rotation_deg": [0, 0.05, 0]}]})"));
    processor_ = std::make_shared<FrameProcessor>(file_rig_, tools_);
    monitor_ = std::make_shared<RigHealthMonitor>(file_rig_, tools_);
    processor_->SetRigHealthMonitor(monitor_);
    control_ = std::make_unique<RigRefinementControl>(mode, rig_path_.string(), file_rig_, tools_, processor_, monitor_);
  }

  // The true right camera now (after the bump: turned 0.05 deg about its vertical axis).
  Eigen::Isometry3d TrueRightFromLeft() const {
    return MovedRightFromLeft(motion_, file_rig_.right_from_left, frame_ / kFrameRateHz);
  }

  // One frame of the scene, tracked; then the control is polled. Returns the tools valid in it.
  int Step(std::vector<RigRefinementEvent>* events = nullptr) {
    StereoRig true_rig = file_rig_;
    true_rig.right_from_left = TrueRightFromLeft();
    SyntheticScene scene;
    for (const ToolDefinition& tool : tools_)
      scene.tracker_from_tool.push_back(RandomFacingPose(true_rig, tool, 1200, 1800, 35, rng_));
    const SyntheticFrame synthetic = MakeSyntheticFrame(true_rig, tools_, scene, {}, rng_);
    const ProcessedFrame processed = processor_->ProcessDetections(synthetic.left, synthetic.right);
    ++frame_;
    int valid = 0;
    for (const ToolPose& pose : processed.tracked.tools) valid += pose.visible;
    const RigRefinementEvent event = control_->Poll();
    if (events && event.kind != RigRefinementEvent::Kind::kNone) events->push_back(event);
    return valid;
  }
  int Run(int frames) {
    int valid = 0;
    for (int i = 0; i < frames; ++i) valid += Step();
    return valid;
  }
  // Frames every 10 ms until an event of `kind` (nullopt after 60 s).
  std::optional<RigRefinementEvent> RunUntil(RigRefinementEvent::Kind kind) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < deadline) {
      std::vector<RigRefinementEvent> events;
      Step(&events);
      for (const RigRefinementEvent& event : events) {
        if (event.kind == kind) return event;
        refusals_ += event.kind == RigRefinementEvent::Kind::kRefused ? event.reason + "; " : "";
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return std::nullopt;
  }
  // Through the bump to BUMPED.
  void RunToBumped() {
    Run(static_cast<int>(kFrameRateHz));  // before the bump: checked OK
    ASSERT_EQ(monitor_->Snapshot().state, RigHealthState::kOk) << monitor_->Snapshot().StatusText();
    for (int i = 0; i < 60 && monitor_->Snapshot().state != RigHealthState::kBumped; ++i) Step();
    ASSERT_EQ(monitor_->Snapshot().state, RigHealthState::kBumped) << monitor_->Snapshot().StatusText();
  }
  // The new file's right camera against the truth, and the old file's.
  void ExpectCloserToTruth(const std::string& new_path) const {
    const StereoRig refined = LoadRig(new_path);
    const Eigen::Isometry3d truth = TrueRightFromLeft();
    const double before = AngleDeg(LoadRig(rig_path_.string()).right_from_left, truth);
    const double after = AngleDeg(refined.right_from_left, truth);
    EXPECT_NEAR(before, 0.05, 1e-3);
    EXPECT_LT(after, before / 5) << new_path;
    const double t_before = (file_rig_.right_from_left.translation() - truth.translation()).norm();
    const double t_after = (refined.right_from_left.translation() - truth.translation()).norm();
    std::cout << "right camera against the truth: old file " << before << " deg, " << t_before << " mm; new file "
              << after << " deg, " << t_after << " mm\n";
    EXPECT_LT(t_after, t_before) << "translation off by " << t_after << " mm";
  }

  StereoRig file_rig_;
  std::vector<ToolDefinition> tools_;
  std::mt19937 rng_;
  fs::path dir_, rig_path_;
  std::string old_bytes_, refusals_;
  RigMotion motion_;
  int frame_ = 0;
  std::shared_ptr<FrameProcessor> processor_;
  std::shared_ptr<RigHealthMonitor> monitor_;
  std::unique_ptr<RigRefinementControl> control_;
};

TEST(RigRefinementControl, AskProposesAndWritesANewRigFileOnlyOnApply) {
  BumpedRig rig("ask", RigRefinementMode::kAsk);
  ASSERT_TRUE(rig.control_->enabled());
  const RigRefinementApplied early = rig.control_->Apply();
  EXPECT_FALSE(early.applied);
  EXPECT_EQ(early.error, "no refinement is proposed");
  rig.RunToBumped();
  EXPECT_EQ(rig.control_->Proposal(), "");
  EXPECT_EQ(rig.control_->state(), RigRefinementState::kNone);

  const std::optional<RigRefinementEvent> proposed = rig.RunUntil(RigRefinementEvent::Kind::kProposed);
  ASSERT_TRUE(proposed.has_value()) << "refused: " << rig.refusals_;
  EXPECT_EQ(proposed->summary, rig.control_->Proposal());
  EXPECT_NE(proposed->summary.find("the right camera turned"), std::string::npos) << proposed->summary;
  EXPECT_EQ(rig.control_->state(), RigRefinementState::kProposed);
  // Not applied by itself: the rig stays BUMPED (no tool valid), nothing is written.
  EXPECT_EQ(rig.Run(30), 0);
  EXPECT_EQ(rig.monitor_->Snapshot().state, RigHealthState::kBumped);
  EXPECT_TRUE(RefinedFiles(rig.dir_).empty());
  EXPECT_EQ(rig.control_->applied(), 0);
  EXPECT_FALSE(rig.control_->Proposal().empty());

  const RigRefinementApplied applied = rig.control_->Apply();
  ASSERT_TRUE(applied.applied) << applied.error;
  EXPECT_EQ(fs::path(applied.path).parent_path(), rig.dir_);  // beside the old file, named after it
  EXPECT_EQ(fs::path(applied.path).filename().string().rfind("rig-refined-", 0), 0u) << applied.path;
  EXPECT_EQ(RefinedFiles(rig.dir_).size(), 1u);
  EXPECT_EQ(ReadBytes(rig.rig_path_), rig.old_bytes_);  // the old file is kept as it was
  rig.ExpectCloserToTruth(applied.path);
  EXPECT_EQ(rig.monitor_->Snapshot().state, RigHealthState::kUnchecked);  // checked again from scratch
  EXPECT_EQ(rig.control_->state(), RigRefinementState::kApplied);
  EXPECT_EQ(rig.control_->Proposal(), "");
  EXPECT_EQ(rig.control_->applied(), 1);
  EXPECT_EQ(rig.control_->Apply().error, "no refinement is proposed");  // applied once

  // The new rig is checked and found OK: the tools are valid again.
  const int valid = rig.Run(60);
  EXPECT_EQ(rig.monitor_->Snapshot().state, RigHealthState::kOk) << rig.monitor_->Snapshot().StatusText();
  EXPECT_GT(valid, 15);
}

TEST(RigRefinementControl, AutoAppliesByItself) {
  BumpedRig rig("auto", RigRefinementMode::kAuto);
  rig.RunToBumped();
  const std::optional<RigRefinementEvent> applied = rig.RunUntil(RigRefinementEvent::Kind::kApplied);
  ASSERT_TRUE(applied.has_value()) << "refused: " << rig.refusals_;
  EXPECT_EQ(rig.monitor_->Snapshot().state, RigHealthState::kUnchecked);
  EXPECT_EQ(rig.control_->state(), RigRefinementState::kApplied);
  EXPECT_EQ(rig.control_->Proposal(), "");
  EXPECT_EQ(rig.control_->applied(), 1);
  EXPECT_EQ(RefinedFiles(rig.dir_), std::vector<fs::path>{fs::path(applied->path)});
  EXPECT_EQ(ReadBytes(rig.rig_path_), rig.old_bytes_);
  rig.ExpectCloserToTruth(applied->path);
}

TEST(RigRefinementControl, OffNeverProposes) {
  BumpedRig rig("off", RigRefinementMode::kOff);
  EXPECT_FALSE(rig.control_->enabled());
  rig.RunToBumped();
  std::vector<RigRefinementEvent> events;
  for (int i = 0; i < 200; ++i) rig.Step(&events);
  EXPECT_TRUE(events.empty());
  EXPECT_EQ(rig.control_->Proposal(), "");
  EXPECT_EQ(rig.control_->state(), RigRefinementState::kNone);
  EXPECT_EQ(rig.control_->Apply().error, "refinement is off");
  EXPECT_EQ(rig.monitor_->Snapshot().state, RigHealthState::kBumped);
  EXPECT_TRUE(RefinedFiles(rig.dir_).empty());
}

TEST(RigRefinementControl, ModesAndNewFileNames) {
  EXPECT_EQ(ParseRigRefinementMode("ask"), RigRefinementMode::kAsk);
  EXPECT_EQ(ParseRigRefinementMode("auto"), RigRefinementMode::kAuto);
  EXPECT_EQ(ParseRigRefinementMode("off"), RigRefinementMode::kOff);
  try {
    ParseRigRefinementMode("sometimes");
    FAIL() << "accepted 'sometimes'";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "rig refinement mode 'sometimes': expected ask, auto or off");
  }
  const std::string beside = RefinedRigPath("/data/rigs/bar.yml");
  EXPECT_EQ(beside.rfind("/data/rigs/bar-refined-", 0), 0u) << beside;
  EXPECT_EQ(fs::path(beside).extension(), ".yml");
  EXPECT_EQ(RefinedRigPath("").rfind("rig-refined-", 0), 0u);  // no file of its own: the current folder
}

}  // namespace
}  // namespace nir
