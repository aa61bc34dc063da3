/*==============================================================================

  NIRTracker: the logic's MRML side. Poses given through the logic's latest-pose buffer must land
  in <Tool>ToTracker transform nodes with the TransformValid attribute, an invisible or stale tool
  must be marked invalid without its matrix changing, and a pivot result must become
  <Tool>TipTo<Tool> under the tool's node.

==============================================================================*/

// NIRTracker includes
#include "vtkSlicerNIRTrackerLogic.h"
#include "Tracking/latest_pose_buffer.h"

// MRML includes
#include <vtkMRMLLinearTransformNode.h>
#include <vtkMRMLScene.h>

// VTK includes
#include <vtkMatrix4x4.h>
#include <vtkNew.h>

// STD includes
#include <chrono>
#include <cmath>
#include <iostream>
#include <string>
#include <thread>

namespace
{

#define CHECK(condition)                                                                      \
  if (!(condition))                                                                           \
  {                                                                                           \
    std::cerr << "Line " << __LINE__ << ": check failed: " #condition << std::endl;           \
    return EXIT_FAILURE;                                                                      \
  }

nir::TrackedFrame Frame(bool visible, double x)
{
  nir::TrackedFrame frame;
  frame.frame = "000001";
  nir::ToolPose pose;
  pose.name = "ToolA";
  pose.visible = visible;
  pose.tracker_from_tool = Eigen::Translation3d(x, 20.0, 1500.0) *
                           Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ());
  frame.tools.push_back(pose);
  return frame;
}

} // namespace

int vtkSlicerNIRTrackerLogicTest1(int vtkNotUsed(argc), char* vtkNotUsed(argv)[])
{
  vtkNew<vtkMRMLScene> scene;
  vtkNew<vtkSlicerNIRTrackerLogic> logic;
  logic->SetMRMLScene(scene);

  nir::LatestPoseBuffer* buffer = logic->GetPoseBuffer();
  CHECK(buffer != nullptr);
  buffer->ClearError();

  // A visible pose, put from another thread as the pipeline does.
  std::thread producer([buffer] { buffer->Put(Frame(true, 10.0)); });
  producer.join();
  CHECK(logic->UpdateTransformNodes() == 1);
  vtkMRMLLinearTransformNode* node = vtkMRMLLinearTransformNode::SafeDownCast(scene->GetFirstNodeByName("ToolAToTracker"));
  CHECK(node != nullptr);
  CHECK(std::string(node->GetAttribute("TransformValid")) == "true");
  vtkNew<vtkMatrix4x4> matrix;
  node->GetMatrixTransformToParent(matrix);
  CHECK(std::abs(matrix->GetElement(0, 3) - 10.0) < 1e-12);
  CHECK(std::abs(matrix->GetElement(2, 3) - 1500.0) < 1e-12);
  CHECK(std::abs(matrix->GetElement(0, 0) - std::cos(0.5)) < 1e-12);
  CHECK(std::abs(matrix->GetElement(1, 0) - std::sin(0.5)) < 1e-12);

  // Not visible: invalid, last matrix kept.
  buffer->Put(Frame(false, 99.0));
  CHECK(logic->UpdateTransformNodes() == 0);
  CHECK(std::string(node->GetAttribute("TransformValid")) == "false");
  node->GetMatrixTransformToParent(matrix);
  CHECK(std::abs(matrix->GetElement(0, 3) - 10.0) < 1e-12);

  // Visible again, then stale: no frame for longer than the buffer's limit.
  buffer->Put(Frame(true, 30.0));
  CHECK(logic->UpdateTransformNodes() == 1);
  std::this_thread::sleep_for(std::chrono::duration<double>(buffer->stale_after_s() + 0.1));
  CHECK(logic->UpdateTransformNodes() == 0);
  CHECK(std::string(node->GetAttribute("TransformValid")) == "false");

  // Pivot result.
  vtkMRMLLinearTransformNode* tip = logic->SetToolTip("ToolA", 0.0, 214.14, -13.77);
  CHECK(tip != nullptr);
  CHECK(std::string(tip->GetName()) == "ToolATipToToolA");
  CHECK(tip->GetParentTransformNode() == node);
  tip->GetMatrixTransformToParent(matrix);
  CHECK(std::abs(matrix->GetElement(1, 3) - 214.14) < 1e-12);

  // A source that cannot be opened is refused with a reason, and leaves the nodes alone.
  std::string error;
  vtkSlicerNIRTrackerLogic::TrackerSettings missing;
  missing.InputSequence = "/nonexistent/sequence";
  CHECK(!logic->StartTracking(missing, error));
  CHECK(!error.empty());
  CHECK(!logic->IsTracking());

  return EXIT_SUCCESS;
}
