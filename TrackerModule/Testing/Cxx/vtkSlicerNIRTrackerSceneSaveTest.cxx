/*==============================================================================

  NIRTracker: a tracked scene saved as an MRML file and read back. The simulator runs until the
  stylus is tracked; a pivot result is accepted; the scene is written with vtkMRMLScene::Commit
  and read into a new scene with Connect. Every node the module made must come back with the same
  name, parent, attributes (OpenIGTLinkIF's names and values: "OpenIGTLink.TransformValid:1",
  never the old "TransformValid:true") and matrix. MRML writes a linear transform's matrix into
  the scene file with the stream's default 6 significant digits
  (Libs/MRML/Core/vtkMRMLLinearTransformNode.cxx WriteXML), so matrices are compared to that.

==============================================================================*/

// NIRTracker includes
#include "vtkSlicerNIRTrackerLogic.h"
#include "nirMRMLTestSupport.h"

// MRML includes
#include <vtkMRMLLinearTransformNode.h>
#include <vtkMRMLScene.h>

// VTK includes
#include <vtkMatrix4x4.h>
#include <vtkNew.h>

// STD includes
#include <array>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <thread>

namespace
{
struct SavedNode
{
  std::string parent;
  std::map<std::string, std::string> attributes;
  std::array<double, 16> matrix;
};

std::map<std::string, SavedNode> Collect(vtkMRMLScene* scene)
{
  std::map<std::string, SavedNode> nodes;
  std::vector<vtkMRMLNode*> found;
  scene->GetNodesByClass("vtkMRMLLinearTransformNode", found);
  for (vtkMRMLNode* n : found)
  {
    vtkMRMLLinearTransformNode* node = vtkMRMLLinearTransformNode::SafeDownCast(n);
    SavedNode saved;
    saved.parent = node->GetParentTransformNode() ? node->GetParentTransformNode()->GetName() : "";
    for (const std::string& name : node->GetAttributeNames())
    {
      saved.attributes[name] = node->GetAttribute(name.c_str());
    }
    vtkNew<vtkMatrix4x4> m;
    node->GetMatrixTransformToParent(m);
    for (int i = 0; i < 16; ++i)
    {
      saved.matrix[i] = m->GetElement(i / 4, i % 4);
    }
    nodes[node->GetName()] = saved;
  }
  return nodes;
}
} // namespace

int vtkSlicerNIRTrackerSceneSaveTest(int vtkNotUsed(argc), char* vtkNotUsed(argv)[])
{
  namespace fs = std::filesystem;
  const fs::path folder = fs::current_path() / "nirtracker-scene-save-test";
  fs::remove_all(folder);
  fs::create_directories(folder);

  vtkNew<vtkMRMLScene> scene;
  vtkNew<vtkSlicerNIRTrackerLogic> logic;
  logic->SetMRMLScene(scene);

  // The built-in simulated scene: ToolA moving, ToolB nearly still; ToolC is configured but absent.
  vtkSlicerNIRTrackerLogic::TrackerSettings settings;
  settings.ToolFiles = {std::string(NIR_RESOURCES_DIR) + "/Tools"};
  std::string error;
  NIR_CHECK(logic->StartTracking(settings, error));
  bool tracked = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!tracked && std::chrono::steady_clock::now() < deadline)
  {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    logic->UpdateTransformNodes();
    tracked = nirtest::Attribute(logic->GetToolTransformNode("ToolA"), "OpenIGTLink.TransformValid") == "1";
  }
  NIR_CHECK(tracked);
  NIR_CHECK(logic->GetTrackingError().empty());
  logic->StopTracking();  // no further update: the nodes keep the states of the last one

  // A spin/pivot result for ToolB: rotated tip frame.
  const double c = std::cos(0.3), s = std::sin(0.3);
  const std::array<double, 16> toolFromTip = {c, -s, 0, 12.5, s, c, 0, -3.25, 0, 0, 1, 180.0, 0, 0, 0, 1};
  NIR_CHECK(logic->SetToolTipTransform("ToolB", toolFromTip, &error) != nullptr);

  const std::map<std::string, SavedNode> made = Collect(scene);
  // Three tools and three tips (every tool file has a tip); nothing else.
  NIR_CHECK(made.size() == 6);
  for (const char* name : {"ToolAToTracker", "ToolBToTracker", "ToolCToTracker", "ToolATipToToolA",
                           "ToolBTipToToolB", "ToolCTipToToolC"})
  {
    NIR_CHECK(made.count(name) == 1);
    // OpenIGTLinkIF's three, and on a tool's node the rig's health (NIRTracker.RigHealth).
    const bool toolNode = std::string(name).find("ToTracker") != std::string::npos;
    NIR_CHECK(made.at(name).attributes.size() == (toolNode ? 4u : 3u));
    NIR_CHECK(!toolNode || made.at(name).attributes.count(vtkSlicerNIRTrackerLogic::RigHealthAttributeName()) == 1);
  }
  NIR_CHECK(made.at("ToolAToTracker").attributes.at("OpenIGTLink.TransformValid") == "1");
  NIR_CHECK(made.at("ToolAToTracker").attributes.at("TransformStatus") == "OK");
  NIR_CHECK(made.at("ToolCToTracker").attributes.at("OpenIGTLink.TransformValid") == "0");
  NIR_CHECK(made.at("ToolBTipToToolB").parent == "ToolBToTracker");

  const fs::path file = folder / "tracked.mrml";
  scene->SetURL(file.string().c_str());
  NIR_CHECK(scene->Commit() != 0);
  std::ifstream in(file);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  NIR_CHECK(text.find("OpenIGTLink.TransformValid:1") != std::string::npos);
  NIR_CHECK(text.find("TransformStatus:OUT_OF_VIEW") != std::string::npos ||
            text.find("TransformStatus:MISSING") != std::string::npos);
  NIR_CHECK(text.find("TransformValid:true") == std::string::npos);

  vtkNew<vtkMRMLScene> loaded;
  loaded->SetURL(file.string().c_str());
  NIR_CHECK(loaded->Connect() != 0);
  const std::map<std::string, SavedNode> read = Collect(loaded);
  NIR_CHECK(read.size() == made.size());
  for (const auto& entry : made)
  {
    NIR_CHECK(read.count(entry.first) == 1);
    const SavedNode& a = entry.second;
    const SavedNode& b = read.at(entry.first);
    NIR_CHECK(a.parent == b.parent);
    NIR_CHECK(a.attributes == b.attributes);
    for (int i = 0; i < 16; ++i)
    {
      // 6 significant digits: half a unit of the 6th digit.
      const double tolerance = 5e-6 * std::max(1.0, std::abs(a.matrix[i]));
      if (!nirtest::Near(a.matrix[i], b.matrix[i], tolerance))
      {
        std::cerr << entry.first << " element " << i << ": " << a.matrix[i] << " read back as " << b.matrix[i] << "\n";
      }
      NIR_CHECK(nirtest::Near(a.matrix[i], b.matrix[i], tolerance));
    }
  }
  // The tracked pose is not the identity (the comparison above compared something).
  NIR_CHECK(std::abs(read.at("ToolAToTracker").matrix[11]) > 100.0);

  fs::remove_all(folder);
  return EXIT_SUCCESS;
}
