#include "frame_source_setup.h"

#include <stdexcept>

#include "Capture/sequence_source.h"
#include "Simulation/scene.h"
#include "Simulation/simulated_source.h"
#ifdef NIR_HAVE_ARAVIS
#include "Capture/aravis_stereo_source.h"
#endif

namespace nir::app {

FrameSourceSetup MakeFrameSource(const FrameSourceRequest& r) {
  FrameSourceSetup s;
  if (!r.input.empty()) {
    SequenceSourceOptions options;
    options.rate_hz = r.rate_hz;
    options.loop = r.loop;
    auto source = std::make_unique<SequenceSource>(r.input, options);
    const auto& reader = source->reader();
    if (!r.rig.empty()) s.rig = LoadRig(r.rig);
    else if (reader.has_rig()) s.rig = reader.LoadRig();
    else throw std::invalid_argument(r.input + " has no rig.yml: give the rig with --rig F");
    if (!r.tools.empty()) s.tools = LoadToolDefinitions(r.tools);
    else if (reader.has_tools()) s.tools = reader.LoadTools();
    else throw std::invalid_argument(r.input + " has no tools/: give tool definitions with --tools");
    s.source = std::move(source);
  } else if (!r.cameras.empty()) {
#ifdef NIR_HAVE_ARAVIS
    if (r.cameras.size() != 2) throw std::invalid_argument("--cameras takes LEFT_ID,RIGHT_ID");
    if (r.rig.empty()) throw std::invalid_argument("--cameras needs the calibrated rig: give it with --rig F");
    s.rig = LoadRig(r.rig);
    s.tools = LoadToolDefinitions(r.tools.empty() ? std::vector<std::string>{std::string(NIR_RESOURCES_DIR) + "/Tools"}
                                                  : r.tools);
    AravisStereoOptions options;
    if (r.rate_hz > 0.0) options.camera.frame_rate_hz = r.rate_hz;
    s.source = std::make_unique<AravisStereoSource>(r.cameras[0], r.cameras[1], options);
#else
    throw std::runtime_error(
        "--cameras: this nirtrack was built without Aravis camera capture (aravis-0.8 was not found at "
        "build time); install it (scripts/install-deps.sh) and rebuild");
#endif
  } else {
    Scene scene = r.scene.empty() ? DefaultScene() : LoadScene(r.scene);
    if (r.seed) scene.seed = *r.seed;
    if (!r.rig.empty()) {
      throw std::invalid_argument("--rig does not apply to the simulated scene (its rig is the scene's; use --scene)");
    }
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

}  // namespace nir::app
