/*==============================================================================

  NIRTracker: the module refines a bumped rig (Refine = ask), driven as the module's timer drives it.
  The simulated scene turns the right camera by 0.05 deg at 2 s (scene key rig_bumps), as
  Testing/Python/test_rig_health.py does for `nirtrack serve --refine`: the rig check finds the rig
  BUMPED and no tool node is valid; a refinement from the tracked tool is proposed (the tool nodes'
  NIRTracker.RigRefinement says PROPOSED) and nothing is written until ApplyRigRefinement; then a new
  rig file is written (the scene's rig has no file: to the current folder, named in the message), the
  attribute says APPLIED, and once the new rig is checked the tool is valid again. Truth: the
  simulator's moved camera, which the refined rig must explain for the check to pass. An unknown
  Refine value is refused at start.

==============================================================================*/

// NIRTracker includes
#include "vtkSlicerNIRTrackerLogic.h"
#include "nirMRMLTestSupport.h"

// MRML includes
#include <vtkMRMLLinearTransformNode.h>
#include <vtkMRMLScene.h>

// VTK includes
#include <vtkNew.h>

#include <nlohmann/json.hpp>

// STD includes
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <thread>

using nirtest::Attribute;

namespace
{
namespace fs = std::filesystem;

std::vector<fs::path> RefinedFiles(const fs::path& folder)
{
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(folder))
  {
    if (entry.path().filename().string().rfind("rig-refined-", 0) == 0)
    {
      files.push_back(entry.path());
    }
  }
  return files;
}

// The module's timer until `done` (true) or the deadline (false); `each` checks every tick.
bool RunTimer(vtkSlicerNIRTrackerLogic* logic, double seconds, const std::function<bool(int valid)>& done,
              const std::function<bool(int valid)>& each = nullptr)
{
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < deadline)
  {
    const int valid = logic->UpdateTransformNodes();
    if (each && !each(valid))
    {
      return false;
    }
    if (done(valid))
    {
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}
} // namespace

int vtkSlicerNIRTrackerRigRefinementTest(int vtkNotUsed(argc), char* vtkNotUsed(argv)[])
{
  const fs::path folder = fs::current_path() / "nirtracker-rig-refinement-test";
  fs::remove_all(folder);
  fs::create_directories(folder);
  // ToolA waved briskly (a 1.5 s period), so that a 3 s window spreads its positions over 30 mm.
  const nlohmann::json scene = {
    { "frames", 0 }, { "frame_rate_hz", 30 }, { "seed", 5 },
    { "tools",
      { { { "definition", "ToolA" },
          { "motion",
            { { "type", "smooth_random" }, { "centre", { 215, 20, 1400 } }, { "extent", { 200, 120, 200 } },
              { "max_angle_deg", 20 }, { "roll_deg", 20 }, { "period_s", 1.5 } } } } } },
    { "rig_bumps", { { { "time_s", 2.0 }, { "rotation_deg", { 0, 0.05, 0 } } } } }
  };
  std::ofstream(folder / "bumped_scene.json") << scene.dump(2);

  vtkNew<vtkMRMLScene> mrmlScene;
  vtkNew<vtkSlicerNIRTrackerLogic> logic;
  logic->SetMRMLScene(mrmlScene);
  vtkSlicerNIRTrackerLogic::TrackerSettings settings;
  settings.SceneFile = (folder / "bumped_scene.json").string();
  settings.ReplayRateHz = 30.0;
  NIR_CHECK(settings.Refine == "ask");  // the default, as serve's

  std::string error;
  settings.Refine = "sometimes";
  NIR_CHECK(!logic->StartTracking(settings, error));
  NIR_CHECK(error.find("'sometimes'") != std::string::npos && error.find("ask, auto or off") != std::string::npos);
  NIR_CHECK(!logic->IsTracking());

  settings.Refine = "ask";
  // The scene's rig has no file of its own: the refined one goes to the current folder.
  const fs::path previousFolder = fs::current_path();
  fs::current_path(folder);
  NIR_CHECK(logic->StartTracking(settings, error));
  std::string message;
  NIR_CHECK(!logic->ApplyRigRefinement(&message));
  NIR_CHECK(message == "no refinement is proposed");
  vtkMRMLLinearTransformNode* node = logic->GetToolTransformNode("ToolA");
  NIR_CHECK(node != nullptr);

  // Through the bump to a proposal. While BUMPED no tool node is valid (from the tick after the one
  // that first saw BUMPED: that tick may show a pose of the frame before).
  int bumpedTicks = 0;
  bool validWhileBumped = false;
  bool attributeBeforeProposal = false;
  const bool proposed = RunTimer(
    logic, 120.0, [&](int) { return !logic->GetRigRefinementProposal().empty(); },
    [&](int valid) {
      bumpedTicks = logic->IsRigBumped() ? bumpedTicks + 1 : 0;
      if (bumpedTicks > 1 && (valid > 0 || Attribute(node, "OpenIGTLink.TransformValid") != "0"))
      {
        validWhileBumped = true;
      }
      // Absent until there is a refinement to speak of.
      attributeBeforeProposal = attributeBeforeProposal ||
        (logic->GetRigRefinementProposal().empty() &&
         node->GetAttribute(vtkSlicerNIRTrackerLogic::RigRefinementAttributeName()) != nullptr);
      return !validWhileBumped;
    });
  std::cout << "rig: " << logic->GetRigHealth() << "\nrefinement: " << logic->GetRigRefinementStatus() << std::endl;
  NIR_CHECK(!validWhileBumped);
  NIR_CHECK(!attributeBeforeProposal);
  NIR_CHECK(proposed);
  NIR_CHECK(logic->IsRigBumped());
  const std::string proposal = logic->GetRigRefinementProposal();
  std::cout << "proposal: " << proposal << std::endl;
  NIR_CHECK(proposal.find("the right camera turned") != std::string::npos);
  NIR_CHECK(logic->UpdateTransformNodes() == 0);
  NIR_CHECK(Attribute(node, vtkSlicerNIRTrackerLogic::RigRefinementAttributeName()) == "PROPOSED");
  NIR_CHECK(Attribute(node, vtkSlicerNIRTrackerLogic::RigHealthAttributeName()) == "BUMPED");
  NIR_CHECK(RefinedFiles(folder).empty());  // nothing written before the user's word

  NIR_CHECK(logic->ApplyRigRefinement(&message));
  std::cout << message << std::endl;
  const std::vector<fs::path> written = RefinedFiles(folder);
  NIR_CHECK(written.size() == 1);
  NIR_CHECK(message.find(written[0].string()) != std::string::npos);  // says where, in full
  NIR_CHECK(message.find("current folder") != std::string::npos);
  NIR_CHECK(logic->GetRigRefinementProposal().empty());
  NIR_CHECK(logic->GetRigRefinementStatus() == message);
  NIR_CHECK(!logic->ApplyRigRefinement(&message));  // applied once
  logic->UpdateTransformNodes();
  NIR_CHECK(Attribute(node, vtkSlicerNIRTrackerLogic::RigRefinementAttributeName()) == "APPLIED");

  // The new rig is checked from scratch, then the tool is valid again.
  const bool validAgain = RunTimer(logic, 60.0, [](int valid) { return valid > 0; });
  std::cout << "rig after: " << logic->GetRigHealth() << std::endl;
  NIR_CHECK(validAgain);
  NIR_CHECK(Attribute(node, "OpenIGTLink.TransformValid") == "1");
  const std::string health = Attribute(node, vtkSlicerNIRTrackerLogic::RigHealthAttributeName());
  NIR_CHECK(health == "OK" || health == "DEGRADED");
  NIR_CHECK(Attribute(node, vtkSlicerNIRTrackerLogic::RigRefinementAttributeName()) == "APPLIED");

  logic->StopTracking();
  fs::current_path(previousFolder);
  fs::remove_all(folder);
  return EXIT_SUCCESS;
}
