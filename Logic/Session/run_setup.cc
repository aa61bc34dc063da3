#include "Session/run_setup.h"

#include <fmt/format.h>

#include <stdexcept>

#include "Capture/sequence_source.h"
#include "Sequence/sequence_folder.h"
#include "Simulation/scene.h"
#include "Simulation/simulated_source.h"
#include "Tracking/serve_config.h"
#ifdef NIR_HAVE_ARAVIS
#include "Capture/aravis_stereo_source.h"
#endif

namespace nir {

std::vector<std::string> RunSetup::tool_names() const {
  std::vector<std::string> names;
  for (const auto& tool : tools) names.push_back(tool.name);
  return names;
}

std::shared_ptr<FrameProcessor> RunSetup::MakeProcessor() const {
  return std::make_shared<FrameProcessor>(rig, tools, processor);
}

std::vector<std::string> ParseCameraPair(const std::string& cameras) {
  if (cameras.empty()) return {};
  const auto comma = cameras.find(',');
  if (comma == std::string::npos || comma == 0 || comma + 1 == cameras.size() ||
      cameras.find(',', comma + 1) != std::string::npos) {
    throw std::invalid_argument("--cameras takes LEFT_ID,RIGHT_ID (two camera ids separated by a comma), got '" +
                                cameras + "'");
  }
  return {cameras.substr(0, comma), cameras.substr(comma + 1)};
}

StereoRig ResolveSequenceRig(const std::string& rig_file, const SequenceReader& reader) {
  if (!rig_file.empty()) return LoadRig(rig_file);
  if (reader.has_rig()) return reader.LoadRig();
  throw std::invalid_argument(reader.folder() + " has no rig.yml: give the rig with --rig F");
}

std::vector<ToolDefinition> ResolveSequenceTools(const std::vector<std::string>& tool_files,
                                                 const SequenceReader& reader) {
  std::vector<ToolDefinition> tools;
  if (!tool_files.empty()) tools = LoadToolDefinitions(tool_files);
  else if (reader.has_tools()) tools = reader.LoadTools();
  else throw std::invalid_argument(reader.folder() + " has no tools/: give tool definitions with --tools");
  if (tools.empty()) throw std::invalid_argument("no tool definitions found in --tools");
  return tools;
}

FrameProcessorOptions MakeProcessorOptions(const std::string& detector, const std::string& recognizer,
                                           const std::string& pose_method, double max_tip_error_mm,
                                           double marker_allowance_mm, const std::string& reference_tool) {
  FrameProcessorOptions options;
  options.detector = detector;
  options.recognizer = recognizer;
  options.pose.method = PoseMethodFromString(pose_method);
  options.pose.max_tip_error_mm = max_tip_error_mm;
  options.pose.marker_model_sigma_mm = marker_allowance_mm;
  if (!reference_tool.empty()) options.pose.reference_tool = reference_tool;
  return options;
}

CaptureOptions CaptureOptionsFromServeConfig(const ServeConfig& config) {
  CaptureOptions capture;
  capture.pixel_format = config.pixel_format;
  if (config.rate_given) capture.frame_rate_hz = config.rate;
  if (config.exposure > 0.0) capture.exposure_us = config.exposure;
  if (config.gain >= 0.0) capture.gain = config.gain;
  capture.trigger = TriggerModeFromString(config.trigger);
  capture.trigger_source = config.trigger_source;
  capture.give_up_after_s = config.give_up_after;
  return capture;
}

RunRequest RunRequestFromServeConfig(const ServeConfig& config) {
  RunRequest request;
  request.input = config.input;
  request.cameras = config.cameras;
  request.scene = config.scene;
  request.rig = config.rig;
  request.tools = config.tools;
  request.rate_hz = config.rate;
  request.loop = config.loop;
  request.preload = config.preload;
  request.seed = config.seed;
  request.capture = CaptureOptionsFromServeConfig(config);
  request.processor = MakeProcessorOptions(config.detector, config.recognizer, config.pose_method,
                                           config.max_tip_error, config.marker_allowance, config.reference);
  request.processor.full_search_every = config.full_search_every;
  request.processor.windowed_detection = !config.whole_image;
  return request;
}

#ifdef NIR_HAVE_ARAVIS
namespace {
// A rig calibrated for other cameras, or at another image size, would give wrong poses: refuse it.
void CheckCamerasAgainstRig(const AravisStereoSource& source, const StereoRig& rig, const std::string& rig_file) {
  const AravisCamera* cameras[2] = {source.left(), source.right()};
  const CameraModel* models[2] = {&rig.left, &rig.right};
  const char* sides[2] = {"left", "right"};
  for (int i = 0; i < 2; ++i)
    if (cameras[i]->width() != models[i]->width() || cameras[i]->height() != models[i]->height())
      throw SourceError(fmt::format("{} camera {} delivers {}x{} images but {} was calibrated at {}x{}", sides[i],
                                    cameras[i]->info().serial, cameras[i]->width(), cameras[i]->height(), rig_file,
                                    models[i]->width(), models[i]->height()));
  if (rig.camera_serials.size() == 2) {
    const std::string left = cameras[0]->info().serial, right = cameras[1]->info().serial;
    if (rig.camera_serials[0] == right && rig.camera_serials[1] == left)
      throw SourceError(fmt::format("cameras swapped: {} was calibrated with left {} and right {}; give --cameras {},{}",
                                    rig_file, rig.camera_serials[0], rig.camera_serials[1], right, left));
    if (rig.camera_serials[0] != left || rig.camera_serials[1] != right)
      throw SourceError(fmt::format("{} was calibrated for cameras {},{}, not {},{}", rig_file, rig.camera_serials[0],
                                    rig.camera_serials[1], left, right));
  }
}
}  // namespace
#endif

RunSetup OpenRun(const RunRequest& r) {
  if (!r.input.empty() && !r.cameras.empty())
    throw std::invalid_argument("give one source: a sequence (--input) or cameras (--cameras), not both");
  RunSetup s;
  s.processor = r.processor;
  if (!r.input.empty()) {
    if (!r.scene.empty()) throw std::invalid_argument("--scene applies to the simulated scene only, not to --input");
    SequenceSourceOptions options;
    options.rate_hz = r.rate_hz;
    options.loop = r.loop;
    options.preload = r.preload;
    auto source = std::make_unique<SequenceSource>(r.input, options);
    s.rig = ResolveSequenceRig(r.rig, source->reader());
    s.tools = ResolveSequenceTools(r.tools, source->reader());
    s.source = std::move(source);
  } else if (!r.cameras.empty()) {
    if (r.cameras.size() != 2) throw std::invalid_argument("--cameras takes LEFT_ID,RIGHT_ID");
    if (!r.scene.empty()) throw std::invalid_argument("--scene applies to the simulated scene only, not to --cameras");
#ifdef NIR_HAVE_ARAVIS
    if (r.rig.empty()) throw std::invalid_argument("--cameras needs the calibrated rig: give it with --rig F");
    s.rig = LoadRig(r.rig);
    s.tools = LoadToolDefinitions(r.tools.empty() ? std::vector<std::string>{std::string(NIR_RESOURCES_DIR) + "/Tools"}
                                                  : r.tools);
    AravisStereoOptions options;
    try {
      options = MakeAravisStereoOptions(r.capture);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("capture options: ") + e.what());
    }
    auto source = std::make_unique<AravisStereoSource>(r.cameras[0], r.cameras[1], options);
    CheckCamerasAgainstRig(*source, s.rig, r.rig);
    for (const auto* camera : {source->left(), source->right()})
      for (const auto& w : camera->warnings()) s.warnings.push_back(w);
    s.capture_settings = source->settings_report();
    s.capture_health = source->health();
    s.source = std::move(source);
#else
    throw std::runtime_error(
        "--cameras: this build has no Aravis camera capture (aravis-0.8 was not found at build time); "
        "install it (scripts/install-deps.sh) and rebuild");
#endif
  } else {
    if (!r.rig.empty()) {
      throw std::invalid_argument("--rig does not apply to the simulated scene (its rig is the scene's; use --scene)");
    }
    Scene scene = r.scene.empty() ? DefaultScene() : LoadScene(r.scene);
    if (r.seed) scene.seed = *r.seed;
    s.rig = scene.rig;
    if (!r.tools.empty()) {
      s.tools = LoadToolDefinitions(r.tools);
    } else {
      for (const auto& tool : scene.tools) s.tools.push_back(tool.definition);
    }
    SimulatedSourceOptions options;
    options.rate_hz = r.rate_hz;
    options.frames = 0;  // endless: the scene's motion continues
    s.source = std::make_unique<SimulatedSource>(std::move(scene), options);
  }
  if (s.tools.empty()) throw std::invalid_argument("no tool definitions to track");
  return s;
}

}  // namespace nir
