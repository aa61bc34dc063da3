/*==============================================================================

  NIRTracker: the module's "serve over OpenIGTLink" path with SlicerOpenIGTLink's real
  OpenIGTLinkIF logic registered on the scene (vtkSlicerOpenIGTLinkIFLogic registers
  vtkMRMLIGTLConnectorNode; its OnMRMLSceneEndImport starts the persistent server connector the
  module imports). Run by run_connector_test.py, which connects a pyigtl client:

    vtkSlicerNIRTrackerConnectorTest PORT

  Prints "CONNECTOR <class> type <n> state <n>" once the connector exists, "SERVING PORT" when the
  client may connect, "POSE <node> <12 numbers>" (rows 1-3 of the 4x4) for every
  TransformModifiedEvent of the module's tool nodes, "STATUS <tool> <TransformStatus>" on every
  status change, "CLIENT CONNECTED" / "CLIENT DISCONNECTED" from the connector's events, and exits
  0 once the client has disconnected (1 on a time-out). The connector's events and messages are
  pumped with vtkSlicerOpenIGTLinkIFLogic::CallConnectorTimerHander, as the OpenIGTLinkIF module's
  QTimer does in the application.

==============================================================================*/

#include "nirSlicerIGTTestSupport.h"

// SlicerOpenIGTLink includes
#include <vtkMRMLIGTLConnectorNode.h>
#include <vtkSlicerOpenIGTLinkIFLogic.h>

// MRML includes
#include <vtkMRMLScene.h>

// VTK includes
#include <vtkCallbackCommand.h>
#include <vtkCollection.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkSmartPointer.h>

#include <cstdlib>
#include <map>

namespace
{
struct ConnectorEvents
{
  int Connected = 0;
  int Disconnected = 0;
};

void OnConnectorEvent(vtkObject*, unsigned long event, void* clientData, void*)
{
  ConnectorEvents* events = static_cast<ConnectorEvents*>(clientData);
  if (event == vtkMRMLIGTLConnectorNode::ConnectedEvent)
  {
    ++events->Connected;
    std::cout << "CLIENT CONNECTED" << std::endl;
  }
  else if (event == vtkMRMLIGTLConnectorNode::DisconnectedEvent)
  {
    ++events->Disconnected;
    std::cout << "CLIENT DISCONNECTED" << std::endl;
  }
}

void OnToolModified(vtkObject* caller, unsigned long, void*, void*)
{
  vtkMRMLTransformNode* node = vtkMRMLTransformNode::SafeDownCast(caller);
  vtkNew<vtkMatrix4x4> matrix;
  node->GetMatrixTransformToParent(matrix);
  std::cout.precision(9);
  std::cout << "POSE " << node->GetName();
  for (int row = 0; row < 3; ++row)
  {
    for (int column = 0; column < 4; ++column)
    {
      std::cout << " " << matrix->GetElement(row, column);
    }
  }
  std::cout << std::endl;
}
} // namespace

int vtkSlicerNIRTrackerConnectorTest(int argc, char* argv[])
{
  NIR_CHECK(argc >= 2);
  const int port = std::atoi(argv[1]);
  vtkNew<vtkMRMLScene> scene;
  vtkNew<vtkSlicerOpenIGTLinkIFLogic> igtl;
  igtl->SetMRMLScene(scene);
  vtkNew<vtkSlicerNIRTrackerLogic> logic;
  logic->SetMRMLScene(scene);
  NIR_CHECK(nirtest::StartSimulator(logic, nirtest::PivotLeavingViewScene(), port));

  vtkSmartPointer<vtkCollection> connectors = vtkSmartPointer<vtkCollection>::Take(
    scene->GetNodesByClassByName("vtkMRMLIGTLConnectorNode", vtkSlicerNIRTrackerLogic::ServerConnectorName()));
  NIR_CHECK(connectors && connectors->GetNumberOfItems() == 1);
  vtkMRMLIGTLConnectorNode* connector = vtkMRMLIGTLConnectorNode::SafeDownCast(connectors->GetItemAsObject(0));
  NIR_CHECK(connector);
  std::cout << "CONNECTOR " << connector->GetClassName() << " type " << connector->GetType() << " state "
            << connector->GetState() << " port " << connector->GetServerPort() << std::endl;
  NIR_CHECK(connector->GetType() == vtkMRMLIGTLConnectorNode::TypeServer);
  NIR_CHECK(connector->GetServerPort() == port);

  ConnectorEvents events;
  vtkNew<vtkCallbackCommand> onConnector;
  onConnector->SetCallback(OnConnectorEvent);
  onConnector->SetClientData(&events);
  connector->AddObserver(vtkMRMLIGTLConnectorNode::ConnectedEvent, onConnector);
  connector->AddObserver(vtkMRMLIGTLConnectorNode::DisconnectedEvent, onConnector);

  // Observe every tool node the module makes, as the connector does (TransformModifiedEvent).
  vtkNew<vtkCallbackCommand> onTool;
  onTool->SetCallback(OnToolModified);
  std::map<std::string, std::string> status;
  bool serving = false;
  const bool disconnected = nirtest::PumpWhile(logic, 90.0, [&] {
    igtl->CallConnectorTimerHander();
    for (const std::string& tool : logic->GetToolNames())
    {
      vtkMRMLLinearTransformNode* node = logic->GetToolTransformNode(tool);
      if (!node)
      {
        continue;
      }
      if (!node->HasObserver(vtkMRMLTransformNode::TransformModifiedEvent, onTool))
      {
        node->AddObserver(vtkMRMLTransformNode::TransformModifiedEvent, onTool);
      }
      const std::string now = nirtest::Attribute(node, "TransformStatus");
      if (status[tool] != now)
      {
        status[tool] = now;
        std::cout << "STATUS " << tool << " " << now << std::endl;
      }
    }
    if (!serving && connector->GetState() != vtkMRMLIGTLConnectorNode::StateOff)
    {
      serving = true;
      std::cout << "SERVING " << port << std::endl;
    }
    return events.Disconnected == 0;
  });
  logic->StopTracking();
  std::cout << "connected " << events.Connected << ", disconnected " << events.Disconnected << std::endl;
  NIR_CHECK(disconnected);
  NIR_CHECK(events.Connected == 1);
  return EXIT_SUCCESS;
}
