#include "Session/run_setup.h"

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

RunRequest RunRequestFromServeConfig(const ServeConfig& config) {
  RunRequest request;
  request.input = config.input;
  request.cameras = config.cameras;
  request.scene = config.scene;
  request.rig = config.rig;
  request.tools = config.tools;
  request.rate_hz = config.rate;
  request.loop = config.loop;
  request.seed = config.seed;
  request.processor = MakeProcessorOptions(config.detector, config.recognizer, config.pose_method,
                                           config.max_tip_error, config.marker_allowance, config.reference);
  return request;
}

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
    if (r.rate_hz > 0.0) options.camera.frame_rate_hz = r.rate_hz;
    s.source = std::make_unique<AravisStereoSource>(r.cameras[0], r.cameras[1], options);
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
