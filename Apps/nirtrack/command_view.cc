// nirtrack view [--simulate | --input SEQ | --cameras L,R] [--rig F] [--tools F...] [--snapshot out.png]
// The tracked scene in 3D (VTK), in the tracker (left camera) frame, millimetres: a sphere per
// triangulated marker (tool colour; stray markers grey), axes per visible tool, its tip, and both
// camera frusta (pinhole back-projection of the image corners, Hartley & Zisserman 6.1). With
// --snapshot it renders one tracked frame offscreen into a PNG and exits; otherwise it opens a window
// fed by the threaded pipeline until closed.
#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <stdexcept>

#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Tracking/frame_processor.h"
#include "command_registry.h"
#include "Session/run_publishers.h"
#include "Session/run_setup.h"

#ifdef NIR_HAVE_VTK
#include <vtkActor.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCommand.h>
#include <vtkLineSource.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkSphereSource.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkWindowToImageFilter.h>

#include "Tracking/latest_frame_buffer.h"
#include "Tracking/pipeline.h"
#endif

#include "capture_flags.h"

namespace {

struct ViewArguments {
  bool simulate = false;
  std::string input;
  std::string cameras;
  std::string rig;
  std::vector<std::string> tools;
  std::string scene;
  std::string snapshot;
  int frame = 0;  // snapshot: which source frame (0-based)
  int width = 1024, height = 768;
  nirtrack::CaptureFlags capture;
};

using ViewSource = nir::RunSetup;

// The same sources as `nirtrack serve` (docs/interfaces.md: "source flags as serve"); a snapshot takes
// frames as fast as they come.
ViewSource MakeViewSource(const ViewArguments& a) {
  nir::RunRequest request;
  request.input = a.input;
  request.cameras = nir::ParseCameraPair(a.cameras);
  request.scene = a.scene;
  request.rig = a.rig;
  request.tools = a.tools;
  const bool rate_given = a.capture.rate_option && a.capture.rate_option->count() > 0;
  request.rate_hz = a.snapshot.empty() ? (rate_given ? a.capture.rate_hz : 60.0) : 0.0;
  request.capture = nirtrack::ToCaptureOptions(a.capture);
  nir::RunSetup setup = nir::OpenRun(request);
  for (const auto& warning : setup.warnings) std::cerr << "nirtrack view: warning: " << warning << "\n";
  return setup;
}

#ifdef NIR_HAVE_VTK

const double kToolColours[][3] = {{0.20, 0.60, 1.00}, {1.00, 0.55, 0.10}, {0.30, 0.85, 0.35},
                                  {0.85, 0.30, 0.85}, {0.95, 0.85, 0.20}};

// A pyramid from the camera centre to its image corners at `depth_mm` (lens distortion ignored).
vtkSmartPointer<vtkActor> FrustumActor(const nir::CameraModel& camera, const Eigen::Isometry3d& tracker_from_camera,
                                       double depth_mm, const double colour[3]) {
  vtkNew<vtkPoints> points;
  const Eigen::Vector3d centre = tracker_from_camera.translation();
  points->InsertNextPoint(centre.data());
  const double w = camera.width() - 0.5, h = camera.height() - 0.5;
  for (const Eigen::Vector2d& pixel : {Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(w, -0.5),
                                       Eigen::Vector2d(w, h), Eigen::Vector2d(-0.5, h)}) {
    const Eigen::Vector2d n = camera.PixelToNormalizedLinear(pixel);
    const Eigen::Vector3d corner = tracker_from_camera * (depth_mm * Eigen::Vector3d(n.x(), n.y(), 1.0));
    points->InsertNextPoint(corner.data());
  }
  vtkNew<vtkCellArray> lines;
  for (vtkIdType i = 1; i <= 4; ++i) {
    const vtkIdType spoke[2] = {0, i};
    lines->InsertNextCell(2, spoke);
    const vtkIdType edge[2] = {i, i % 4 + 1};
    lines->InsertNextCell(2, edge);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetLines(lines);
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(poly);
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(colour[0], colour[1], colour[2]);
  actor->GetProperty()->SetLineWidth(2.0);
  return actor;
}

vtkSmartPointer<vtkActor> SphereActor(const Eigen::Vector3d& centre, double radius, const double colour[3]) {
  vtkNew<vtkSphereSource> sphere;
  sphere->SetCenter(centre.x(), centre.y(), centre.z());
  sphere->SetRadius(radius);
  sphere->SetThetaResolution(24);
  sphere->SetPhiResolution(16);
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputConnection(sphere->GetOutputPort());
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(colour[0], colour[1], colour[2]);
  return actor;
}

vtkSmartPointer<vtkActor> LineActor(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const double colour[3]) {
  vtkNew<vtkLineSource> line;
  line->SetPoint1(a.data());
  line->SetPoint2(b.data());
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputConnection(line->GetOutputPort());
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(colour[0], colour[1], colour[2]);
  actor->GetProperty()->SetLineWidth(3.0);
  return actor;
}

// The scene's fixed part (frusta) and its per-frame part (markers, tools), in one renderer.
class SceneView {
 public:
  SceneView(const nir::StereoRig& rig, std::vector<nir::ToolDefinition> tools)
      : tools_(std::move(tools)) {
    renderer_->SetBackground(0.08, 0.09, 0.11);
    const double grey[3] = {0.75, 0.75, 0.75};
    const double depth = 2000.0;  // beyond the paper's working volume (1.2-2.0 m)
    renderer_->AddActor(FrustumActor(rig.left, Eigen::Isometry3d::Identity(), depth, grey));
    renderer_->AddActor(FrustumActor(rig.right, rig.left_from_right(), depth, grey));
    text_->GetTextProperty()->SetFontSize(16);
    text_->GetTextProperty()->SetColor(1, 1, 1);
    text_->SetDisplayPosition(10, 10);
    renderer_->AddViewProp(text_);
    // Looking over the left camera's shoulder into the working volume (camera frame: y down, z out).
    vtkCamera* camera = renderer_->GetActiveCamera();
    const Eigen::Vector3d baseline_mid = 0.5 * rig.left_from_right().translation();
    camera->SetPosition(baseline_mid.x() - 900.0, baseline_mid.y() - 1200.0, -900.0);
    camera->SetFocalPoint(baseline_mid.x(), baseline_mid.y(), 1500.0);
    camera->SetViewUp(0.0, -1.0, 0.0);
    camera->SetClippingRange(10.0, 10000.0);
  }

  vtkRenderer* renderer() { return renderer_; }

  void Show(const nir::TrackedFrame& frame) {
    for (auto& prop : frame_props_) renderer_->RemoveViewProp(prop);
    frame_props_.clear();
    std::string status = fmt::format("frame {}", frame.frame);
    if (!frame.rig_health.empty()) status += "   rig " + frame.rig_health;
    for (std::size_t t = 0; t < frame.tools.size(); ++t) {
      const nir::ToolPose& pose = frame.tools[t];
      const double* colour = kToolColours[t % 5];
      const nir::ToolDefinition* definition = Definition(pose.name);
      const double radius = 0.5 * (definition ? definition->marker_diameter_mm : 11.5);
      for (const auto& marker : pose.markers)
        if (marker) Add(SphereActor(*marker, radius, colour));
      status += fmt::format("   {} {}", pose.name, pose.visible ? fmt::format("FRE {:.2f} mm", pose.fre_mm)
                                                                  : pose.reason.empty() ? "not visible" : "not valid (rig)");
      if (!pose.visible) continue;
      // Tool axes: x red, y green, z blue, 60 mm.
      const double axis_colours[3][3] = {{1, 0.2, 0.2}, {0.2, 1, 0.2}, {0.3, 0.5, 1}};
      const Eigen::Vector3d origin = pose.tracker_from_tool.translation();
      for (int axis = 0; axis < 3; ++axis)
        Add(LineActor(origin, pose.tracker_from_tool * (60.0 * Eigen::Vector3d::Unit(axis)), axis_colours[axis]));
      if (pose.tip) {
        const double red[3] = {1.0, 0.15, 0.15};
        Add(SphereActor(*pose.tip, 2.5, red));
        Add(LineActor(pose.tracker_from_tool.translation(), *pose.tip, colour));
      }
    }
    const double grey[3] = {0.55, 0.55, 0.55};
    for (const auto& stray : frame.stray_markers) Add(SphereActor(stray, 5.75, grey));
    text_->SetInput(status.c_str());
    if (!framed_) Frame(frame);
  }

 private:
  // Once, on the first frame with markers: look at them from about 0.9 m, above and to the left of
  // the cameras, so that tools fill the view (the user can move the camera afterwards).
  void Frame(const nir::TrackedFrame& frame) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int count = 0;
    for (const auto& pose : frame.tools)
      for (const auto& marker : pose.markers)
        if (marker) {
          sum += *marker;
          ++count;
        }
    for (const auto& stray : frame.stray_markers) {
      sum += stray;
      ++count;
    }
    if (count == 0) return;
    const Eigen::Vector3d centre = sum / count;
    vtkCamera* camera = renderer_->GetActiveCamera();
    camera->SetFocalPoint(centre.data());
    camera->SetPosition(centre.x() - 300.0, centre.y() - 450.0, centre.z() - 650.0);
    camera->SetViewUp(0.0, -1.0, 0.0);
    camera->SetClippingRange(10.0, 10000.0);
    framed_ = true;
  }

  void Add(vtkProp* prop) {
    renderer_->AddViewProp(prop);
    frame_props_.push_back(prop);
  }
  const nir::ToolDefinition* Definition(const std::string& name) const {
    for (const auto& tool : tools_)
      if (tool.name == name) return &tool;
    return nullptr;
  }

  std::vector<nir::ToolDefinition> tools_;
  vtkNew<vtkRenderer> renderer_;
  vtkNew<vtkTextActor> text_;
  std::vector<vtkSmartPointer<vtkProp>> frame_props_;
  bool framed_ = false;
};

int RunSnapshot(const ViewArguments& args, ViewSource& s) {
  nir::FrameProcessor processor(s.rig, s.tools);
  std::optional<nir::StereoFrame> frame;
  for (int i = 0; i <= args.frame; ++i) {
    frame = s.source->Next();
    if (!frame) throw std::runtime_error(fmt::format("the source ended before frame {}", args.frame));
  }
  const nir::TrackedFrame tracked = processor.Process(*frame).tracked;
  SceneView view(s.rig, s.tools);
  view.Show(tracked);
  vtkNew<vtkRenderWindow> window;
  window->SetOffScreenRendering(1);
  window->SetSize(args.width, args.height);
  window->AddRenderer(view.renderer());
  window->Render();
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->ReadFrontBufferOff();
  grab->Update();
  vtkNew<vtkPNGWriter> writer;
  writer->SetFileName(args.snapshot.c_str());
  writer->SetInputConnection(grab->GetOutputPort());
  writer->Write();
  if (writer->GetErrorCode() != 0)
    throw std::runtime_error(args.snapshot + ": cannot write the PNG");
  int visible = 0;
  for (const auto& tool : tracked.tools) visible += tool.visible;
  std::cout << fmt::format("wrote {} ({}x{}): frame {}, {} of {} tools visible\n", args.snapshot, args.width,
                           args.height, tracked.frame, visible, tracked.tools.size());
  return 0;
}

int RunWindow(const ViewArguments& args, ViewSource& s) {
  const std::vector<std::string> names = s.tool_names();
  // Live: the rig is checked against the tracked tools (Tracking/rig_health.h); its state is shown.
  auto processor = s.MakeProcessor();
  processor->SetRigHealthMonitor(std::make_shared<nir::RigHealthMonitor>(s.rig, s.tools));
  nir::Pipeline pipeline(std::move(s.source), nir::MakeFrameFunction(processor), names);
  // Pipeline thread -> GUI thread: the newest tracked frame only.
  nir::LatestFrameBuffer<nir::TrackedFrame> latest;
  nir::RunPublishers publishers;
  publishers.frames = &latest;
  nir::ConnectPublishers(pipeline, publishers);

  SceneView view(s.rig, s.tools);
  vtkNew<vtkRenderWindow> window;
  window->SetSize(args.width, args.height);
  window->SetWindowName("nirtrack view");
  window->AddRenderer(view.renderer());
  vtkNew<vtkRenderWindowInteractor> interactor;
  interactor->SetRenderWindow(window);
  interactor->Initialize();

  struct TimerData {
    nir::LatestFrameBuffer<nir::TrackedFrame>* latest;
    SceneView* view;
    vtkRenderWindow* window;
  } data{&latest, &view, window};
  vtkNew<vtkCallbackCommand> on_timer;
  on_timer->SetClientData(&data);
  on_timer->SetCallback([](vtkObject*, unsigned long, void* client, void*) {
    auto* d = static_cast<TimerData*>(client);
    if (auto frame = d->latest->TakeFor(std::chrono::milliseconds(0))) {
      d->view->Show(*frame);
      d->window->Render();
    }
  });
  interactor->AddObserver(vtkCommand::TimerEvent, on_timer);
  interactor->CreateRepeatingTimer(15);
  pipeline.Start();
  window->Render();
  interactor->Start();
  pipeline.Stop();
  latest.Close();
  if (auto error = pipeline.error()) throw std::runtime_error(*error);
  return 0;
}

#endif  // NIR_HAVE_VTK

int RunView(const ViewArguments& args) {
#ifdef NIR_HAVE_VTK
  if (args.width < 16 || args.height < 16) throw std::invalid_argument("--size must be at least 16x16");
  ViewSource source = MakeViewSource(args);
  return args.snapshot.empty() ? RunWindow(args, source) : RunSnapshot(args, source);
#else
  (void)args;
  throw std::runtime_error("this nirtrack was built without VTK (libvtk9-dev): no 3D view");
#endif
}

}  // namespace

NIR_REGISTER_COMMAND(view, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<ViewArguments>();
  app.description(
      "Show the tracked scene in 3D (markers, tool axes and tips, camera frusta). --snapshot renders one "
      "frame offscreen into a PNG and exits.");
  auto* sources = app.add_option_group("source", "At most one; default: the built-in simulated scene");
  sources->add_flag("--simulate", args->simulate, "The simulated scene (the default)");
  sources->add_option("--input", args->input, "A sequence folder (left/, right/)");
  sources->add_option("--cameras", args->cameras, "Two Aravis cameras: LEFT_ID,RIGHT_ID");
  sources->require_option(0, 1);
  app.add_option("--scene", args->scene, "Simulated scene JSON (default: built-in scene)");
  app.add_option("--rig", args->rig, "Stereo rig file (default: SEQ/rig.yml)");
  app.add_option("--tools", args->tools, "Tool definition files or folders");
  nirtrack::AddCaptureFlags(app, args->capture,
                            "Frames per second of the simulated scene or replay (default 60), or of the cameras "
                            "(default: theirs)",
                            0.0);
  app.add_option("--snapshot", args->snapshot, "Render one frame offscreen into this PNG and exit");
  app.add_option("--frame", args->frame, "With --snapshot: the source frame to render (0-based)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--width", args->width, "Image / window width in pixels")->capture_default_str();
  app.add_option("--height", args->height, "Image / window height in pixels")->capture_default_str();
  return [args] { return RunView(*args); };
});
