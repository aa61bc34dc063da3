/*==============================================================================

  NIRTracker: SlicerIGT's real Watchdog (vtkMRMLWatchdogNode, vtkSlicerWatchdogLogic) watching the
  module's tool node while the simulator hides the tool for a second (Data/pivot_leaving_view.json).
  Watchdog counts every ModifiedEvent and TransformModifiedEvent of a watched node as an update
  (Watchdog/MRML/vtkMRMLWatchdogNode.cxx, ProcessMRMLEvents) and flags it once no update came for
  its tolerance; the Watchdog module's timer calls vtkSlicerWatchdogLogic::UpdateAllWatchdogNodes,
  pumped here. Checked: while the tool is visible the node is up to date, and once the tool has
  been out of view for the tolerance (plus the pump's period) the Watchdog flags it, and keeps it
  flagged until the tool is seen again.

==============================================================================*/

#include "nirSlicerIGTTestSupport.h"

// SlicerIGT includes
#include <vtkMRMLWatchdogNode.h>
#include <vtkSlicerWatchdogLogic.h>

// MRML includes
#include <vtkMRMLScene.h>

// VTK includes
#include <vtkNew.h>

#include <chrono>

int vtkSlicerNIRTrackerWatchdogTest(int vtkNotUsed(argc), char* vtkNotUsed(argv)[])
{
  using Clock = std::chrono::steady_clock;
  // s: the tool is hidden for 1 s; a loaded machine still renders a frame well within this.
  const double tolerance = 0.4;
  const double margin = 0.2;    // s: the pump's period and a late frame
  vtkNew<vtkMRMLScene> scene;
  vtkNew<vtkSlicerWatchdogLogic> watchdogLogic;
  watchdogLogic->SetMRMLScene(scene);  // registers vtkMRMLWatchdogNode
  vtkNew<vtkSlicerNIRTrackerLogic> logic;
  logic->SetMRMLScene(scene);
  NIR_CHECK(nirtest::StartSimulator(logic, nirtest::PivotLeavingViewScene()));

  vtkMRMLLinearTransformNode* tool = nullptr;
  NIR_CHECK(nirtest::PumpWhile(logic, 60.0, [&] {
    tool = logic->GetToolTransformNode("ToolA");
    return tool == nullptr || nirtest::Attribute(tool, "TransformStatus") != "OK";
  }));
  vtkMRMLWatchdogNode* watchdog =
    vtkMRMLWatchdogNode::SafeDownCast(scene->AddNewNodeByClass("vtkMRMLWatchdogNode", "ToolWatchdog"));
  NIR_CHECK(watchdog);
  const int watched = watchdog->AddWatchedNode(tool, "ToolA is not tracked", tolerance);

  // Per pump: is the tool valid, and does the Watchdog say it is up to date.
  int visiblePumps = 0, flaggedWhileVisible = 0, awayPumps = 0, flaggedWhileAway = 0, lateAway = 0;
  double longestUnflaggedAway = 0.0;
  Clock::time_point leftAt;
  bool away = false, cameBack = false;
  const bool done = nirtest::PumpWhile(logic, 120.0, [&] {
    bool becameUpToDate = false, becameOutdated = false;
    watchdogLogic->UpdateAllWatchdogNodes(becameUpToDate, becameOutdated);
    const bool valid = nirtest::Attribute(tool, "OpenIGTLink.TransformValid") == "1";
    const bool upToDate = watchdog->GetWatchedNodeUpToDate(watched);
    if (valid)
    {
      cameBack = cameBack || away;
      away = false;
      ++visiblePumps;
      if (!upToDate && !cameBack)
      {
        ++flaggedWhileVisible;
      }
      return !(cameBack && visiblePumps > 400);
    }
    if (!away)
    {
      away = true;
      leftAt = Clock::now();
    }
    ++awayPumps;
    const double awayFor = std::chrono::duration<double>(Clock::now() - leftAt).count();
    if (!upToDate)
    {
      ++flaggedWhileAway;
    }
    else
    {
      longestUnflaggedAway = std::max(longestUnflaggedAway, awayFor);
      if (awayFor > tolerance + margin)
      {
        ++lateAway;
      }
    }
    return true;
  });
  logic->StopTracking();
  std::cout << "Watchdog (tolerance " << tolerance << " s): " << visiblePumps << " pumps with ToolA visible, "
            << flaggedWhileVisible << " of them flagged before it first left; " << awayPumps
            << " pumps with ToolA out of view, " << flaggedWhileAway << " flagged, " << lateAway
            << " not flagged more than " << margin << " s after the tolerance; flagged after " << longestUnflaggedAway
            << " s out of view" << std::endl;
  NIR_CHECK(done);
  NIR_CHECK(cameBack);
  NIR_CHECK(flaggedWhileVisible == 0);
  NIR_CHECK(awayPumps >= 50);
  NIR_CHECK(flaggedWhileAway > 0);
  NIR_CHECK(lateAway == 0);
  return EXIT_SUCCESS;
}
