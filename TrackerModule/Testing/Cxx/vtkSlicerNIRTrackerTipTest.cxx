/*==============================================================================

  NIRTracker: <Tool>TipTo<Tool> nodes. They come from every tool definition with a tip (at start)
  and from accepted pivot results (a tip offset, or a full tool_from_tip such as a tip frame along
  the shaft); they sit under the tool's node and are always valid (status OK, as PlusServer sends
  its tip transforms), whatever the tool's own state. A non-rigid or non-finite result is refused.
  An accepted tip can be saved into the tool's file, every other key kept. Without OpenIGTLinkIF in
  the scene, serving OpenIGTLink is refused with a reason instead of linking a second OpenIGTLink.

==============================================================================*/

// NIRTracker includes
#include "vtkSlicerNIRTrackerLogic.h"
#include "nirMRMLTestSupport.h"
#include "Geometry/tool_definition.h"

// MRML includes
#include <vtkMRMLLinearTransformNode.h>
#include <vtkMRMLScene.h>

// VTK includes
#include <vtkMatrix4x4.h>
#include <vtkNew.h>

#include <nlohmann/json.hpp>

// STD includes
#include <array>
#include <filesystem>
#include <fstream>
#include <limits>

using nirtest::Attribute;
using nirtest::Near;

namespace
{
int CheckValidTip(vtkSlicerNIRTrackerLogic* logic, const std::string& tool)
{
  vtkMRMLLinearTransformNode* tip = logic->GetToolTipTransformNode(tool);
  NIR_CHECK(tip != nullptr);
  NIR_CHECK(std::string(tip->GetName()) == tool + "TipTo" + tool);
  NIR_CHECK(tip->GetParentTransformNode() == logic->GetToolTransformNode(tool));
  NIR_CHECK(tip->GetParentTransformNode() != nullptr);
  NIR_CHECK(Attribute(tip, "OpenIGTLink.TransformValid") == "1");
  NIR_CHECK(Attribute(tip, "TransformStatus") == "OK");
  NIR_CHECK(Attribute(tip, "OpenIGTLink.TransformStatus") == "OK");
  return EXIT_SUCCESS;
}
} // namespace

int vtkSlicerNIRTrackerTipTest(int vtkNotUsed(argc), char* vtkNotUsed(argv)[])
{
  namespace fs = std::filesystem;
  const fs::path folder = fs::current_path() / "nirtracker-tip-test";
  fs::remove_all(folder);
  fs::create_directories(folder / "tools");
  for (const char* name : {"ToolA.json", "ToolB.json", "ToolC.json"})
  {
    fs::copy_file(fs::path(NIR_RESOURCES_DIR) / "Tools" / name, folder / "tools" / name);
  }

  vtkNew<vtkMRMLScene> scene;
  vtkNew<vtkSlicerNIRTrackerLogic> logic;
  logic->SetMRMLScene(scene);

  // The simulator (no sequence, no cameras) with the copied tool files.
  vtkSlicerNIRTrackerLogic::TrackerSettings settings;
  settings.ToolFiles = {(folder / "tools").string()};
  std::string error;
  NIR_CHECK(logic->StartTracking(settings, error));
  NIR_CHECK(error.empty());
  NIR_CHECK(logic->GetToolNames().size() == 3);
  for (const std::string& tool : logic->GetToolNames())
  {
    const nir::ToolDefinition definition = nir::LoadToolDefinition((folder / "tools" / (tool + ".json")).string());
    NIR_CHECK(definition.tip.has_value());
    NIR_CHECK(CheckValidTip(logic, tool) == EXIT_SUCCESS);
    vtkNew<vtkMatrix4x4> toolFromTip;
    logic->GetToolTipTransformNode(tool)->GetMatrixTransformToParent(toolFromTip);
    for (int i = 0; i < 3; ++i)
    {
      NIR_CHECK(toolFromTip->GetElement(i, 3) == (*definition.tip)(i));
      NIR_CHECK(toolFromTip->GetElement(i, i) == 1.0);
    }
    // The tool node exists before any frame, and says MISSING until one comes.
    vtkMRMLLinearTransformNode* toolNode = logic->GetToolTransformNode(tool);
    NIR_CHECK(toolNode != nullptr);
    NIR_CHECK(!Attribute(toolNode, "OpenIGTLink.TransformValid").empty());
  }
  logic->StopTracking();
  // Stopped: every tool MISSING, every tip still valid.
  NIR_CHECK(logic->UpdateTransformNodes() == 0);
  for (const std::string& tool : logic->GetToolNames())
  {
    NIR_CHECK(Attribute(logic->GetToolTransformNode(tool), "TransformStatus") == "MISSING");
    NIR_CHECK(CheckValidTip(logic, tool) == EXIT_SUCCESS);
  }

  // An accepted pivot/spin result as a full tool_from_tip: 90 degrees about x, tip at (1, 2, 150).
  const std::array<double, 16> spun = {1, 0, 0, 1, 0, 0, -1, 2, 0, 1, 0, 150, 0, 0, 0, 1};
  vtkMRMLLinearTransformNode* tip = logic->SetToolTipTransform("ToolA", spun, &error);
  NIR_CHECK(tip != nullptr);
  NIR_CHECK(tip == logic->GetToolTipTransformNode("ToolA"));
  NIR_CHECK(CheckValidTip(logic, "ToolA") == EXIT_SUCCESS);
  vtkNew<vtkMatrix4x4> m;
  tip->GetMatrixTransformToParent(m);
  for (int i = 0; i < 16; ++i)
  {
    NIR_CHECK(m->GetElement(i / 4, i % 4) == spun[i]);
  }
  NIR_CHECK(scene->GetNumberOfNodesByClass("vtkMRMLLinearTransformNode") == 6);

  // Refused: scaled, sheared, mirrored, NaN, a bad name. The node keeps the accepted result.
  std::array<double, 16> scaled = spun;
  scaled[0] = 2.0;
  std::array<double, 16> mirrored = spun;
  mirrored[0] = -1.0;
  std::array<double, 16> notFinite = spun;
  notFinite[3] = std::numeric_limits<double>::quiet_NaN();
  std::array<double, 16> projective = spun;
  projective[12] = 0.1;
  for (const auto& bad : {scaled, mirrored, notFinite, projective})
  {
    error.clear();
    NIR_CHECK(logic->SetToolTipTransform("ToolA", bad, &error) == nullptr);
    NIR_CHECK(error.find("not a finite rigid transform") != std::string::npos);
  }
  error.clear();
  NIR_CHECK(logic->SetToolTipTransform("Tool A", spun, &error) == nullptr);
  NIR_CHECK(error.find("not a valid tool name") != std::string::npos);
  tip->GetMatrixTransformToParent(m);
  NIR_CHECK(m->GetElement(1, 2) == -1.0 && m->GetElement(2, 3) == 150.0);

  // Saved into the tool file: tip = the translation; markers, facing, diameter unchanged.
  const fs::path fileA = folder / "tools" / "ToolA.json";
  const nir::ToolDefinition before = nir::LoadToolDefinition(fileA.string());
  NIR_CHECK(logic->SaveToolTipToFile("ToolA", error));
  const nir::ToolDefinition after = nir::LoadToolDefinition(fileA.string());
  NIR_CHECK(after.tip.has_value());
  NIR_CHECK((*after.tip - Eigen::Vector3d(1, 2, 150)).norm() == 0.0);
  NIR_CHECK(after.markers.size() == before.markers.size());
  for (std::size_t i = 0; i < before.markers.size(); ++i)
  {
    NIR_CHECK(after.markers[i] == before.markers[i]);
  }
  NIR_CHECK(after.facing.has_value() && before.facing.has_value() && *after.facing == *before.facing);
  NIR_CHECK(after.marker_diameter_mm == before.marker_diameter_mm);
  NIR_CHECK(!fs::exists(folder / "tools" / "ToolA.json.tmp"));
  // The other files are untouched.
  NIR_CHECK(nir::LoadToolDefinition((folder / "tools" / "ToolB.json").string()).tip ==
            nir::LoadToolDefinition((fs::path(NIR_RESOURCES_DIR) / "Tools" / "ToolB.json").string()).tip);
  error.clear();
  NIR_CHECK(!logic->SaveToolTipToFile("NoSuchTool", error));
  NIR_CHECK(error.find("not a configured tool") != std::string::npos);

  // The pivot widget's (x, y, z) result: a pure translation.
  tip = logic->SetToolTip("ToolB", 0.5, -1.5, 99.0);
  NIR_CHECK(tip != nullptr);
  NIR_CHECK(CheckValidTip(logic, "ToolB") == EXIT_SUCCESS);
  tip->GetMatrixTransformToParent(m);
  NIR_CHECK(m->GetElement(0, 3) == 0.5 && m->GetElement(1, 3) == -1.5 && m->GetElement(2, 3) == 99.0);
  NIR_CHECK(m->GetElement(0, 1) == 0.0 && m->GetElement(1, 1) == 1.0);

  // No OpenIGTLinkIF in this scene: a server is refused, with the reason, and nothing is added.
  const int nodesBefore = scene->GetNumberOfNodes();
  error.clear();
  NIR_CHECK(logic->AddOpenIGTLinkServer(18944, error) == nullptr);
  NIR_CHECK(error.find("OpenIGTLinkIF") != std::string::npos);
  NIR_CHECK(scene->GetNumberOfNodes() == nodesBefore);
  settings.OpenIGTLinkPort = 0;
  error.clear();
  NIR_CHECK(!logic->StartTracking(settings, error));
  NIR_CHECK(error.find("OpenIGTLinkIF") != std::string::npos);
  NIR_CHECK(!logic->IsTracking());
  NIR_CHECK(logic->GetOpenIGTLinkPort() == -1);

  fs::remove_all(folder);
  return EXIT_SUCCESS;
}
