/*==============================================================================

  NIRTracker: <Tool>ToTracker nodes carry what OpenIGTLinkIF would make of this tracker's own stream
  (SlicerOpenIGTLink OpenIGTLinkIF/MRML/vtkMRMLIGTLConnectorNode.cxx: metadata TransformStatus and
  TransformValid of a TRANSFORM become "TransformStatus", "OpenIGTLink.TransformStatus" and
  "OpenIGTLink.TransformValid"), with the values nir::TrackerMessages sends (OK / OUT_OF_VIEW /
  MISSING, "1"/"0"). An invalid tool keeps its last matrix. A pipeline failure makes every tool
  MISSING. A source that cannot be opened is refused with a reason.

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
#include <chrono>
#include <thread>

using nirtest::Attribute;
using nirtest::Frame;
using nirtest::Near;

namespace
{
int CheckStatus(vtkMRMLNode* node, const std::string& status, const std::string& valid)
{
  NIR_CHECK(Attribute(node, "TransformStatus") == status);
  NIR_CHECK(Attribute(node, "OpenIGTLink.TransformStatus") == status);
  NIR_CHECK(Attribute(node, "OpenIGTLink.TransformValid") == valid);
  // Not the attribute an earlier version wrote, which no Slicer module reads.
  NIR_CHECK(node->GetAttribute("TransformValid") == nullptr);
  return EXIT_SUCCESS;
}
} // namespace

int vtkSlicerNIRTrackerLogicTest1(int vtkNotUsed(argc), char* vtkNotUsed(argv)[])
{
  vtkNew<vtkMRMLScene> scene;
  vtkNew<vtkSlicerNIRTrackerLogic> logic;
  logic->SetMRMLScene(scene);

  nir::LatestPoseBuffer* buffer = logic->GetPoseBuffer();
  NIR_CHECK(buffer != nullptr);
  buffer->ClearError();

  // A visible pose, put from another thread as the pipeline does.
  std::thread producer([buffer] { buffer->Put(Frame(true, 10.0)); });
  producer.join();
  NIR_CHECK(logic->UpdateTransformNodes() == 1);
  vtkMRMLLinearTransformNode* node = vtkMRMLLinearTransformNode::SafeDownCast(scene->GetFirstNodeByName("ToolAToTracker"));
  NIR_CHECK(node != nullptr);
  NIR_CHECK(CheckStatus(node, "OK", "1") == EXIT_SUCCESS);
  vtkNew<vtkMatrix4x4> matrix;
  node->GetMatrixTransformToParent(matrix);
  NIR_CHECK(Near(matrix->GetElement(0, 3), 10.0, 1e-12));
  NIR_CHECK(Near(matrix->GetElement(2, 3), 1500.0, 1e-12));
  NIR_CHECK(Near(matrix->GetElement(0, 0), std::cos(0.5), 1e-12));
  NIR_CHECK(Near(matrix->GetElement(1, 0), std::sin(0.5), 1e-12));
  NIR_CHECK(Near(matrix->GetElement(0, 1), -std::sin(0.5), 1e-12));

  // Reported but not visible: OUT_OF_VIEW, "0", last matrix kept (not the frame's).
  buffer->Put(Frame(false, 99.0, 1.0));
  NIR_CHECK(logic->UpdateTransformNodes() == 0);
  NIR_CHECK(CheckStatus(node, "OUT_OF_VIEW", "0") == EXIT_SUCCESS);
  node->GetMatrixTransformToParent(matrix);
  NIR_CHECK(Near(matrix->GetElement(0, 3), 10.0, 1e-12));
  NIR_CHECK(Near(matrix->GetElement(0, 0), std::cos(0.5), 1e-12));
  // The table says why.
  std::vector<vtkSlicerNIRTrackerLogic::ToolStatus> rows = logic->GetToolStatus();
  NIR_CHECK(rows.size() == 1);
  NIR_CHECK(rows[0].Status == "OUT_OF_VIEW");
  NIR_CHECK(!rows[0].Visible);
  NIR_CHECK(rows[0].MarkersSeen == 2);
  NIR_CHECK(rows[0].Reason.find("2 of 6 markers") != std::string::npos);

  // Visible again, then no frame for longer than the buffer's limit: MISSING, as `nirtrack serve`
  // sends every tool when frames stop.
  buffer->Put(Frame(true, 30.0));
  NIR_CHECK(logic->UpdateTransformNodes() == 1);
  NIR_CHECK(CheckStatus(node, "OK", "1") == EXIT_SUCCESS);
  rows = logic->GetToolStatus();
  NIR_CHECK(rows[0].Visible && rows[0].Reason.empty());
  NIR_CHECK(Near(rows[0].FreMm, 0.12, 1e-12) && Near(rows[0].TipErrorMm, 0.34, 1e-12));
  NIR_CHECK(rows[0].MarkersSeen == 6);
  std::this_thread::sleep_for(std::chrono::duration<double>(buffer->stale_after_s() + 0.1));
  NIR_CHECK(logic->UpdateTransformNodes() == 0);
  NIR_CHECK(CheckStatus(node, "MISSING", "0") == EXIT_SUCCESS);
  node->GetMatrixTransformToParent(matrix);
  NIR_CHECK(Near(matrix->GetElement(0, 3), 30.0, 1e-12));
  NIR_CHECK(logic->GetToolStatus()[0].Reason.find("no frame for") != std::string::npos);

  // A fresh visible pose while the producer has failed (camera lost): MISSING with the reason.
  buffer->Put(Frame(true, 40.0));
  buffer->SetError("left camera lost");
  NIR_CHECK(logic->UpdateTransformNodes() == 0);
  NIR_CHECK(CheckStatus(node, "MISSING", "0") == EXIT_SUCCESS);
  node->GetMatrixTransformToParent(matrix);
  NIR_CHECK(Near(matrix->GetElement(0, 3), 30.0, 1e-12));
  NIR_CHECK(logic->GetToolStatus()[0].Reason == "left camera lost");
  buffer->ClearError();
  NIR_CHECK(logic->UpdateTransformNodes() == 1);
  node->GetMatrixTransformToParent(matrix);
  NIR_CHECK(Near(matrix->GetElement(0, 3), 40.0, 1e-12));

  // A 5-DOF pose carries the stream's DegreesOfFreedom attribute; a 6-DOF one does not.
  NIR_CHECK(node->GetAttribute("OpenIGTLink.DegreesOfFreedom") == nullptr);
  nir::TrackedFrame axisFrame = Frame(true, 50.0);
  axisFrame.tools[0].dof = 5;
  buffer->Put(axisFrame);
  NIR_CHECK(logic->UpdateTransformNodes() == 1);
  NIR_CHECK(Attribute(node, "OpenIGTLink.DegreesOfFreedom") == "5");
  NIR_CHECK(CheckStatus(node, "OK", "1") == EXIT_SUCCESS);
  buffer->Put(Frame(true, 40.0));
  NIR_CHECK(logic->UpdateTransformNodes() == 1);
  NIR_CHECK(node->GetAttribute("OpenIGTLink.DegreesOfFreedom") == nullptr);

  // One node per tool, however many updates.
  NIR_CHECK(scene->GetNumberOfNodesByClass("vtkMRMLLinearTransformNode") == 1);

  // A source that cannot be opened is refused with a reason, and leaves the nodes alone.
  std::string error;
  vtkSlicerNIRTrackerLogic::TrackerSettings missing;
  missing.InputSequence = "/nonexistent/sequence";
  NIR_CHECK(!logic->StartTracking(missing, error));
  NIR_CHECK(!error.empty());
  NIR_CHECK(!logic->IsTracking());
  node->GetMatrixTransformToParent(matrix);
  NIR_CHECK(Near(matrix->GetElement(0, 3), 40.0, 1e-12));

  return EXIT_SUCCESS;
}
