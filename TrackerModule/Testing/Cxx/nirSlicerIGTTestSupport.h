/*==============================================================================

  NIRTracker: what the tests of the module's nodes under the real SlicerOpenIGTLink and SlicerIGT
  code share: the module tracking a simulated scene on a scene of its own, pumped the way the
  application's timers pump it (the module's update timer; OpenIGTLinkIF's connector timer and
  Watchdog's timer where a test has them).

==============================================================================*/

#ifndef __nirSlicerIGTTestSupport_h
#define __nirSlicerIGTTestSupport_h

#include "nirMRMLTestSupport.h"
#include "vtkSlicerNIRTrackerLogic.h"

#include <vtkMRMLLinearTransformNode.h>

#include <chrono>
#include <functional>
#include <string>
#include <thread>

#ifndef NIR_MODULE_TEST_DATA_DIR
#define NIR_MODULE_TEST_DATA_DIR "Data"
#endif

namespace nirtest
{

/// ToolA pivots about its tip, leaves both cameras' view from 3.5 s to 4.5 s, pivots again
/// (Data/pivot_leaving_view.json). Its tip in the tool frame is the tool file's.
inline std::string PivotLeavingViewScene()
{
  return std::string(NIR_MODULE_TEST_DATA_DIR) + "/pivot_leaving_view.json";
}

/// ToolA's tip in its own frame (Resources/Tools/ToolA.json), the simulator's truth.
constexpr double kToolATip[3] = { 0.0, 214.14, -13.77 };

/// Calls \a each about every 5 ms, after the module has written the newest poses into its nodes,
/// until it returns false or \a seconds have passed. Returns false on the time-out.
inline bool PumpWhile(vtkSlicerNIRTrackerLogic* logic, double seconds, const std::function<bool()>& each)
{
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end)
  {
    logic->UpdateTransformNodes();
    if (!each())
    {
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

/// Starts the module on the simulator with \a scene; false with the error printed.
inline bool StartSimulator(vtkSlicerNIRTrackerLogic* logic, const std::string& scene, int port = -1)
{
  vtkSlicerNIRTrackerLogic::TrackerSettings settings;
  settings.SceneFile = scene;
  settings.OpenIGTLinkPort = port;
  std::string error;
  if (!logic->StartTracking(settings, error))
  {
    std::cerr << "StartTracking: " << error << std::endl;
    return false;
  }
  return true;
}

} // namespace nirtest

#endif
