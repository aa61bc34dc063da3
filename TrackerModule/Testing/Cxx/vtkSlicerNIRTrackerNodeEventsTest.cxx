/*==============================================================================

  NIRTracker: the module's nodes read as SlicerIGT reads a PlusServer connection's.
  - Pivot Calibration (SlicerIGT PivotCalibration/Logic/vtkSlicerPivotCalibrationLogic.cxx,
    ProcessMRMLEvents) and Collect Points (CollectPoints/Logic/vtkSlicerCollectPointsLogic.cxx)
    take a sample on each TransformModifiedEvent of the tool's node unless
    "OpenIGTLink.TransformValid" exists and is not "1". Reproduced verbatim here: the samples they
    collect must be exactly the visible poses, in order, each read as valid.
  - Watchdog (Watchdog/MRML/vtkMRMLWatchdogNode.cxx, ProcessMRMLEvents) counts every ModifiedEvent
    and TransformModifiedEvent of a watched node as an update: an invalid tool and a tool whose pose
    did not change must fire none, so the Watchdog sees them go stale.

==============================================================================*/

// NIRTracker includes
#include "vtkSlicerNIRTrackerLogic.h"
#include "nirMRMLTestSupport.h"

// MRML includes
#include <vtkMRMLLinearTransformNode.h>
#include <vtkMRMLScene.h>

// VTK includes
#include <vtkCallbackCommand.h>
#include <vtkCommand.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>

// STD includes
#include <chrono>
#include <thread>
#include <vector>

using nirtest::Frame;
using nirtest::Near;

namespace
{
struct Observed
{
  std::vector<double> pivotSamplesX;       // translation x of every sample Pivot Calibration takes
  std::vector<std::string> validAtEvent;   // "OpenIGTLink.TransformValid" at each TransformModifiedEvent
  int watchdogUpdates = 0;                 // events Watchdog counts as an update
};

void OnNodeEvent(vtkObject* caller, unsigned long event, void* clientData, void* vtkNotUsed(callData))
{
  Observed* observed = static_cast<Observed*>(clientData);
  vtkMRMLTransformNode* transformNode = vtkMRMLTransformNode::SafeDownCast(caller);
  if (event == vtkCommand::ModifiedEvent || event == vtkMRMLTransformableNode::TransformModifiedEvent)
  {
    ++observed->watchdogUpdates;
  }
  if (event == vtkMRMLTransformNode::TransformModifiedEvent)
  {
    observed->validAtEvent.push_back(nirtest::Attribute(transformNode, "OpenIGTLink.TransformValid"));
    if (!nirtest::SlicerIGTUsesSample(transformNode))
    {
      return;  // "Tool is not valid, do not use it for calibration"
    }
    vtkNew<vtkMatrix4x4> toolToReferenceMatrix;
    transformNode->GetMatrixTransformToParent(toolToReferenceMatrix);
    observed->pivotSamplesX.push_back(toolToReferenceMatrix->GetElement(0, 3));
  }
}
} // namespace

int vtkSlicerNIRTrackerSlicerIGTReadTest(int vtkNotUsed(argc), char* vtkNotUsed(argv)[])
{
  vtkNew<vtkMRMLScene> scene;
  vtkNew<vtkSlicerNIRTrackerLogic> logic;
  logic->SetMRMLScene(scene);
  nir::LatestPoseBuffer* buffer = logic->GetPoseBuffer();
  buffer->ClearError();

  // First frame creates the node; observe it from then on, as a SlicerIGT module selected by the
  // user would.
  buffer->Put(Frame(true, 1.0));
  NIR_CHECK(logic->UpdateTransformNodes() == 1);
  vtkMRMLLinearTransformNode* node = logic->GetToolTransformNode("ToolA");
  NIR_CHECK(node != nullptr);
  Observed observed;
  vtkNew<vtkCallbackCommand> callback;
  callback->SetCallback(OnNodeEvent);
  callback->SetClientData(&observed);
  node->AddObserver(vtkCommand::ModifiedEvent, callback);
  node->AddObserver(vtkMRMLTransformNode::TransformModifiedEvent, callback);

  // A new visible pose: one sample.
  buffer->Put(Frame(true, 2.0));
  logic->UpdateTransformNodes();
  NIR_CHECK(observed.pivotSamplesX.size() == 1);
  NIR_CHECK(observed.watchdogUpdates >= 1);

  // The same pose read again by the timer (no new frame): no event, no duplicate sample.
  int before = observed.watchdogUpdates;
  for (int i = 0; i < 5; ++i)
  {
    NIR_CHECK(logic->UpdateTransformNodes() == 1);
  }
  NIR_CHECK(observed.watchdogUpdates == before);

  // Not visible: the status change is one ModifiedEvent; then, frame after frame, nothing.
  buffer->Put(Frame(false, 50.0));
  logic->UpdateTransformNodes();
  NIR_CHECK(observed.watchdogUpdates == before + 1);
  before = observed.watchdogUpdates;
  for (int i = 0; i < 5; ++i)
  {
    buffer->Put(Frame(false, 60.0 + i));
    NIR_CHECK(logic->UpdateTransformNodes() == 0);
  }
  NIR_CHECK(observed.watchdogUpdates == before);

  // Visible again: a sample, read as valid although the previous state was invalid (the attributes
  // are written before the matrix event fires).
  buffer->Put(Frame(true, 3.0));
  NIR_CHECK(logic->UpdateTransformNodes() == 1);

  // Stale (no frame): MISSING, one ModifiedEvent, then nothing.
  std::this_thread::sleep_for(std::chrono::duration<double>(buffer->stale_after_s() + 0.1));
  before = observed.watchdogUpdates;
  NIR_CHECK(logic->UpdateTransformNodes() == 0);
  NIR_CHECK(observed.watchdogUpdates == before + 1);
  NIR_CHECK(logic->UpdateTransformNodes() == 0);
  NIR_CHECK(observed.watchdogUpdates == before + 1);

  buffer->Put(Frame(true, 4.0));
  NIR_CHECK(logic->UpdateTransformNodes() == 1);

  // Pivot Calibration collected the visible poses, in order, and never an invisible one.
  NIR_CHECK(observed.pivotSamplesX.size() == 3);
  NIR_CHECK(Near(observed.pivotSamplesX[0], 2.0, 1e-12));
  NIR_CHECK(Near(observed.pivotSamplesX[1], 3.0, 1e-12));
  NIR_CHECK(Near(observed.pivotSamplesX[2], 4.0, 1e-12));
  // Every matrix event carried "1": none was skipped, none fired while invalid.
  NIR_CHECK(observed.validAtEvent.size() == 3);
  for (const std::string& valid : observed.validAtEvent)
  {
    NIR_CHECK(valid == "1");
  }

  // A node without the attribute is used (SlicerIGT: "If the attribute is not present, assume the
  // tool is valid"): the module must therefore write it on every node it makes, invalid ones first.
  vtkNew<vtkMRMLLinearTransformNode> bare;
  NIR_CHECK(nirtest::SlicerIGTUsesSample(bare));
  NIR_CHECK(nirtest::SlicerIGTUsesSample(node));
  buffer->Put(Frame(false, 70.0));
  logic->UpdateTransformNodes();
  NIR_CHECK(!nirtest::SlicerIGTUsesSample(node));

  node->RemoveObserver(callback);
  return EXIT_SUCCESS;
}
