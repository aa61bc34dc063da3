// nirtrack bench-rig-health [--frames-after N] [--false-alarm-frames N] [--seed S] [--json | --markdown]:
// how soon a bumped rig is found BUMPED, how many valid poses are more than 1 mm off at the tip until
// then, and how many false alarms unbumped frames give (Testing/rig_health_benchmark.h,
// docs/calibration.md). Synthetic centres at 60 Hz through the paper's rig and tools.
#include <fmt/format.h>

#include <chrono>
#include <iostream>
#include <nlohmann/json.hpp>

#include "Testing/rig_health_benchmark.h"
#include "command_registry.h"

namespace {

struct BenchRigHealthArguments {
  int frames_after = 120;
  std::int64_t false_alarm_frames = 100000;
  std::uint32_t seed = 1;
  bool json = false;
  bool markdown = false;
};

std::string Delay(const nir::BumpTrial& trial) {
  if (trial.detected_frame < 0) return fmt::format("not within {} frames", 120);
  return fmt::format("{} frames ({:.0f} ms)", trial.detected_frame, trial.detected_frame * 1000.0 / 60.0);
}

int RunBenchRigHealth(const BenchRigHealthArguments& args) {
  const auto start = std::chrono::steady_clock::now();
  const std::vector<nir::BumpTrial> trials = nir::RunBumpTrials(args.frames_after, args.seed);
  const nir::FalseAlarmRun alarms = nir::RunFalseAlarms(args.false_alarm_frames, args.seed + 1000);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (args.json) {
    nlohmann::json j;
    for (const auto& t : trials)
      j["bumps"].push_back({{"bump", t.what}, {"tools", t.tools}, {"ok_before_bump", t.ok_before_bump},
                            {"delay_frames", t.detected_frame}, {"valid_after_bump", t.valid_after_bump},
                            {"valid_over_1mm", t.valid_over_1mm}, {"max_valid_tip_error_mm", t.max_valid_tip_error_mm}});
    j["false_alarms"] = {{"frames", alarms.frames}, {"bumped", alarms.bumped},
                         {"degraded_frames", alarms.degraded_frames}, {"held_back_frames", alarms.held_back_frames},
                         {"valid_poses", alarms.valid_poses}, {"max_statistic_sigma", alarms.max_statistic_sigma}};
    j["seconds"] = seconds;
    std::cout << j.dump() << "\n";
    return 0;
  }
  const char* bar = args.markdown ? "|" : " ";
  std::cout << fmt::format("{0} bump of the right camera {0} tools {0} OK before {0} until BUMPED (60 Hz) {0} valid poses until then {0} "
                           "of them > 1 mm at the tip {0} worst valid tip {0}\n", bar);
  if (args.markdown) std::cout << "|---|---|---|---|---|---|---|\n";
  for (const auto& t : trials)
    std::cout << fmt::format("{0} {1} {0} {2} {0} {3} {0} {4} {0} {5} {0} {6} {0} {7:.2f} mm {0}\n", bar, t.what, t.tools,
                             t.ok_before_bump ? "yes" : "no", Delay(t), t.valid_after_bump, t.valid_over_1mm,
                             t.max_valid_tip_error_mm);
  std::cout << fmt::format("\nunbumped: {} frames (three tools, a new pose every frame, 10 % of markers hidden, two glints "
                           "per view, one loose sphere): BUMPED {} times, DEGRADED in {} frames, tools held back by a "
                           "frame's own test in {} frames, {} valid poses, largest statistic {:.2f} sigma\n",
                           alarms.frames, alarms.bumped, alarms.degraded_frames, alarms.held_back_frames,
                           alarms.valid_poses, alarms.max_statistic_sigma);
  std::cout << fmt::format("({:.1f} s)\n", seconds);
  return 0;
}

}  // namespace

nir::app::CommandRegistrar bench_rig_health_registrar("bench-rig-health", [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<BenchRigHealthArguments>();
  app.description(
      "Rig health on synthetic centres at 60 Hz: delay from a bump of the right camera until BUMPED, valid poses "
      "more than 1 mm off until then, and false alarms over unbumped frames (docs/calibration.md)");
  app.add_option("--frames-after", args->frames_after, "Frames to wait for BUMPED after each bump")
      ->capture_default_str()->check(CLI::Range(1, 100000));
  app.add_option("--false-alarm-frames", args->false_alarm_frames, "Unbumped frames")
      ->capture_default_str()->check(CLI::Range(0, 100000000));
  app.add_option("--seed", args->seed, "Random seed")->capture_default_str();
  app.add_flag("--json", args->json, "Print one JSON object");
  app.add_flag("--markdown", args->markdown, "Print markdown tables");
  return [args] { return RunBenchRigHealth(*args); };
});
