// Rendering speed of the simulated rig: stereo frames per second on one core at 1280x1024 with three
// tools (18 markers), two loose spheres and a glint, noise on. Target (issue 3): >= 100 frames/s.
#include <benchmark/benchmark.h>

#include <nlohmann/json.hpp>

#include "Simulation/stereo_simulator.h"

namespace {

nir::Scene ThreeToolScene() {
  return nir::ParseScene(nlohmann::json::parse(R"({
    "tools": [
      {"definition": "ToolA", "motion": {"type": "smooth_random", "centre": [215, 0, 1400],
        "extent": [250, 200, 300], "max_angle_deg": 25, "period_s": 4}},
      {"definition": "ToolB", "motion": {"type": "smooth_random", "centre": [100, -150, 1500],
        "extent": [60, 60, 60], "max_angle_deg": 15, "period_s": 6}},
      {"definition": "ToolC", "motion": {"type": "smooth_random", "centre": [330, 150, 1600],
        "extent": [60, 60, 60], "max_angle_deg": 15, "period_s": 7}}],
    "loose_spheres": [{"position": [380, 170, 1500]}, {"position": [0, 150, 1300]}],
    "glints": [{"tool": "ToolA", "start": [0, 120, -10], "end": [2, 150, -11]}]})"),
                         "", "benchmark");
}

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
