// Rendering speed of the simulated rig: stereo frames per second on one core at 1280x1024 with three
// tools (18 markers), two loose spheres and a glint, noise on. Target: >= 100 frames/s.
#include <benchmark/benchmark.h>


#include "Simulation/stereo_simulator.h"

namespace {

// The scene `nirtrack bench` uses: the paper's three tools, 4 loose spheres, glints.
nir::Scene ThreeToolScene() { return nir::LoadScene(NIR_RESOURCES_DIR "/Scenes/bench.json"); }

void BM_StereoFrame1280x1024ThreeTools(benchmark::State& state) {
  nir::StereoSimulator simulator(ThreeToolScene());
  for (int i = 0; i < 30; ++i) simulator.Render(i);  // warm the lens-ray cache
  std::int64_t index = 30;
  for (auto _ : state) benchmark::DoNotOptimize(simulator.Render(index++));
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_StereoFrame1280x1024ThreeTools)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_StereoFrameColdCache(benchmark::State& state) {
  for (auto _ : state) {
    nir::StereoSimulator simulator(ThreeToolScene());
    benchmark::DoNotOptimize(simulator.Render(0));
  }
}
BENCHMARK(BM_StereoFrameColdCache)->Unit(benchmark::kMillisecond);

}  // namespace
