/*==============================================================================

  NIRTracker: the events the module's tool node fires, which is all SlicerIGT's modules and
  OpenIGTLinkIF's connector react to (their real code runs on these nodes in
  vtkSlicerNIRTrackerPivotCalibrationTest, vtkSlicerNIRTrackerWatchdogTest and
  vtkSlicerNIRTrackerConnectorTest). Frames are built by hand, so each expectation is exact:
  - a new visible pose is one TransformModifiedEvent, with "OpenIGTLink.TransformValid" already "1"
    when it fires (the attributes are set before the matrix, in one StartModify/EndModify);
  - an invalid or stale tool and an unchanged pose fire no TransformModifiedEvent at all, and a
    status change is one ModifiedEvent, after which nothing fires (Watchdog counts every
    ModifiedEvent and TransformModifiedEvent as an update, Watchdog/MRML/vtkMRMLWatchdogNode.cxx).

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
  std::vector<double> matrixEventsX;       // translation x at every TransformModifiedEvent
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
    vtkNew<vtkMatrix4x4> toolToReferenceMatrix;
    transformNode->GetMatrixTransformToParent(toolToReferenceMatrix);
    observed->matrixEventsX.push_back(toolToReferenceMatrix->GetElement(0, 3));
  }
}
} // namespace

int vtkSlicerNIRTrackerNodeEventsTest(int vtkNotUsed(argc), char* vtkNotUsed(argv)[])
{
  vtkNew<vtkMRMLScene> scene;
  vtkNew<vtkSlicerNIRTrackerLogic> logic;
  logic->SetMRMLScene(scene);
  nir::LatestPoseBuffer* buffer = logic->GetPoseBuffer();
  buffer->ClearError();

  // First frame creates the node; observe it from then on, as a SlicerIGT module or the connector
  // would.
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

  // A new visible pose: one matrix event.
  buffer->Put(Frame(true, 2.0));
  logic->UpdateTransformNodes();
  NIR_CHECK(observed.matrixEventsX.size() == 1);
  NIR_CHECK(observed.watchdogUpdates >= 1);

  // The same pose read again by the timer (no new frame): no event.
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

  // Visible again: a matrix event, read as valid although the previous state was invalid (the
  // attributes are written before the matrix event fires).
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

  // Matrix events came for the visible poses, in order, and never for an invisible one.
  NIR_CHECK(observed.matrixEventsX.size() == 3);
  NIR_CHECK(Near(observed.matrixEventsX[0], 2.0, 1e-12));
  NIR_CHECK(Near(observed.matrixEventsX[1], 3.0, 1e-12));
  NIR_CHECK(Near(observed.matrixEventsX[2], 4.0, 1e-12));
  // Every matrix event carried "1": none fired while invalid.
  NIR_CHECK(observed.validAtEvent.size() == 3);
  for (const std::string& valid : observed.validAtEvent)
  {
    NIR_CHECK(valid == "1");
  }

  node->RemoveObserver(callback);
  return EXIT_SUCCESS;
}
