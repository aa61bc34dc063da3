/*==============================================================================

  NIRTracker: SlicerIGT's real Pivot Calibration logic (vtkSlicerPivotCalibrationLogic, with IGSIO's
  vtkIGSIOPivotCalibrationAlgo) on the module's tool node, as a user runs it in Slicer: the logic
  observes ToolAToTracker (SetAndObserveTransformNode) and, while recording, takes a sample on each
  TransformModifiedEvent (PivotCalibration/Logic/vtkSlicerPivotCalibrationLogic.cxx,
  ProcessMRMLNodesEvents). The simulator pivots ToolA about its tip, hides it for a second, pivots
  again (Data/pivot_leaving_view.json).

  Checked, against the simulator's truth and the node's own status:
    - no sample is taken while the tool is not visible: the Slicer 5.2 era SlicerIGT (f6fb06d2) does
      not read OpenIGTLink.TransformValid, so this holds only because the module writes an invalid
      status as attributes alone, which fires no TransformModifiedEvent; SlicerIGT 81d44301 (2024)
      also skips samples marked invalid. The same source is built against both (the 2024 build
      defines NIR_SLICERIGT_2024);
    - the tool did leave the view (the test can fail), and samples were taken before and after;
    - the pivot calibration recovers the tip of ToolA's tool file.

==============================================================================*/

#include "nirSlicerIGTTestSupport.h"

// SlicerIGT includes
#include <vtkSlicerPivotCalibrationLogic.h>

// MRML includes
#include <vtkMRMLScene.h>

// VTK includes
#include <vtkCallbackCommand.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>

#include <cmath>

namespace
{
struct Samples
{
  vtkMRMLLinearTransformNode* Tool = nullptr;
  int Taken = 0;             // PivotInputTransformAdded: samples the logic passed to IGSIO
  int TakenWhileInvalid = 0; // of those, taken while the node said the tool is not valid
};

void OnSampleAdded(vtkObject*, unsigned long, void* clientData, void*)
{
  Samples* samples = static_cast<Samples*>(clientData);
  ++samples->Taken;
  if (nirtest::Attribute(samples->Tool, "OpenIGTLink.TransformValid") != "1" ||
      nirtest::Attribute(samples->Tool, "TransformStatus") != "OK")
  {
    ++samples->TakenWhileInvalid;
  }
}
} // namespace

int vtkSlicerNIRTrackerPivotCalibrationTest(int vtkNotUsed(argc), char* vtkNotUsed(argv)[])
{
#ifdef NIR_SLICERIGT_2024
  std::cout << "SlicerIGT PivotCalibration 81d44301 (2024: skips samples marked invalid)" << std::endl;
#else
  std::cout << "SlicerIGT PivotCalibration f6fb06d2 (Slicer 5.2 era: reads no validity)" << std::endl;
#endif
  vtkNew<vtkMRMLScene> scene;
  vtkNew<vtkSlicerNIRTrackerLogic> logic;
  logic->SetMRMLScene(scene);
  vtkNew<vtkSlicerPivotCalibrationLogic> pivot;
  pivot->SetMRMLScene(scene);
  NIR_CHECK(nirtest::StartSimulator(logic, nirtest::PivotLeavingViewScene()));

  Samples samples;
  NIR_CHECK(nirtest::PumpWhile(logic, 60.0, [&] {
    samples.Tool = logic->GetToolTransformNode("ToolA");
    return samples.Tool == nullptr;
  }));
  vtkNew<vtkCallbackCommand> onAdded;
  onAdded->SetCallback(OnSampleAdded);
  onAdded->SetClientData(&samples);
  pivot->AddObserver(vtkSlicerPivotCalibrationLogic::PivotInputTransformAdded, onAdded);
  pivot->SetAndObserveTransformNode(samples.Tool);
  pivot->ClearToolToReferenceMatrices();
  pivot->SetRecordingState(true);

  // Record until the tool has left the view and pivoted again for a while. Samples are taken inside
  // UpdateTransformNodes, before each call below sees the node.
  int takenAtLeaving = -1, takenAtLastAway = -1, takenWhenBack = -1, pumpsWhileAway = 0;
  const bool done = nirtest::PumpWhile(logic, 120.0, [&] {
    const bool valid = nirtest::Attribute(samples.Tool, "OpenIGTLink.TransformValid") == "1";
    if (!valid && samples.Taken > 0 && nirtest::Attribute(samples.Tool, "TransformStatus") == "OUT_OF_VIEW")
    {
      if (takenAtLeaving < 0)
      {
        takenAtLeaving = samples.Taken;
      }
      takenAtLastAway = samples.Taken;
      ++pumpsWhileAway;
    }
    if (valid && takenAtLeaving >= 0 && takenWhenBack < 0)
    {
      takenWhenBack = samples.Taken;
    }
    return !(takenWhenBack >= 0 && samples.Taken >= takenWhenBack + 60);
  });
  pivot->SetRecordingState(false);
  logic->StopTracking();
  std::cout << "samples taken: " << takenAtLeaving << " before the tool left the view, "
            << takenAtLastAway - takenAtLeaving << " while it was away (" << pumpsWhileAway
            << " updates of the module saw it OUT_OF_VIEW), " << samples.Taken - takenAtLastAway
            << " after it came back; " << samples.TakenWhileInvalid << " while the node was not valid" << std::endl;
  NIR_CHECK(done);
  NIR_CHECK(takenAtLeaving >= 20);
  NIR_CHECK(pumpsWhileAway >= 20);
  NIR_CHECK(takenAtLastAway == takenAtLeaving);
  NIR_CHECK(samples.TakenWhileInvalid == 0);

  NIR_CHECK(pivot->ComputePivotCalibration());
  vtkNew<vtkMatrix4x4> tipToTool;
  pivot->GetToolTipToToolTranslation(tipToTool);
  double error = 0.0;
  for (int i = 0; i < 3; ++i)
  {
    error += std::pow(tipToTool->GetElement(i, 3) - nirtest::kToolATip[i], 2);
  }
  error = std::sqrt(error);
  std::cout << "pivot calibration: " << pivot->GetPivotNumberOfPoses() << " poses, tip ("
            << tipToTool->GetElement(0, 3) << ", " << tipToTool->GetElement(1, 3) << ", "
            << tipToTool->GetElement(2, 3) << ") mm, truth (" << nirtest::kToolATip[0] << ", "
            << nirtest::kToolATip[1] << ", " << nirtest::kToolATip[2] << "), error " << error
            << " mm, RMSE " << pivot->GetPivotRMSE() << " mm" << std::endl;
  // The tracker's tip error over a pivot is a few tenths of a millimetre (docs/results/accuracy.md).
  NIR_CHECK(error < 1.0);
  return EXIT_SUCCESS;
}
