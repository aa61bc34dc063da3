/*==============================================================================

  NIRTracker: near-infrared stereo optical tracker, Slicer loadable module.

  The logic owns a tracking pipeline (nir::Pipeline: capture -> detection -> recognition -> pose, on
  its own threads), an optional OpenIGTLink server (nir::OpenIGTLinkServer, PLUS conventions), and a
  lock-guarded latest-pose buffer (nir::LatestPoseBuffer) that the pipeline thread fills. MRML is
  touched only by UpdateTransformNodes(), which the module calls from a QTimer on the main thread.

==============================================================================*/

#ifndef __vtkSlicerNIRTrackerLogic_h
#define __vtkSlicerNIRTrackerLogic_h

// Slicer includes
#include "vtkSlicerModuleLogic.h"

// STD includes
#include <memory>
#include <string>
#include <vector>

#include "Capture/capture_options.h"

#include "vtkSlicerNIRTrackerModuleLogicExport.h"

class vtkMRMLLinearTransformNode;

namespace nir {
class LatestPoseBuffer;
struct PoseSnapshot;
}

/// \ingroup Slicer_QtModules_NIRTracker
class VTK_SLICER_NIRTRACKER_MODULE_LOGIC_EXPORT vtkSlicerNIRTrackerLogic : public vtkSlicerModuleLogic
{
public:
  static vtkSlicerNIRTrackerLogic* New();
  vtkTypeMacro(vtkSlicerNIRTrackerLogic, vtkSlicerModuleLogic);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// What to track and where the frames come from: the fields of nir::RunRequest
  /// (Logic/Session/run_setup.h), whose defaults and refusals apply unchanged.
  struct TrackerSettings
  {
    std::string RigFile;                 ///< rig.yml; empty: the sequence's rig.yml (required for cameras)
    std::vector<std::string> ToolFiles;  ///< tool files or folders; empty: the source's own tools
    std::string InputSequence;           ///< replay this sequence folder, or ...
    std::string LeftCamera, RightCamera; ///< ... two Aravis cameras (id, serial or address), or ...
    std::string SceneFile;               ///< ... neither: the simulated scene (empty: the built-in one)
    double ReplayRateHz = 60.0;
    bool Loop = true;
    std::string ReferenceTool;           ///< poses as <Tool>To<Reference>; empty: <Tool>ToTracker
    int OpenIGTLinkPort = -1;            ///< >= 0: also serve OpenIGTLink on 127.0.0.1 (0: any port)
    nir::CaptureOptions Capture;         ///< cameras: pixel format, exposure, gain, rate, trigger, give-up (docs/hardware.md)
  };

  /// Starts the pipeline (stopping a running one). Returns false and sets \a error (one line) when
  /// the rig, tools or source cannot be opened. Main thread.
  bool StartTracking(const TrackerSettings& settings, std::string& error);
  void StopTracking();
  bool IsTracking() const;
  /// The pipeline's failure (e.g. a camera lost), empty while it runs.
  std::string GetTrackingError() const;
  int GetOpenIGTLinkPort() const;  ///< bound port, -1 when not serving
  /// Cameras: which camera is streaming, lost (and being reopened) or stalled, and every loss
  /// counted (nir::CaptureHealthSnapshot::StatusText); empty for other sources. Any thread.
  std::string GetCameraStatus() const;

  /// Configured tool names, in configuration order.
  std::vector<std::string> GetToolNames() const;
  /// "<Tool>ToTracker" (or "<Tool>To<Reference>").
  std::string GetToolTransformName(const std::string& tool) const;

  /// Filled by the pipeline thread; read by widgets on the main thread. Never null.
  nir::LatestPoseBuffer* GetPoseBuffer();

  /// Main thread (module timer): copies the newest pose of every tool into its transform node
  /// (created on first use) and sets the node attribute "TransformValid" to "true" or "false". An
  /// invalid (not visible, stale, or pipeline failed) tool keeps its last matrix but is marked
  /// invalid. Returns the number of valid tools.
  int UpdateTransformNodes();
  /// The same from a given snapshot (what UpdateTransformNodes reads from the buffer).
  int ApplySnapshot(const nir::PoseSnapshot& snapshot);

  /// Writes a pivot calibration result: "<Tool>TipTo<Tool>" holds the translation tip_in_tool and is
  /// placed under the tool's transform node, so that its origin follows the tip.
  vtkMRMLLinearTransformNode* SetToolTip(const std::string& tool, double x, double y, double z);

  vtkMRMLLinearTransformNode* GetToolTransformNode(const std::string& tool);

protected:
  vtkSlicerNIRTrackerLogic();
  ~vtkSlicerNIRTrackerLogic() override;

  void SetMRMLSceneInternal(vtkMRMLScene* newScene) override;
  /// Register MRML Node classes to Scene. Gets called automatically when the MRMLScene is attached to this logic class.
  void RegisterNodes() override;
  void UpdateFromMRMLScene() override;
  void OnMRMLSceneNodeAdded(vtkMRMLNode* node) override;
  void OnMRMLSceneNodeRemoved(vtkMRMLNode* node) override;

private:
  vtkMRMLLinearTransformNode* GetOrAddTransformNode(const std::string& name);

  struct Internal;
  std::unique_ptr<Internal> Internals;

  vtkSlicerNIRTrackerLogic(const vtkSlicerNIRTrackerLogic&); // Not implemented
  void operator=(const vtkSlicerNIRTrackerLogic&);           // Not implemented
};

#endif
