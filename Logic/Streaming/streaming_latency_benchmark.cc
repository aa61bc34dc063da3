// End-to-end latency of the live tracker: frame available -> TRANSFORM bytes written, at
// 210 Hz with 3 tools and 10 OpenIGTLink clients. Two runs: with the full frame processor (detection,
// recognition, pose on 1280x1024 stereo frames) and with poses precomputed (the transport alone:
// pipeline threads, server queues, sockets). Target: p99 < 2 ms. Figures: docs/streaming.md.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>

#include "Simulation/stereo_simulator.h"
#include "Testing/latency_measurement.h"
#include "Tracking/frame_processor.h"

namespace {

// The scene `nirtrack bench` uses: the paper's three tools, 4 loose spheres, glints.
nir::Scene ThreeToolScene() { return nir::LoadScene(NIR_RESOURCES_DIR "/Scenes/bench.json"); }

struct Fixture {
  std::vector<nir::StereoFrame> frames;
  std::vector<nir::ToolDefinition> tools;
  nir::StereoRig rig;
};

const Fixture& Frames() {
  static const Fixture fixture = [] {
    Fixture f;
    nir::StereoSimulator simulator(ThreeToolScene());
    for (int i = 0; i < 42; ++i) f.frames.push_back(simulator.Render(i).frame);
    for (const auto& t : simulator.scene().tools) f.tools.push_back(t.definition);
    f.rig = simulator.scene().rig;
    return f;
  }();
  return fixture;
}

void Report(benchmark::State& state, const nir::StreamingLatencyResult& r) {
  state.counters["p50_ms"] = r.end_to_end.p50_ms;
  state.counters["p99_ms"] = r.end_to_end.p99_ms;
  state.counters["max_ms"] = r.end_to_end.max_ms;
  state.counters["process_p50_ms"] = r.process.p50_ms;
  state.counters["processed_hz"] = r.processed_rate_hz;
  state.counters["offered_hz"] = r.offered_rate_hz;
  state.counters["dropped"] = static_cast<double>(r.frames_dropped);
  state.counters["client_dropped"] = static_cast<double>(r.client_frames_dropped);
  state.counters["samples"] = static_cast<double>(r.end_to_end.count);
}

void BM_EndToEnd210HzThreeToolsTenClients(benchmark::State& state) {
  const Fixture& f = Frames();
  for (auto _ : state) {
    auto processor = std::make_shared<nir::FrameProcessor>(f.rig, f.tools);
    Report(state, nir::MeasureStreamingLatency(f.frames, nir::MakeFrameFunction(processor), f.tools));
  }
}
BENCHMARK(BM_EndToEnd210HzThreeToolsTenClients)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_TransportOnly210HzThreeToolsTenClients(benchmark::State& state) {
  const Fixture& f = Frames();
  nir::FrameProcessor processor(f.rig, f.tools);
  std::map<std::string, nir::TrackedFrame> tracked;
  for (const auto& frame : f.frames) tracked[frame.name] = processor.Process(frame).tracked;
  for (auto _ : state) {
    auto precomputed = [&tracked](const nir::StereoFrame& frame) {
      nir::TrackedFrame t = tracked.at(frame.name);
      t.timestamp = frame.timestamp();
      return t;
    };
    Report(state, nir::MeasureStreamingLatency(f.frames, nir::MakeFrameFunction(precomputed), f.tools));
  }
}
BENCHMARK(BM_TransportOnly210HzThreeToolsTenClients)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
