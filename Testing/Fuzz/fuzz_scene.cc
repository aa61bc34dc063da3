// Scene files (docs/simulation.md, `nirtrack simulate --scene`): the bytes of one scene .json, with the
// shipped rigs and tools reachable by name. An accepted scene must give finite poses at any frame.
#include "Simulation/scene.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = nir::fuzz::ScratchDir() / "scene.json";
  nir::fuzz::WriteFile(path, data, size);
  nir::Scene scene;
  try {
    scene = nir::LoadScene(path.string());
  } catch (const nir::SceneError&) {
    return 0;
  }
  for (std::int64_t index : {std::int64_t{0}, std::int64_t{7}, scene.frames - 1, scene.frames + 1000}) {
    const nir::SceneState state = nir::SceneStateAt(scene, index);
    for (const auto& pose : state.tracker_from_tool)
      if (!pose.matrix().allFinite()) nir::fuzz::Broken("non-finite tool pose at frame " + std::to_string(index));
    if (state.spheres.size() != state.sphere_tool.size()) nir::fuzz::Broken("sphere bookkeeping");
  }
  return 0;
}
