/*==============================================================================

  NIRTracker: the module's "New tool" step on the simulator. The scene holds ToolA (tracked) and an
  unknown four-marker tool; while the tracker runs, the markers ToolA does not explain are collected
  until the learner is done, then the new tool's file is written, named after the file, and checked
  against the tracked tools. Truth: the scene's own definition of the unknown tool (its inter-marker
  distances). Refused with a reason: learning before tracking, a file name that is no tool name.

==============================================================================*/

// NIRTracker includes
#include "vtkSlicerNIRTrackerLogic.h"
#include "nirMRMLTestSupport.h"
#include "Geometry/tool_definition.h"

// MRML includes
#include <vtkMRMLScene.h>

// VTK includes
#include <vtkNew.h>

#include <nlohmann/json.hpp>

// STD includes
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

namespace
{
std::vector<double> SortedDistances(const std::vector<Eigen::Vector3d>& markers)
{
  std::vector<double> d;
  for (std::size_t i = 0; i < markers.size(); ++i)
  {
    for (std::size_t j = i + 1; j < markers.size(); ++j)
    {
      d.push_back((markers[i] - markers[j]).norm());
    }
  }
  std::sort(d.begin(), d.end());
  return d;
}
} // namespace

int vtkSlicerNIRTrackerLearnToolTest(int vtkNotUsed(argc), char* vtkNotUsed(argv)[])
{
  namespace fs = std::filesystem;
  const fs::path folder = fs::current_path() / "nirtracker-learn-tool-test";
  fs::remove_all(folder);
  fs::create_directories(folder / "tools");
  fs::copy_file(fs::path(NIR_RESOURCES_DIR) / "Tools" / "ToolA.json", folder / "tools" / "ToolA.json");
  const std::vector<Eigen::Vector3d> truth = { { 0, 0, 0 }, { 62, 0, 0 }, { 14, 47, 0 }, { -38, 71, 6 } };
  nlohmann::json unknown = { { "name", "Shown" }, { "facing", { 0, 0, 1 } } };
  for (const Eigen::Vector3d& m : truth)
  {
    unknown["markers"].push_back({ m.x(), m.y(), m.z() });
  }
  const nlohmann::json scene = {
    { "rig", "paper" }, { "frames", 0 }, { "frame_rate_hz", 60 }, { "seed", 3 },
    { "tools",
      { { { "definition", "ToolA" },
          { "motion", { { "type", "smooth_random" }, { "centre", { 60, 0, 1500 } }, { "extent", { 60, 60, 60 } } } } },
        { { "definition", unknown },
          { "motion",
            { { "type", "random_facing" }, { "centre", { 300, 0, 1400 } }, { "extent", { 150, 150, 250 } },
              { "max_angle_deg", 40 } } } } } }
  };
  std::ofstream(folder / "scene.json") << scene.dump(2);

  vtkNew<vtkMRMLScene> mrmlScene;
  vtkNew<vtkSlicerNIRTrackerLogic> logic;
  logic->SetMRMLScene(mrmlScene);
  std::string error;
  NIR_CHECK(!logic->StartLearningTool(error));
  NIR_CHECK(error.find("start tracking first") != std::string::npos);

  vtkSlicerNIRTrackerLogic::TrackerSettings settings;
  settings.SceneFile = (folder / "scene.json").string();
  settings.ToolFiles = { (folder / "tools").string() };
  NIR_CHECK(logic->StartTracking(settings, error));
  NIR_CHECK(logic->GetToolNames() == std::vector<std::string>{ "ToolA" });
  NIR_CHECK(logic->StartLearningTool(error));

  vtkSlicerNIRTrackerLogic::ToolLearningStatus status;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(90);
  while (std::chrono::steady_clock::now() < deadline)
  {
    status = logic->GetToolLearningStatus();
    if (status.Done)
    {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::cout << "learning: " << status.Frames << " frames, " << status.Views << " views of " << status.MarkerCount
            << " markers, rotation " << status.RotationDeg << " deg, uncertainty " << status.UncertaintyMm << " mm"
            << std::endl;
  NIR_CHECK(status.Active && status.Done);
  NIR_CHECK(status.MarkerCount == 4);

  std::string message;
  NIR_CHECK(!logic->SaveLearnedTool((folder / "New-Tool.json").string(), message));
  NIR_CHECK(message.find("is not a tool name") != std::string::npos);
  NIR_CHECK(logic->GetToolLearningStatus().Active);  // a refused name does not stop collecting

  const fs::path path = folder / "Learned.json";
  NIR_CHECK(logic->SaveLearnedTool(path.string(), message));
  std::cout << message << std::endl;
  NIR_CHECK(message.find("identifiable among the tracked tools") != std::string::npos);
  NIR_CHECK(!logic->GetToolLearningStatus().Active);
  const nir::ToolDefinition learned = nir::LoadToolDefinition(path.string());
  NIR_CHECK(learned.name == "Learned");
  const std::vector<double> got = SortedDistances(learned.markers), want = SortedDistances(truth);
  NIR_CHECK(got.size() == want.size());
  for (std::size_t i = 0; i < got.size(); ++i)
  {
    NIR_CHECK(nirtest::Near(got[i], want[i], 0.1));
  }
  logic->StopTracking();
  fs::remove_all(folder);
  return EXIT_SUCCESS;
}
