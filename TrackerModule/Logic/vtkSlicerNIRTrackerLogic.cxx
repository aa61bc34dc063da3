/*==============================================================================

  NIRTracker: near-infrared stereo optical tracker, Slicer loadable module logic.

==============================================================================*/

// NIRTracker Logic includes
#include "vtkSlicerNIRTrackerLogic.h"

// MRML includes
#include <vtkMRMLLinearTransformNode.h>
#include <vtkMRMLScene.h>

// VTK includes
#include <vtkIntArray.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>

// NIRTracker libraries (MRML-free, tested without Slicer)
#include "Geometry/tool_definition.h"
#include "Session/run_publishers.h"
#include "Session/run_setup.h"
#include "Streaming/openigtlink_server.h"
#include "Tracking/frame_processor.h"
#include "Tracking/latest_pose_buffer.h"
#include "Tracking/pipeline.h"

// STD includes
#include <exception>

//----------------------------------------------------------------------------
struct vtkSlicerNIRTrackerLogic::Internal
{
  std::vector<nir::ToolDefinition> Tools;
  std::string ReferenceTool;
  // Outlives the pipeline (declared first, destroyed last): the pipeline thread writes into it.
  // Never replaced, only Reset(): widgets hold a pointer to it.
  std::unique_ptr<nir::LatestPoseBuffer> Poses = std::make_unique<nir::LatestPoseBuffer>();
  std::unique_ptr<nir::OpenIGTLinkServer> Server;
  std::unique_ptr<nir::Pipeline> Pipeline;
  std::shared_ptr<const nir::CaptureHealth> CaptureHealth;
};

//----------------------------------------------------------------------------
vtkStandardNewMacro(vtkSlicerNIRTrackerLogic);

//----------------------------------------------------------------------------
vtkSlicerNIRTrackerLogic::vtkSlicerNIRTrackerLogic()
  : Internals(new Internal)
{
}

//----------------------------------------------------------------------------
vtkSlicerNIRTrackerLogic::~vtkSlicerNIRTrackerLogic()
{
  this->StopTracking();
}

//----------------------------------------------------------------------------
void vtkSlicerNIRTrackerLogic::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Tracking: " << (this->IsTracking() ? "yes" : "no") << "\n";
  os << indent << "Tools:";
  for (const auto& tool : this->Internals->Tools)
  {
    os << " " << tool.name;
  }
  os << "\n";
}

//----------------------------------------------------------------------------
bool vtkSlicerNIRTrackerLogic::StartTracking(const TrackerSettings& settings, std::string& error)
{
  this->StopTracking();
  Internal& d = *this->Internals;
  try
  {
    // The same run setup as `nirtrack serve` (Logic/Session/run_setup.h): one set of defaults and
    // refusals for the module and the command line.
    nir::RunRequest request;
    request.input = settings.InputSequence;
    if (!settings.LeftCamera.empty() || !settings.RightCamera.empty())
    {
      request.cameras = {settings.LeftCamera, settings.RightCamera};
    }
    request.scene = settings.SceneFile;
    request.rig = settings.RigFile;
    request.tools = settings.ToolFiles;
    request.rate_hz = settings.ReplayRateHz;
    request.loop = settings.Loop;
    request.capture = settings.Capture;
    request.processor.pose.reference_tool =
      settings.ReferenceTool.empty() ? std::optional<std::string>() : std::optional<std::string>(settings.ReferenceTool);
    nir::RunSetup setup = nir::OpenRun(request);
    const std::vector<nir::ToolDefinition> tools = setup.tools;
    const std::vector<std::string> names = setup.tool_names();
    auto processor = setup.MakeProcessor();
    d.CaptureHealth = setup.capture_health;

    d.Tools = tools;
    d.ReferenceTool = settings.ReferenceTool;
    d.Poses->Reset(names);  // the widgets keep their pointer to the buffer
    if (settings.OpenIGTLinkPort >= 0)
    {
      nir::ServerOptions serverOptions;
      serverOptions.port = settings.OpenIGTLinkPort;
      std::optional<std::string> reference;
      if (!settings.ReferenceTool.empty())
      {
        reference = settings.ReferenceTool;
      }
      d.Server = std::make_unique<nir::OpenIGTLinkServer>(tools, reference, serverOptions);
      d.Server->Start();
    }
    d.Pipeline = std::make_unique<nir::Pipeline>(std::move(setup.source),
                                                 nir::MakeFrameFunction(processor), names);
    // Pipeline thread: the publishers must not block and must not touch MRML.
    nir::RunPublishers publishers;
    publishers.poses = d.Poses.get();
    publishers.server = d.Server.get();
    nir::ConnectPublishers(*d.Pipeline, publishers);
    d.Pipeline->Start();
  }
  catch (const std::exception& e)
  {
    error = e.what();
    this->StopTracking();
    return false;
  }
  return true;
}

//----------------------------------------------------------------------------
void vtkSlicerNIRTrackerLogic::StopTracking()
{
  Internal& d = *this->Internals;
  if (d.Pipeline)
  {
    d.Pipeline->Stop();
    d.Pipeline.reset();
  }
  if (d.Server)
  {
    d.Server->Stop();
    d.Server.reset();
  }
  // Every node goes invalid on the next update: no frame arrives any more.
  d.Poses->SetError("tracking stopped");
}

//----------------------------------------------------------------------------
bool vtkSlicerNIRTrackerLogic::IsTracking() const
{
  const Internal& d = *this->Internals;
  return d.Pipeline && !d.Pipeline->finished();
}

//----------------------------------------------------------------------------
std::string vtkSlicerNIRTrackerLogic::GetCameraStatus() const
{
  const Internal& d = *this->Internals;
  return d.CaptureHealth ? d.CaptureHealth->Snapshot().StatusText() : std::string();
}

//----------------------------------------------------------------------------
std::string vtkSlicerNIRTrackerLogic::GetTrackingError() const
{
  const Internal& d = *this->Internals;
  if (d.Pipeline)
  {
    if (auto error = d.Pipeline->error())
    {
      return *error;
    }
  }
  return std::string();
}

//----------------------------------------------------------------------------
int vtkSlicerNIRTrackerLogic::GetOpenIGTLinkPort() const
{
  return this->Internals->Server ? this->Internals->Server->port() : -1;
}

//----------------------------------------------------------------------------
std::vector<std::string> vtkSlicerNIRTrackerLogic::GetToolNames() const
{
  std::vector<std::string> names;
  for (const auto& tool : this->Internals->Tools)
  {
    names.push_back(tool.name);
  }
  return names;
}

//----------------------------------------------------------------------------
std::string vtkSlicerNIRTrackerLogic::GetToolTransformName(const std::string& tool) const
{
  const std::string& reference = this->Internals->ReferenceTool;
  return tool + "To" + (reference.empty() ? std::string("Tracker") : reference);
}

//----------------------------------------------------------------------------
nir::LatestPoseBuffer* vtkSlicerNIRTrackerLogic::GetPoseBuffer()
{
  return this->Internals->Poses.get();
}

//----------------------------------------------------------------------------
int vtkSlicerNIRTrackerLogic::UpdateTransformNodes()
{
  Internal& d = *this->Internals;
  // A pipeline that ended (camera lost) must show every tool invalid, with the reason.
  const std::string failure = this->GetTrackingError();
  if (!failure.empty())
  {
    d.Poses->SetError(failure);
  }
  return this->ApplySnapshot(d.Poses->Latest());
}

//----------------------------------------------------------------------------
int vtkSlicerNIRTrackerLogic::ApplySnapshot(const nir::PoseSnapshot& snapshot)
{
  if (!this->GetMRMLScene())
  {
    return 0;
  }
  int valid = 0;
  for (const nir::ToolPoseStatus& tool : snapshot.tools)
  {
    vtkMRMLLinearTransformNode* node = this->GetOrAddTransformNode(this->GetToolTransformName(tool.pose.name));
    if (!node)
    {
      continue;
    }
    if (tool.valid)
    {
      vtkNew<vtkMatrix4x4> matrix;
      const Eigen::Matrix4d& m = tool.pose.tracker_from_tool.matrix();
      for (int r = 0; r < 4; ++r)
      {
        for (int c = 0; c < 4; ++c)
        {
          matrix->SetElement(r, c, m(r, c));
        }
      }
      node->SetMatrixTransformToParent(matrix);
      ++valid;
    }
    const char* validText = tool.valid ? "true" : "false";
    const char* current = node->GetAttribute("TransformValid");
    if (!current || std::string(current) != validText)
    {
      node->SetAttribute("TransformValid", validText);
      // Attribute changes alone do not fire Modified on every Slicer version.
      node->Modified();
    }
  }
  return valid;
}

//----------------------------------------------------------------------------
vtkMRMLLinearTransformNode* vtkSlicerNIRTrackerLogic::SetToolTip(const std::string& tool, double x, double y, double z)
{
  vtkMRMLLinearTransformNode* toolNode = this->GetOrAddTransformNode(this->GetToolTransformName(tool));
  vtkMRMLLinearTransformNode* tipNode = this->GetOrAddTransformNode(tool + "TipTo" + tool);
  if (!toolNode || !tipNode)
  {
    return nullptr;
  }
  vtkNew<vtkMatrix4x4> tipToTool;
  tipToTool->SetElement(0, 3, x);
  tipToTool->SetElement(1, 3, y);
  tipToTool->SetElement(2, 3, z);
  tipNode->SetMatrixTransformToParent(tipToTool);
  tipNode->SetAndObserveTransformNodeID(toolNode->GetID());
  return tipNode;
}

//----------------------------------------------------------------------------
vtkMRMLLinearTransformNode* vtkSlicerNIRTrackerLogic::GetToolTransformNode(const std::string& tool)
{
  if (!this->GetMRMLScene())
  {
    return nullptr;
  }
  return vtkMRMLLinearTransformNode::SafeDownCast(
    this->GetMRMLScene()->GetFirstNodeByName(this->GetToolTransformName(tool).c_str()));
}

//----------------------------------------------------------------------------
vtkMRMLLinearTransformNode* vtkSlicerNIRTrackerLogic::GetOrAddTransformNode(const std::string& name)
{
  vtkMRMLScene* scene = this->GetMRMLScene();
  if (!scene)
  {
    return nullptr;
  }
  vtkMRMLLinearTransformNode* node =
    vtkMRMLLinearTransformNode::SafeDownCast(scene->GetFirstNodeByName(name.c_str()));
  if (!node)
  {
    node = vtkMRMLLinearTransformNode::SafeDownCast(
      scene->AddNewNodeByClass("vtkMRMLLinearTransformNode", name));
    if (node)
    {
      node->SetAttribute("TransformValid", "false");
    }
  }
  return node;
}

//---------------------------------------------------------------------------
void vtkSlicerNIRTrackerLogic::SetMRMLSceneInternal(vtkMRMLScene* newScene)
{
  vtkNew<vtkIntArray> events;
  events->InsertNextValue(vtkMRMLScene::NodeAddedEvent);
  events->InsertNextValue(vtkMRMLScene::NodeRemovedEvent);
  events->InsertNextValue(vtkMRMLScene::EndBatchProcessEvent);
  this->SetAndObserveMRMLSceneEventsInternal(newScene, events.GetPointer());
}

//-----------------------------------------------------------------------------
void vtkSlicerNIRTrackerLogic::RegisterNodes()
{
  // Only core MRML node classes are used.
}

//---------------------------------------------------------------------------
void vtkSlicerNIRTrackerLogic::UpdateFromMRMLScene()
{
}

//---------------------------------------------------------------------------
void vtkSlicerNIRTrackerLogic::OnMRMLSceneNodeAdded(vtkMRMLNode* vtkNotUsed(node))
{
}

//---------------------------------------------------------------------------
void vtkSlicerNIRTrackerLogic::OnMRMLSceneNodeRemoved(vtkMRMLNode* vtkNotUsed(node))
{
}
