/*==============================================================================

  NIRTracker: near-infrared stereo optical tracker, Slicer loadable module logic.

==============================================================================*/

// NIRTracker Logic includes
#include "vtkSlicerNIRTrackerLogic.h"

// MRML includes
#include <vtkMRMLLinearTransformNode.h>
#include <vtkMRMLScene.h>

// VTK includes
#include <vtkCollection.h>
#include <vtkIntArray.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkSmartPointer.h>

// NIRTracker libraries (MRML-free, tested without Slicer)
#include "Calibration/tool_learning_session.h"
#include "Geometry/tool_definition.h"
#include "Geometry/tool_pose.h"
#include "Session/run_publishers.h"
#include "Session/run_setup.h"
#include "Tracking/frame_processor.h"
#include "Tracking/latest_pose_buffer.h"
#include "Tracking/metrics.h"
#include "Tracking/pipeline.h"
#include "Tracking/rig_health.h"
#include "Tracking/rig_refinement_control.h"
#include "Tracking/tool_status.h"

#include <nlohmann/json.hpp>

// STD includes
#include <cmath>
#include <cstdio>
#include <algorithm>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

namespace
{
// PLUS ToolStatus strings, as nir::TrackerMessages sends them (Streaming/tracker_messages.h).
const char* const kStatusOk = nir::kToolStatusOk;
const char* const kStatusMissing = nir::kToolStatusMissing;

/// The attributes OpenIGTLinkIF gives a TRANSFORM whose metadata are TransformStatus=<status> and
/// TransformValid=<"1"|"0"> (vtkMRMLIGTLConnectorNode.cxx: keys containing "Status" verbatim, every
/// key as "OpenIGTLink.<key>"). SetAttribute fires Modified only on a change.
void SetTransformStatus(vtkMRMLNode* node, const char* status)
{
  const bool valid = std::string(status) == kStatusOk;
  node->SetAttribute(vtkSlicerNIRTrackerLogic::TransformStatusAttributeName(), status);
  node->SetAttribute(vtkSlicerNIRTrackerLogic::IGTLTransformStatusAttributeName(), status);
  node->SetAttribute(vtkSlicerNIRTrackerLogic::TransformValidAttributeName(), valid ? "1" : "0");
}

/// Where an applied refinement went, as a full path: without a rig file it is the current folder,
/// which the user did not choose.
std::string AppliedRefinementText(const std::string& path, const std::string& summary, bool fromRigFile)
{
  std::error_code ec;
  const std::filesystem::path full = std::filesystem::absolute(path, ec);
  return "refined rig applied and written to " + (ec ? path : full.string()) +
         (fromRigFile ? " (the old rig file is kept)"
                      : " (the current folder: the rig came with the source, not from a rig file)") +
         "; " + summary + "; checking it against the tools";
}

bool IsRigid(const std::array<double, 16>& m)
{
  for (double v : m)
  {
    if (!std::isfinite(v))
    {
      return false;
    }
  }
  if (m[12] != 0.0 || m[13] != 0.0 || m[14] != 0.0 || m[15] != 1.0)
  {
    return false;
  }
  // R^T R = I and det R = +1, to 1e-6 (a rotation written with doubles).
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
    {
      double dot = 0.0;
      for (int k = 0; k < 3; ++k)
      {
        dot += m[4 * k + i] * m[4 * k + j];
      }
      if (std::abs(dot - (i == j ? 1.0 : 0.0)) > 1e-6)
      {
        return false;
      }
    }
  }
  const double det = m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) +
                     m[2] * (m[4] * m[9] - m[5] * m[8]);
  return det > 0.0;
}
} // namespace

//----------------------------------------------------------------------------
struct vtkSlicerNIRTrackerLogic::Internal
{
  std::vector<nir::ToolDefinition> Tools;
  std::string ReferenceTool;
  int ServerPort = -1;
  // Outlives the pipeline (declared first, destroyed last): the pipeline thread writes into it.
  // Never replaced, only Reset(): widgets hold a pointer to it.
  std::unique_ptr<nir::LatestPoseBuffer> Poses = std::make_unique<nir::LatestPoseBuffer>();
  std::unique_ptr<nir::Pipeline> Pipeline;
  // Per tool node: the buffer's sequence of the pose last written, so that an unchanged pose is not
  // written again (Watchdog must see a frozen source as stale).
  std::map<std::string, std::uint64_t> AppliedSequence;

  bool IsStreamed(const std::string& tool) const { return ReferenceTool.empty() || tool != ReferenceTool; }
  const nir::ToolDefinition* FindTool(const std::string& name) const
  {
    for (const auto& tool : Tools)
    {
      if (tool.name == name)
      {
        return &tool;
      }
    }
    return nullptr;
  }
  std::shared_ptr<const nir::CaptureHealth> CaptureHealth;
  std::shared_ptr<nir::RigHealthMonitor> RigHealth;
  // The "New tool" step: fed the unexplained markers of every frame by the pipeline thread.
  std::shared_ptr<nir::ToolLearningSession> Learning;
  // While a tool is learned, every frame is detected whole: tracking mode's windows hold only the
  // tracked tools, not the new one.
  std::shared_ptr<nir::FrameProcessor> Processor;
  // Refines a bumped rig from the tracked tools (the Refine setting); polled by UpdateTransformNodes.
  std::unique_ptr<nir::RigRefinementControl> Refinement;
  std::string RefinementStatus;  // the latest news, one line
  std::string RigFile;           // the rig file tracking was started with; empty: the source's own rig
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
  d.Refinement.reset();  // the last run's proposal is for its rig
  d.RefinementStatus.clear();
  d.RigFile = settings.RigFile;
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
    const nir::RigRefinementMode refine = nir::ParseRigRefinementMode(settings.Refine);  // before any camera opens
    nir::RunSetup setup = nir::OpenRun(request);
    const std::vector<std::string> names = setup.tool_names();
    auto processor = setup.MakeProcessor();
    d.CaptureHealth = setup.capture_health;
    d.RigHealth = std::make_shared<nir::RigHealthMonitor>(setup.rig, setup.tools);
    processor->SetRigHealthMonitor(d.RigHealth);
    d.Processor = processor;
    // Observes the processor's frames: made before the pipeline starts. A rig from a file is refined
    // into a new file beside it; a scene's or sequence's own rig as serve does (the current folder).
    d.Refinement = std::make_unique<nir::RigRefinementControl>(refine, settings.RigFile, setup.rig, setup.tools,
                                                               processor, d.RigHealth);

    d.Tools = setup.tools;
    d.ReferenceTool = settings.ReferenceTool;
    d.AppliedSequence.clear();
    d.Poses->Reset(names);  // the widgets keep their pointer to the buffer

    // The nodes exist before the first frame: a user (or SlicerIGT) can select them at once. A node
    // kept from an earlier run says MISSING too: this run has no frame yet.
    if (this->GetMRMLScene())
    {
      for (const auto& tool : d.Tools)
      {
        if (d.IsStreamed(tool.name))
        {
          if (vtkMRMLLinearTransformNode* node = this->GetOrAddTransformNode(this->GetToolTransformName(tool.name)))
          {
            SetTransformStatus(node, kStatusMissing);
          }
        }
      }
      // Tips from the tool files (a pivot result accepted earlier but not saved into its file is
      // replaced by the file's tip).
      for (const auto& tool : d.Tools)
      {
        if (tool.tip)
        {
          this->SetToolTip(tool.name, tool.tip->x(), tool.tip->y(), tool.tip->z());
        }
      }
    }
    d.ServerPort = -1;
    if (settings.OpenIGTLinkPort >= 0)
    {
      if (!this->AddOpenIGTLinkServer(settings.OpenIGTLinkPort, error))
      {
        this->StopTracking();
        return false;
      }
    }

    d.Pipeline = std::make_unique<nir::Pipeline>(std::move(setup.source),
                                                 nir::MakeFrameFunction(processor), names);
    // Pipeline thread: the publishers must not block and must not touch MRML. No OpenIGTLink
    // server of the module's own: inside Slicer, OpenIGTLinkIF's connector serves the nodes.
    nir::RunPublishers publishers;
    publishers.poses = d.Poses.get();
    nir::ConnectLocalPublishers(*d.Pipeline, publishers);
    d.Learning = std::make_shared<nir::ToolLearningSession>(
      std::vector<Eigen::Vector3d>{Eigen::Vector3d::Zero(), setup.rig.left_from_right().translation()});
    d.Pipeline->AddPublisher([learning = d.Learning](const nir::PublishedFrame& published) {
      learning->Offer(published.tracked.stray_markers);
    });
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
  // Every node goes invalid (MISSING) on the next update: no frame arrives any more.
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
std::string vtkSlicerNIRTrackerLogic::GetRigHealth() const
{
  const Internal& d = *this->Internals;
  return d.RigHealth ? d.RigHealth->Snapshot().StatusText() : std::string();
}

//----------------------------------------------------------------------------
bool vtkSlicerNIRTrackerLogic::IsRigBumped() const
{
  const Internal& d = *this->Internals;
  if (!d.RigHealth)
  {
    return false;
  }
  const nir::RigHealthSnapshot health = d.RigHealth->Snapshot();
  return health.state == nir::RigHealthState::kBumped && !health.accepted;
}

//----------------------------------------------------------------------------
bool vtkSlicerNIRTrackerLogic::AcceptRig(std::string* why)
{
  const std::optional<std::string> refused = this->Internals->RigHealth
                                               ? this->Internals->RigHealth->AcceptIfBumped()
                                               : std::optional<std::string>("not tracking");
  if (refused && why)
  {
    *why = *refused;
  }
  return !refused;
}

//----------------------------------------------------------------------------
std::string vtkSlicerNIRTrackerLogic::GetRigRefinementProposal() const
{
  const Internal& d = *this->Internals;
  return d.Refinement ? d.Refinement->Proposal() : std::string();
}

//----------------------------------------------------------------------------
std::string vtkSlicerNIRTrackerLogic::GetRigRefinementStatus() const
{
  return this->Internals->RefinementStatus;
}

//----------------------------------------------------------------------------
bool vtkSlicerNIRTrackerLogic::ApplyRigRefinement(std::string* message)
{
  Internal& d = *this->Internals;
  std::string text;
  bool applied = false;
  if (!d.Refinement || !this->IsTracking())
  {
    text = "not tracking";
  }
  else if (!d.Refinement->enabled())
  {
    text = "rig refinement is off (the Refine setting)";
  }
  else
  {
    const nir::RigRefinementApplied result = d.Refinement->Apply();
    applied = result.applied;
    if (!applied)
    {
      text = result.error;
    }
    else
    {
      text = AppliedRefinementText(result.path, result.summary, !d.RigFile.empty());
      d.RefinementStatus = text;
    }
  }
  if (message)
  {
    *message = text;
  }
  return applied;
}

//----------------------------------------------------------------------------
bool vtkSlicerNIRTrackerLogic::StartLearningTool(std::string& error)
{
  Internal& d = *this->Internals;
  if (!this->IsTracking() || !d.Learning)
  {
    error = "start tracking first: a new tool is learned from the markers the tracked tools do not explain";
    return false;
  }
  d.Processor->SetWholeImageDetection(true);
  d.Learning->Start();
  return true;
}

//----------------------------------------------------------------------------
void vtkSlicerNIRTrackerLogic::CancelLearningTool()
{
  if (this->Internals->Learning)
  {
    this->Internals->Learning->Cancel();
  }
  if (this->Internals->Processor)
  {
    this->Internals->Processor->SetWholeImageDetection(false);
  }
}

//----------------------------------------------------------------------------
vtkSlicerNIRTrackerLogic::ToolLearningStatus vtkSlicerNIRTrackerLogic::GetToolLearningStatus() const
{
  ToolLearningStatus status;
  const Internal& d = *this->Internals;
  if (!d.Learning)
  {
    return status;
  }
  const nir::ToolLearningStatus s = d.Learning->Status();
  status.Active = s.active;
  status.Done = s.done;
  status.Frames = s.progress.frames;
  status.MarkersSeen = s.progress.markers_seen;
  status.MarkerCount = s.progress.marker_count;
  status.Views = s.progress.views;
  status.RotationDeg = s.progress.rotation_spread_deg;
  status.UncertaintyMm = s.progress.uncertainty_mm;
  return status;
}

//----------------------------------------------------------------------------
bool vtkSlicerNIRTrackerLogic::SaveLearnedTool(const std::string& path, std::string& message)
{
  Internal& d = *this->Internals;
  const std::string name = std::filesystem::path(path).stem().string();
  if (!nir::IsValidToolName(name) || name.size() > 11)
  {
    message = "the file name \"" + name + "\" is not a tool name: letters and digits, starting with a letter, at most "
              "11 characters (7 to add a tip later)";
    return false;
  }
  if (!d.Learning)
  {
    message = "no tool is being learned";
    return false;
  }
  try
  {
    const nir::LearnedTool learned = d.Learning->Finish(name);
    if (d.Processor)
    {
      d.Processor->SetWholeImageDetection(false);
    }
    nir::WriteLearnedToolFile(learned.tool, path);
    const nir::LearnedToolCheck check = nir::CheckLearnedTool(learned.tool, d.Tools);
    double worst = 0.0;
    for (double u : learned.marker_uncertainty_mm)
    {
      worst = std::max(worst, u);
    }
    std::ostringstream text;
    text.setf(std::ios::fixed);
    text.precision(4);
    text << name << " (" << learned.tool.markers.size() << " markers" << (learned.tool.dof == 5 ? " on a line, 5-DOF" : "")
         << ") written to " << path << " from " << learned.progress.views << " views, marker uncertainty up to "
         << worst << " mm; ";
    for (const std::string& finding : check.findings)
    {
      text << finding << "; ";
    }
    text << (check.identifiable ? "identifiable among the tracked tools" : "NOT identifiable among the tracked tools");
    message = text.str();
    return true;
  }
  catch (const std::exception& e)
  {
    message = e.what();
    return false;
  }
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
  return this->Internals->ServerPort;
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
std::string vtkSlicerNIRTrackerLogic::GetToolTipTransformName(const std::string& tool)
{
  return tool + "TipTo" + tool;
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
  if (d.Refinement)
  {
    const nir::RigRefinementEvent event = d.Refinement->Poll();
    using Kind = nir::RigRefinementEvent::Kind;
    switch (event.kind)
    {
      case Kind::kProposed:
        d.RefinementStatus = "refinement proposed: " + event.summary;
        break;
      case Kind::kApplied:
        d.RefinementStatus = AppliedRefinementText(event.path, event.summary, !d.RigFile.empty());
        break;
      case Kind::kApplyFailed:
        d.RefinementStatus = "the refined rig could not be applied: " + event.reason;
        break;
      case Kind::kRefused:
        d.RefinementStatus = "not proposed yet: " + event.reason;
        break;
      case Kind::kNone:
        break;
    }
  }
  return this->ApplySnapshot(d.Poses->Latest());
}

//----------------------------------------------------------------------------
std::vector<vtkSlicerNIRTrackerLogic::ToolStatus> vtkSlicerNIRTrackerLogic::GetToolStatus(const nir::PoseSnapshot& snapshot) const
{
  // The rules (OK / OUT_OF_VIEW / MISSING and the reasons) live in Logic/Tracking/tool_status.h.
  const Internal& d = *this->Internals;
  std::vector<ToolStatus> rows;
  for (const nir::ToolTrackingStatus& tool : nir::DescribeToolStatus(snapshot, d.Tools, d.Poses->stale_after_s()))
  {
    ToolStatus row;
    row.Name = tool.name;
    row.Status = tool.status;
    row.Visible = tool.valid;
    row.FreMm = tool.fre_mm;
    row.TipErrorMm = tool.tip_error_mm;
    row.MarkersSeen = tool.markers_seen;
    row.MarkersTotal = tool.markers_total;
    row.VisibleRateHz = tool.visible_rate_hz;
    row.Reason = tool.reason;
    rows.push_back(row);
  }
  return rows;
}

//----------------------------------------------------------------------------
std::vector<vtkSlicerNIRTrackerLogic::ToolStatus> vtkSlicerNIRTrackerLogic::GetToolStatus() const
{
  return this->GetToolStatus(this->Internals->Poses->Latest());
}

//----------------------------------------------------------------------------
vtkSlicerNIRTrackerLogic::RunStatus vtkSlicerNIRTrackerLogic::TakeRunStatus()
{
  RunStatus status;
  Internal& d = *this->Internals;
  if (!d.Pipeline)
  {
    return status;
  }
  const nir::MetricsSnapshot window = d.Pipeline->metrics().TakeWindow();
  status.CaptureFps = window.capture_fps;
  status.ProcessedFps = window.processed_fps;
  const nir::LatencySummary& latency = window.stages[static_cast<int>(nir::Stage::kAvailableToPublished)];
  status.LatencyP50Ms = latency.p50_ms;
  status.LatencyP99Ms = latency.p99_ms;
  status.FramesDropped = window.frames_dropped;
  return status;
}

//----------------------------------------------------------------------------
int vtkSlicerNIRTrackerLogic::ApplySnapshot(const nir::PoseSnapshot& snapshot)
{
  if (!this->GetMRMLScene())
  {
    return 0;
  }
  Internal& d = *this->Internals;
  const std::vector<ToolStatus> rows = this->GetToolStatus(snapshot);
  // The same on every node, read once.
  const char* rigHealth = d.RigHealth ? nir::ToString(d.RigHealth->Snapshot().state) : nullptr;
  const nir::RigRefinementState refinement = d.Refinement ? d.Refinement->state() : nir::RigRefinementState::kNone;
  int valid = 0;
  for (std::size_t i = 0; i < snapshot.tools.size(); ++i)
  {
    const nir::ToolPoseStatus& tool = snapshot.tools[i];
    if (!d.IsStreamed(tool.pose.name))
    {
      continue;  // the reference tool: its pose relative to itself is the identity (not sent either)
    }
    vtkMRMLLinearTransformNode* node = this->GetOrAddTransformNode(this->GetToolTransformName(tool.pose.name));
    if (!node)
    {
      continue;
    }
    // Attributes first, matrix second, events once at EndModify: an observer of
    // TransformModifiedEvent (Pivot Calibration, Collect Points) reads the new validity.
    const int wasModifying = node->StartModify();
    SetTransformStatus(node, rows[i].Status.c_str());
    // A 5-DOF tool (Geometry/axis_pose.h): what OpenIGTLinkIF makes of the stream's DegreesOfFreedom.
    if (tool.pose.dof == 5)
    {
      node->SetAttribute("OpenIGTLink.DegreesOfFreedom", "5");
    }
    else if (node->GetAttribute("OpenIGTLink.DegreesOfFreedom"))
    {
      node->RemoveAttribute("OpenIGTLink.DegreesOfFreedom");
    }
    if (rigHealth)
    {
      node->SetAttribute(RigHealthAttributeName(), rigHealth);
    }
    // Absent until there is something to say: a saved scene writes no empty value.
    if (refinement != nir::RigRefinementState::kNone)
    {
      node->SetAttribute(RigRefinementAttributeName(), nir::ToString(refinement));
    }
    else if (node->GetAttribute(RigRefinementAttributeName()))
    {
      node->RemoveAttribute(RigRefinementAttributeName());
    }
    if (tool.valid)
    {
      ++valid;
      std::uint64_t& applied = d.AppliedSequence[node->GetName()];
      if (applied != tool.last_visible_sequence)
      {
        applied = tool.last_visible_sequence;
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
      }
    }
    // Invalid: the matrix is left as it was (the last valid pose), so nothing fires after the status.
    node->EndModify(wasModifying);
  }
  return valid;
}

//----------------------------------------------------------------------------
vtkMRMLLinearTransformNode* vtkSlicerNIRTrackerLogic::SetToolTip(const std::string& tool, double x, double y, double z)
{
  std::array<double, 16> toolFromTip = {1, 0, 0, x, 0, 1, 0, y, 0, 0, 1, z, 0, 0, 0, 1};
  return this->SetToolTipTransform(tool, toolFromTip);
}

//----------------------------------------------------------------------------
vtkMRMLLinearTransformNode* vtkSlicerNIRTrackerLogic::SetToolTipTransform(
  const std::string& tool, const std::array<double, 16>& toolFromTipRowMajor, std::string* error)
{
  if (!nir::IsValidToolName(tool))
  {
    if (error)
    {
      *error = "'" + tool + "' is not a valid tool name";
    }
    return nullptr;
  }
  if (!IsRigid(toolFromTipRowMajor))
  {
    if (error)
    {
      *error = tool + "TipTo" + tool + ": the matrix is not a finite rigid transform";
    }
    return nullptr;
  }
  if (!this->GetMRMLScene())
  {
    if (error)
    {
      *error = "no MRML scene";
    }
    return nullptr;
  }
  vtkMRMLLinearTransformNode* tipNode = this->GetOrAddTransformNode(GetToolTipTransformName(tool));
  if (!tipNode)
  {
    return nullptr;
  }
  // The tool's node is the parent; for the reference tool (no node of its own: its frame is the
  // poses' parent frame) the tip stays at the top.
  vtkMRMLLinearTransformNode* toolNode = nullptr;
  if (this->Internals->IsStreamed(tool))
  {
    toolNode = this->GetOrAddTransformNode(this->GetToolTransformName(tool));
    if (toolNode && !toolNode->GetAttribute(TransformStatusAttributeName()))
    {
      SetTransformStatus(toolNode, kStatusMissing);
    }
  }
  vtkNew<vtkMatrix4x4> toolFromTip;
  for (int r = 0; r < 4; ++r)
  {
    for (int c = 0; c < 4; ++c)
    {
      toolFromTip->SetElement(r, c, toolFromTipRowMajor[4 * r + c]);
    }
  }
  const int wasModifying = tipNode->StartModify();
  SetTransformStatus(tipNode, kStatusOk);  // a fixed offset: never invalid
  tipNode->SetMatrixTransformToParent(toolFromTip);
  tipNode->SetAndObserveTransformNodeID(toolNode ? toolNode->GetID() : nullptr);
  tipNode->EndModify(wasModifying);
  return tipNode;
}

//----------------------------------------------------------------------------
bool vtkSlicerNIRTrackerLogic::SaveToolTipToFile(const std::string& tool, std::string& error)
{
  const nir::ToolDefinition* definition = this->Internals->FindTool(tool);
  if (!definition)
  {
    error = "'" + tool + "' is not a configured tool";
    return false;
  }
  if (definition->source_path.empty())
  {
    error = tool + " was not loaded from a file (built-in or simulated tool): nothing to save into";
    return false;
  }
  vtkMRMLLinearTransformNode* tipNode = this->GetToolTipTransformNode(tool);
  if (!tipNode)
  {
    error = "no " + GetToolTipTransformName(tool) + " node";
    return false;
  }
  vtkNew<vtkMatrix4x4> toolFromTip;
  tipNode->GetMatrixTransformToParent(toolFromTip);
  const std::string& path = definition->source_path;
  try
  {
    // Only "tip" changes: every other key of the file (extensions included) is kept as it is.
    nlohmann::json json;
    {
      std::ifstream in(path);
      if (!in)
      {
        error = path + ": cannot read tool file";
        return false;
      }
      in >> json;
    }
    json["tip"] = {toolFromTip->GetElement(0, 3), toolFromTip->GetElement(1, 3), toolFromTip->GetElement(2, 3)};
    nir::ToolDefinition updated = nir::ParseToolDefinition(json, path);  // refuses what it would refuse on load
    const std::string temporary = path + ".tmp";
    {
      std::ofstream out(temporary);
      out << json.dump(2) << "\n";
      if (!out)
      {
        error = temporary + ": cannot write tool file";
        return false;
      }
    }
    if (std::rename(temporary.c_str(), path.c_str()) != 0)
    {
      error = path + ": cannot replace tool file";
      return false;
    }
    for (auto& t : this->Internals->Tools)
    {
      if (t.name == tool)
      {
        t.tip = updated.tip;
      }
    }
  }
  catch (const std::exception& e)
  {
    error = e.what();
    return false;
  }
  return true;
}

//----------------------------------------------------------------------------
vtkMRMLNode* vtkSlicerNIRTrackerLogic::AddOpenIGTLinkServer(int port, std::string& error)
{
  vtkMRMLScene* scene = this->GetMRMLScene();
  if (!scene)
  {
    error = "no MRML scene";
    return nullptr;
  }
  if (port < 0 || port > 65535)
  {
    error = "OpenIGTLink port " + std::to_string(port) + " is not in 0..65535";
    return nullptr;
  }
  // SlicerOpenIGTLink's connector class, registered with the scene by OpenIGTLinkIF's logic. Not
  // linked: its OpenIGTLink/OpenIGTLinkIO are the only ones in Slicer's process.
  const char* connectorClass = "vtkMRMLIGTLConnectorNode";
  if (!scene->IsNodeClassRegistered(connectorClass))
  {
    error = "OpenIGTLinkIF (SlicerOpenIGTLink extension) is not loaded: cannot serve OpenIGTLink";
    return nullptr;
  }
  vtkMRMLNode* connector = nullptr;
  vtkSmartPointer<vtkCollection> existing =
    vtkSmartPointer<vtkCollection>::Take(scene->GetNodesByClassByName(connectorClass, ServerConnectorName()));
  if (existing && existing->GetNumberOfItems() > 0)
  {
    connector = vtkMRMLNode::SafeDownCast(existing->GetItemAsObject(0));
  }
  if (!connector)
  {
    // The attributes vtkMRMLIGTLConnectorNode::WriteXML writes and ReadXMLAttributes reads
    // (connectorType, serverPort, persistent, state). A persistent connector whose state is not off
    // is started by OpenIGTLinkIF's logic when the import ends (vtkSlicerOpenIGTLinkIFLogic::
    // OnMRMLSceneEndImport): the way a saved scene brings its server back, done through MRML only.
    const char* tag = "IGTLConnector";
    std::ostringstream xml;
    xml << "<MRML version=\"Slicer4.4.0\"><" << tag << " id=\"vtkMRMLIGTLConnectorNodeNIRTracker\" name=\""
        << ServerConnectorName() << "\" connectorType=\"SERVER\" serverPort=\"" << port
        << "\" persistent=\"1\" state=\"1\" restrictDeviceName=\"0\"></" << tag << "></MRML>";
    const int loadFromString = scene->GetLoadFromXMLString();
    scene->SetSceneXMLString(xml.str());
    scene->SetLoadFromXMLString(1);
    scene->Import();
    scene->SetLoadFromXMLString(loadFromString);
    existing = vtkSmartPointer<vtkCollection>::Take(scene->GetNodesByClassByName(connectorClass, ServerConnectorName()));
    if (existing && existing->GetNumberOfItems() > 0)
    {
      connector = vtkMRMLNode::SafeDownCast(existing->GetItemAsObject(0));
    }
  }
  if (!connector)
  {
    error = "OpenIGTLinkIF did not create the server connector node";
    return nullptr;
  }
  this->Internals->ServerPort = port;
  this->AddOutgoingNodes();
  return connector;
}

//----------------------------------------------------------------------------
void vtkSlicerNIRTrackerLogic::AddOutgoingNodes()
{
  vtkMRMLScene* scene = this->GetMRMLScene();
  if (!scene || this->Internals->ServerPort < 0)
  {
    return;
  }
  vtkSmartPointer<vtkCollection> connectors = vtkSmartPointer<vtkCollection>::Take(
    scene->GetNodesByClassByName("vtkMRMLIGTLConnectorNode", ServerConnectorName()));
  vtkMRMLNode* connector = connectors && connectors->GetNumberOfItems() > 0
                             ? vtkMRMLNode::SafeDownCast(connectors->GetItemAsObject(0)) : nullptr;
  if (!connector)
  {
    return;
  }
  // "outgoing" is the connector's node reference role for sent nodes (vtkMRMLIGTLConnectorNode
  // constructor, SetOutgoingNodeReferenceRole); adding a reference makes its device
  // (OnNodeReferenceAdded), and the node's TransformStatus attribute becomes the message's
  // TransformStatus metadata (PushNode).
  std::vector<std::string> names;
  for (const auto& tool : this->Internals->Tools)
  {
    if (this->Internals->IsStreamed(tool.name))
    {
      names.push_back(this->GetToolTransformName(tool.name));
    }
    if (tool.tip || this->GetToolTipTransformNode(tool.name))
    {
      names.push_back(GetToolTipTransformName(tool.name));
    }
  }
  for (const std::string& name : names)
  {
    vtkMRMLNode* node = scene->GetFirstNode(name.c_str(), "vtkMRMLLinearTransformNode");
    if (node && !connector->HasNodeReferenceID("outgoing", node->GetID()))
    {
      connector->AddNodeReferenceID("outgoing", node->GetID());
    }
  }
}

//----------------------------------------------------------------------------
vtkMRMLLinearTransformNode* vtkSlicerNIRTrackerLogic::GetToolTransformNode(const std::string& tool)
{
  if (!this->GetMRMLScene())
  {
    return nullptr;
  }
  return vtkMRMLLinearTransformNode::SafeDownCast(
    this->GetMRMLScene()->GetFirstNode(this->GetToolTransformName(tool).c_str(), "vtkMRMLLinearTransformNode"));
}

//----------------------------------------------------------------------------
vtkMRMLLinearTransformNode* vtkSlicerNIRTrackerLogic::GetToolTipTransformNode(const std::string& tool)
{
  if (!this->GetMRMLScene())
  {
    return nullptr;
  }
  return vtkMRMLLinearTransformNode::SafeDownCast(
    this->GetMRMLScene()->GetFirstNode(GetToolTipTransformName(tool).c_str(), "vtkMRMLLinearTransformNode"));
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
    vtkMRMLLinearTransformNode::SafeDownCast(scene->GetFirstNode(name.c_str(), "vtkMRMLLinearTransformNode"));
  if (!node)
  {
    node = vtkMRMLLinearTransformNode::SafeDownCast(
      scene->AddNewNodeByClass("vtkMRMLLinearTransformNode", name));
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
