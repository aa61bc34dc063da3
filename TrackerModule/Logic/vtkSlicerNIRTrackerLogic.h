/*==============================================================================

  NIRTracker: near-infrared stereo optical tracker, Slicer loadable module.

  The logic owns a tracking pipeline (nir::Pipeline: capture -> detection -> recognition -> pose, on
  its own threads) set up by nir::OpenRun (Logic/Session/run_setup.h, the same run setup as
  `nirtrack`), and a lock-guarded latest-pose buffer (nir::LatestPoseBuffer) that the pipeline thread
  fills. MRML is touched only on the main thread: UpdateTransformNodes() is called by the module's
  QTimer.

  Nodes are made as SlicerOpenIGTLink's OpenIGTLinkIF makes them from a PlusServer stream, so that a
  script or a SlicerIGT module cannot tell them apart (docs/slicer.md):
    - <Tool>ToTracker (or <Tool>To<Reference>) carries "OpenIGTLink.TransformValid" ("1"/"0"),
      "OpenIGTLink.TransformStatus" and "TransformStatus" (OK, OUT_OF_VIEW, MISSING). OpenIGTLinkIF
      copies every metadata element of a TRANSFORM as "OpenIGTLink.<key>" and every key containing
      "Status" also under its own name (SlicerOpenIGTLink OpenIGTLinkIF/MRML/
      vtkMRMLIGTLConnectorNode.cxx, vtkInternal::ReceiveEvent, "TRANSFORM" branch and "copy metadata
      from igtl message to MRML node"); PlusServer's metadata are TransformStatus and TransformValid.
    - SlicerIGT's Pivot Calibration and Collect Points skip a sample only when
      "OpenIGTLink.TransformValid" exists and is not "1" (SlicerIGT PivotCalibration/Logic/
      vtkSlicerPivotCalibrationLogic.cxx ProcessMRMLEvents, CollectPoints/Logic/
      vtkSlicerCollectPointsLogic.cxx): the attributes are set before the matrix, in one
      StartModify/EndModify, so the TransformModifiedEvent they react to sees the new validity.
    - An invalid tool's matrix is not modified and, once its status is written, it fires no event
      at all: SlicerIGT's Watchdog (Watchdog/MRML/vtkMRMLWatchdogNode.cxx ProcessMRMLEvents) counts
      any ModifiedEvent/TransformModifiedEvent as an update and so sees the tool go stale.
    - <Tool>TipTo<Tool> nodes (from tool definitions with a tip and from accepted pivot results) sit
      under the tool's node and are always valid (status OK), as PlusServer sends them.

==============================================================================*/

#ifndef __vtkSlicerNIRTrackerLogic_h
#define __vtkSlicerNIRTrackerLogic_h

// Slicer includes
#include "vtkSlicerModuleLogic.h"

// STD includes
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "Capture/capture_options.h"

#include "vtkSlicerNIRTrackerModuleLogicExport.h"

class vtkMRMLLinearTransformNode;
class vtkMRMLNode;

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

  /// Node attribute names, as OpenIGTLinkIF writes them (see the file comment).
  static const char* TransformValidAttributeName() { return "OpenIGTLink.TransformValid"; }
  static const char* IGTLTransformStatusAttributeName() { return "OpenIGTLink.TransformStatus"; }
  static const char* TransformStatusAttributeName() { return "TransformStatus"; }
  /// The rig's calibration health on every tool node: UNCHECKED, OK, DEGRADED or BUMPED
  /// (Logic/Tracking/rig_health.h; docs/calibration.md).
  static const char* RigHealthAttributeName() { return "NIRTracker.RigHealth"; }
  /// The refinement of a bumped rig on every tool node: PROPOSED (waiting for ApplyRigRefinement) or
  /// APPLIED (a refined rig is in use); absent before either (and with Refine "off").
  static const char* RigRefinementAttributeName() { return "NIRTracker.RigRefinement"; }
  /// Name of the OpenIGTLinkIF server connector node the module creates (AddOpenIGTLinkServer).
  static const char* ServerConnectorName() { return "NIRTrackerServer"; }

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
    /// >= 0: serve the module's transform nodes through an OpenIGTLinkIF server connector node on
    /// this port (AddOpenIGTLinkServer); the module itself links no OpenIGTLink library.
    int OpenIGTLinkPort = -1;
    nir::CaptureOptions Capture;         ///< cameras: pixel format, exposure, gain, rate, trigger, give-up (docs/hardware.md)
    /// A rig the check finds bumped is refined from the tracked tools (Logic/Tracking/
    /// rig_refinement_control.h, as `nirtrack serve --refine`): "ask" proposes (ApplyRigRefinement
    /// applies), "auto" applies at once, "off" never refines. Anything else: a start error.
    std::string Refine = "ask";
  };

  /// Starts the pipeline (stopping a running one), creates a <Tool>ToTracker node (status MISSING)
  /// for every tracked tool and <Tool>TipTo<Tool> for every tool with a tip. Returns false and sets
  /// \a error (one line) when the rig, tools, source or server cannot be opened. Main thread.
  bool StartTracking(const TrackerSettings& settings, std::string& error);
  void StopTracking();
  bool IsTracking() const;
  /// The pipeline's failure (e.g. a camera lost), empty while it runs.
  std::string GetTrackingError() const;
  /// Port of the OpenIGTLinkIF server connector the last StartTracking asked for, -1 when none.
  int GetOpenIGTLinkPort() const;
  /// Cameras: which camera is streaming, lost (and being reopened) or stalled, and every loss
  /// counted (nir::CaptureHealthSnapshot::StatusText); empty for other sources. Any thread.
  std::string GetCameraStatus() const;
  /// The rig's calibration health, one line (nir::RigHealthSnapshot::StatusText); empty when not
  /// tracking. Any thread.
  std::string GetRigHealth() const;
  /// True while the rig is BUMPED and not accepted: no tool is valid. Any thread.
  bool IsRigBumped() const;
  /// The user accepts the rig as it is after it was found BUMPED: tools are valid again (where their
  /// own pose checks pass). False, with the reason in `why`, when there is nothing to accept (the rig
  /// still being checked, OK or DEGRADED, already accepted, or not tracking).
  bool AcceptRig(std::string* why = nullptr);
  /// The pending refinement's expected effect (nir::RigRefinementResult::Summary); empty when none.
  std::string GetRigRefinementProposal() const;
  /// The refinement's latest news, one line: applied (where written), or why nothing is proposed yet;
  /// empty before any. Main thread.
  std::string GetRigRefinementStatus() const;
  /// Applies the pending refinement: the new rig is written to a new file beside the rig file tracking
  /// was started with (the old one is kept); a rig with no file of its own (a simulated scene's, a
  /// sequence's rig.yml) to rig-refined-<UTC time>.yml in the current folder, as `nirtrack serve`
  /// does. The rig check starts again (UNCHECKED). \a message says where it was written, or why
  /// nothing was applied (false). Main thread.
  bool ApplyRigRefinement(std::string* message = nullptr);

  /// "New tool": while tracking, the markers no tracked tool explains are collected, frame by frame,
  /// while the user shows the new tool to the cameras, moving and turning it
  /// (Logic/Calibration/tool_learning_session.h; docs/tools.md). Main thread.
  struct ToolLearningStatus
  {
    bool Active = false;        ///< collecting
    bool Done = false;          ///< the target uncertainty is reached with enough views and rotation
    int Frames = 0;             ///< frames kept
    int MarkersSeen = 0;        ///< unexplained markers in the last frame kept
    int MarkerCount = 0;        ///< the usual count, 0 before any
    int Views = 0;              ///< frames used in the fit
    double RotationDeg = 0.0;   ///< largest rotation of a view from the first
    double UncertaintyMm = 0.0; ///< the largest marker uncertainty; 0 before a fit
  };
  /// Starts collecting afresh; false with \a error when not tracking.
  bool StartLearningTool(std::string& error);
  void CancelLearningTool();
  ToolLearningStatus GetToolLearningStatus() const;
  /// Learns the tool shown, named after the file (its stem), writes its tool file to \a path and says in
  /// \a message what was written and whether it can be told apart from the tracked tools. False, with
  /// the reason in \a message, when it cannot be learned (too few markers, not rigid, too little
  /// rotation) or written. Collecting stops either way.
  bool SaveLearnedTool(const std::string& path, std::string& message);

  /// Configured tool names, in configuration order.
  std::vector<std::string> GetToolNames() const;
  /// "<Tool>ToTracker" (or "<Tool>To<Reference>").
  std::string GetToolTransformName(const std::string& tool) const;
  /// "<Tool>TipTo<Tool>".
  static std::string GetToolTipTransformName(const std::string& tool);

  /// Filled by the pipeline thread; read by widgets on the main thread. Never null.
  nir::LatestPoseBuffer* GetPoseBuffer();

  /// Main thread (module timer): takes the rig refinement's news ("auto" applies a refinement here),
  /// then writes the newest pose of every tool into its transform node (created on first use) with
  /// the attributes above. Returns the number of valid tools.
  int UpdateTransformNodes();
  /// The same from a given snapshot (what UpdateTransformNodes reads from the buffer).
  int ApplySnapshot(const nir::PoseSnapshot& snapshot);

  /// One row of the module's tool table.
  struct ToolStatus
  {
    std::string Name;
    std::string Status;          ///< OK, OUT_OF_VIEW or MISSING (as the node's TransformStatus)
    bool Visible = false;        ///< valid: visible and fresh
    double FreMm = 0.0;          ///< of the last visible pose
    double TipErrorMm = 0.0;     ///< predicted tip error of the last visible pose; 0 unknown
    int MarkersSeen = 0;         ///< markers located in the last report
    int MarkersTotal = 0;
    double VisibleRateHz = 0.0;
    std::string Reason;          ///< why not visible; empty when visible
  };
  /// The tool table from a snapshot (or from the buffer).
  std::vector<ToolStatus> GetToolStatus(const nir::PoseSnapshot& snapshot) const;
  std::vector<ToolStatus> GetToolStatus() const;

  /// Frame rate and latency of the running pipeline, over the window since the last call.
  struct RunStatus
  {
    double CaptureFps = 0.0, ProcessedFps = 0.0;
    double LatencyP50Ms = 0.0, LatencyP99Ms = 0.0;  ///< frame available -> pose published
    unsigned long long FramesDropped = 0;
  };
  RunStatus TakeRunStatus();

  /// A pivot result: "<Tool>TipTo<Tool>" holds the translation tip_in_tool (mm) and is placed under
  /// the tool's transform node, so that its origin follows the tip. Always valid.
  vtkMRMLLinearTransformNode* SetToolTip(const std::string& tool, double x, double y, double z);
  /// The same from a full rigid tool_from_tip (row-major 4x4; e.g. a tip frame oriented along the
  /// shaft). Refused (null, \a error set) for a bad tool name, a non-finite or non-rigid matrix.
  vtkMRMLLinearTransformNode* SetToolTipTransform(const std::string& tool,
                                                  const std::array<double, 16>& toolFromTipRowMajor,
                                                  std::string* error = nullptr);
  /// Writes the tip of <Tool>TipTo<Tool> into the tool's definition file (tip = its translation).
  bool SaveToolTipToFile(const std::string& tool, std::string& error);

  /// Inside Slicer: an OpenIGTLinkIF server connector node (SlicerOpenIGTLink's
  /// vtkMRMLIGTLConnectorNode, created from the scene's registered class by its XML tag, never
  /// linked) on \a port, persistent and active, sending the module's transform nodes (its
  /// "outgoing" node references). Null with \a error when OpenIGTLinkIF is not loaded.
  vtkMRMLNode* AddOpenIGTLinkServer(int port, std::string& error);

  vtkMRMLLinearTransformNode* GetToolTransformNode(const std::string& tool);
  vtkMRMLLinearTransformNode* GetToolTipTransformNode(const std::string& tool);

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
  void AddOutgoingNodes();

  struct Internal;
  std::unique_ptr<Internal> Internals;

  vtkSlicerNIRTrackerLogic(const vtkSlicerNIRTrackerLogic&); // Not implemented
  void operator=(const vtkSlicerNIRTrackerLogic&);           // Not implemented
};

#endif
