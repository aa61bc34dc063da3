// nirtrack serve [--simulate | --input SEQ | --cameras LEFT_ID,RIGHT_ID] [--rig F] [--tools F...]
//                [--host 127.0.0.1] [--port 18944] [--rate 60] [--config serve.json] [--reference TOOL]
//                [--send-invalid] [--max-clients 32] [--recordings DIR] ...
// The live tracker (docs/interfaces.md, docs/streaming.md): frames from the source go through the
// threaded pipeline (Tracking/pipeline.h) and every tracked frame is published over OpenIGTLink
// (Streaming/openigtlink_server.h) until SIGINT or SIGTERM. Frame timestamps are UTC seconds of the
// capture time. With --recordings, StartRecording / StopRecording commands record into that folder
// (Streaming/live_recorder.h). Prints "listening on HOST:PORT" on
// standard output once bound (so --port 0 can be used by scripts), metrics on standard error.
#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "Geometry/stereo_rig.h"
#include "Geometry/tool_definition.h"
#include "Session/run_publishers.h"
#include "Session/run_setup.h"
#include "Streaming/live_recorder.h"
#include "Streaming/openigtlink_server.h"
#include "Tracking/frame_processor.h"
#include "Tracking/pipeline.h"
#include "Tracking/serve_config.h"
#include "command_registry.h"
#include "serve_refinement.h"

namespace {

std::atomic<int> g_signal{0};
extern "C" void OnSignal(int signal) { g_signal = signal; }

// The command-line value of every option given there, over the config file's values.
struct Binding {
  CLI::Option* option;
  std::function<void(nir::ServeConfig& into, const nir::ServeConfig& from)> copy;
};

struct ServeArguments {
  nir::ServeConfig cli;
  std::string config_file;
  std::string cameras;  // "LEFT,RIGHT"
  std::vector<Binding> bindings;
  CLI::Option* rate_option = nullptr;
};

nir::ServeConfig ResolveConfig(ServeArguments& args) {
  args.cli.cameras = nir::ParseCameraPair(args.cameras);
  nir::ServeConfig config = args.config_file.empty() ? nir::ServeConfig{} : nir::LoadServeConfig(args.config_file);
  if (args.config_file.empty()) {
    config = args.cli;
  } else {
    for (const auto& b : args.bindings)
      if (b.option->count() > 0) b.copy(config, args.cli);
  }
  // A source flag on the command line replaces the file's source.
  if (args.cli.simulate || !args.cli.input.empty() || !args.cli.cameras.empty()) {
    config.simulate = args.cli.simulate;
    config.input = args.cli.input;
    config.cameras = args.cli.cameras;
  }
  if (args.rate_option && args.rate_option->count() > 0) config.rate_given = true;
  nir::ValidateServeConfig(config, args.config_file.empty() ? "" : args.config_file);
  return config;
}

// Opens the source, rig and tools the config names, and logs what the opening warned about.
nir::RunSetup OpenServeRun(const nir::ServeConfig& config) {
  nir::RunSetup setup = nir::OpenRun(nir::RunRequestFromServeConfig(config));
  for (const auto& warning : setup.warnings) spdlog::warn("{}", warning);
  for (const auto& line : setup.capture_settings) spdlog::info("camera settings: {}", line);
  return setup;
}

nir::ServerOptions ServerOptionsFrom(const nir::ServeConfig& config) {
  nir::ServerOptions server_options;
  server_options.host = config.host;
  server_options.port = config.port;
  server_options.client_queue_frames = config.client_queue;
  server_options.keepalive_s = config.keepalive;
  server_options.stale_after_s = config.stale_after;
  server_options.send_invalid = config.send_invalid;
  server_options.max_clients = config.max_clients;
  return server_options;
}

// The recorder StartRecording / StopRecording drive, when the config names a recordings folder.
std::unique_ptr<nir::LiveRecorder> MakeServeRecorder(const nir::ServeConfig& config, const nir::RunSetup& setup,
                                                     nir::OpenIGTLinkServer& server) {
  if (config.recordings.empty()) return nullptr;
  auto recorder = std::make_unique<nir::LiveRecorder>(config.recordings, setup.rig, setup.tools, 64,
                                                      config.reference.empty() ? "Tracker" : config.reference);
  server.SetRecorder(recorder.get());
  return recorder;
}

// Binds the server, says where on standard output, and starts the source once enough clients are
// connected (unless a signal came first).
void StartServing(nir::OpenIGTLinkServer& server, nir::Pipeline& pipeline, const nir::ServeConfig& config,
                  const std::vector<std::string>& tool_names, const std::string& source_description) {
  g_signal = 0;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  server.Start();
  std::cout << "listening on " << server.host() << ":" << server.port() << std::endl;
  std::string names;
  for (const auto& n : server.messages().transform_names()) names += (names.empty() ? "" : ", ") + n;
  spdlog::info("serving {} from {} at {} Hz; transforms: {}", fmt::join(tool_names, ", "), source_description,
               config.rate, names);
  while (g_signal == 0 && server.client_count() < static_cast<std::size_t>(config.wait_clients))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (g_signal == 0) pipeline.Start();
}

// The rig's health into the metrics, and on every change of state a STATUS to every client (code 1 OK
// while the rig is trusted, 13 NOT_READY while UNCHECKED or BUMPED; error name Rig<STATE>) and a log line.
void PublishRigHealth(const nir::RigHealthMonitor& monitor, nir::OpenIGTLinkServer& server,
                      nir::PipelineMetrics& metrics, std::optional<std::uint64_t>& generation) {
  const nir::RigHealthSnapshot health = monitor.Snapshot();
  metrics.SetRigHealth(health);
  if (generation && *generation == health.generation) return;
  generation = health.generation;
  const bool trusted = health.accepted || health.state == nir::RigHealthState::kOk ||
                       health.state == nir::RigHealthState::kDegraded;
  const std::string text = health.StatusText();
  server.BroadcastStatus(trusted ? 1 : 13, text, std::string("Rig") + nir::ToString(health.state));
  if (health.state == nir::RigHealthState::kOk)
    spdlog::info("{}", text);
  else
    spdlog::warn("{}", text);
}

// AcceptRig: the user's word that a rig found BUMPED may be used as it is (docs/calibration.md). PLUS has
// no such command; it is answered in PlusServer's reply forms like the others.
void AddAcceptRigCommand(nir::OpenIGTLinkServer& server, std::shared_ptr<nir::RigHealthMonitor> rig_health) {
  server.AddCommand("AcceptRig", [rig_health](const nir::PlusCommand&) {
    nir::CommandResult result;
    const std::optional<std::string> refused =
        rig_health ? rig_health->AcceptIfBumped() : std::optional<std::string>("the rig check is off (--rig-check off)");
    result.success = !refused;
    if (refused) {
      result.message = "Command failed. See error message.";
      result.error = "AcceptRig: " + *refused;
    } else {
      result.message = "AcceptRig: the rig is accepted as it is; its tools are valid again. " +
                       rig_health->Snapshot().StatusText();
      spdlog::warn("{}", result.message);
    }
    return result;
  });
}

// Camera state goes to clients as it changes (keep-alive STATUS text), not only with the metrics. Back
// after an outage, the rig is checked again before any tool is valid.
void ForwardCaptureHealth(const nir::CaptureHealth& capture_health, nir::PipelineMetrics& metrics,
                          nir::OpenIGTLinkServer& server, std::uint64_t& generation,
                          nir::RigHealthMonitor* rig_health, bool& cameras_streaming) {
  const nir::CaptureHealthSnapshot health = capture_health.Snapshot();
  metrics.SetCaptureHealth(health);
  if (health.generation != generation) {
    generation = health.generation;
    if (rig_health && health.streaming() && !cameras_streaming)
      rig_health->Recheck("a camera reconnected: checking the rig against the tools in view");
    cameras_streaming = health.streaming();
    server.SetStatusText(health.StatusText());
    if (!health.streaming()) spdlog::warn("{}", health.StatusText());
  } else if (!health.streaming()) {
    server.SetStatusText(health.StatusText());  // the outage's duration
  }
}

// Polls until a signal, a pipeline error, or (with exit_at_end) the end of a finite source once its
// frames are sent; prints the metrics every metrics_interval seconds.
void ServeUntilDone(nir::OpenIGTLinkServer& server, nir::Pipeline& pipeline,
                    const nir::CaptureHealth* capture_health, nir::RigHealthMonitor* rig_health,
                    nirtrack::ServeRefinement& refinement, const nir::ServeConfig& config) {
  nir::PipelineMetrics& metrics = pipeline.metrics();
  const auto interval = std::chrono::duration<double>(config.metrics_interval);
  auto next_print = std::chrono::steady_clock::now() + interval;
  bool announced_end = false;
  std::uint64_t capture_generation = 0;
  std::optional<std::uint64_t> rig_generation;
  bool cameras_streaming = true;
  std::optional<std::chrono::steady_clock::time_point> drain_deadline;
  while (g_signal == 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const nir::ServerStats stats = server.stats();
    metrics.SetClientState(stats.clients_connected, stats.frames_dropped);
    const auto now = std::chrono::steady_clock::now();
    if (capture_health)
      ForwardCaptureHealth(*capture_health, metrics, server, capture_generation, rig_health, cameras_streaming);
    refinement.Poll(server);
    if (rig_health) PublishRigHealth(*rig_health, server, metrics, rig_generation);
    if (config.metrics_interval > 0 && now >= next_print) {
      next_print = now + interval;
      const std::string metrics_line = nir::FormatMetricsLine(metrics.TakeWindow());
      spdlog::info("{}", metrics_line);
      server.SetStatusText(metrics_line);
    }
    if (pipeline.finished()) {
      if (pipeline.error()) break;
      if (config.exit_at_end) {
        // Give clients the frames already queued to them (bounded wait), then leave.
        if (!drain_deadline) drain_deadline = now + std::chrono::seconds(5);
        if (stats.frames_written + stats.frames_dropped >= stats.frames_queued || now > *drain_deadline) break;
      } else if (!announced_end) {
        announced_end = true;
        spdlog::info("the source has ended; still serving (keep-alives) until interrupted");
      }
    }
  }
}

// Stops the source, closes a recording still open (what was recorded is kept) and the server; the
// server's final counts.
nir::ServerStats StopServing(nir::OpenIGTLinkServer& server, nir::Pipeline& pipeline, nir::LiveRecorder* recorder) {
  if (g_signal != 0) spdlog::info("signal {}: shutting down", g_signal.load());
  pipeline.Stop();
  if (recorder && recorder->recording()) {
    const nir::RecordingSummary summary = recorder->Stop();
    spdlog::info("recording {} closed at exit: {} frames", summary.folder, summary.frames_written);
  }
  const nir::ServerStats stats = server.stats();
  server.Stop();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  return stats;
}

// The run's totals on standard error, and with --json as one object on standard output.
void ReportServeTotals(nir::PipelineMetrics& metrics, const nir::CaptureHealth* capture_health,
                       const nir::RigHealthMonitor* rig_health, const nir::ServerStats& stats, int port,
                       bool json) {
  metrics.SetClientState(0, stats.frames_dropped);
  if (capture_health) metrics.SetCaptureHealth(capture_health->Snapshot());
  if (rig_health) metrics.SetRigHealth(rig_health->Snapshot());
  const nir::MetricsSnapshot total = metrics.Total();
  spdlog::info("total: {} frames over {:.1f} s; {}", total.frames_processed, total.elapsed_s, nir::FormatMetricsLine(total));
  if (!json) return;
  nlohmann::json j = nir::MetricsToJson(total);
  j["server"] = {{"clients_accepted", stats.clients_accepted},
                 {"clients_rejected_garbage", stats.clients_rejected_garbage},
                 {"clients_rejected_stalled", stats.clients_rejected_stalled},
                 {"clients_refused", stats.clients_refused},
                 {"commands_answered", stats.commands_answered},
                 {"frames_published", stats.frames_published},
                 {"frames_queued", stats.frames_queued},
                 {"frames_written", stats.frames_written},
                 {"frames_dropped", stats.frames_dropped},
                 {"bytes_written", stats.bytes_written}};
  j["port"] = port;
  std::cout << j.dump() << std::endl;
}

int RunServe(ServeArguments& args) {
  // Standard output carries "listening on" and --json; logs and metrics go to standard error.
  if (!spdlog::get("serve")) spdlog::set_default_logger(spdlog::stderr_color_mt("serve"));
  const nir::ServeConfig config = ResolveConfig(args);
  nir::RunSetup setup = OpenServeRun(config);
  const std::shared_ptr<const nir::CaptureHealth> capture_health = setup.capture_health;
  std::optional<std::string> reference;
  if (!config.reference.empty()) reference = config.reference;
  auto processor = setup.MakeProcessor();
  std::shared_ptr<nir::RigHealthMonitor> rig_health;
  if (config.rig_check == "on") {
    nir::RigHealthOptions health_options;
    health_options.max_position_error_mm = config.max_tip_error;  // the pose gate's bound, and off with it
    rig_health = std::make_shared<nir::RigHealthMonitor>(setup.rig, setup.tools, health_options);
    processor->SetRigHealthMonitor(rig_health);
  }
  // Before the server: its client threads may call ApplyRigRefinement until the server is gone.
  nirtrack::ServeRefinement refinement(rig_health ? config.refine : "off", config.rig, setup.rig, setup.tools, processor,
                             rig_health);
  nir::OpenIGTLinkServer server(setup.tools, reference, ServerOptionsFrom(config));
  AddAcceptRigCommand(server, rig_health);
  server.AddCommand("ApplyRigRefinement", [&refinement](const nir::PlusCommand&) { return refinement.ApplyCommand(); });
  const std::unique_ptr<nir::LiveRecorder> recorder = MakeServeRecorder(config, setup, server);

  const std::vector<std::string> tool_names = setup.tool_names();
  nir::PipelineOptions pipeline_options;
  pipeline_options.max_frames = config.max_frames;
  pipeline_options.utc_capture_timestamps = true;  // the stream's and the recordings' time
  const std::string source_description = setup.source->Describe();
  nir::Pipeline pipeline(std::move(setup.source), nir::MakeFrameFunction(processor), tool_names, pipeline_options);
  nir::RunPublishers publishers;
  publishers.server = &server;
  nir::ConnectPublishers(pipeline, publishers);
  if (recorder)
    pipeline.AddPublisher([rec = recorder.get()](const nir::PublishedFrame& p) { rec->Offer(p.stereo, p.tracked); });

  StartServing(server, pipeline, config, tool_names, source_description);
  ServeUntilDone(server, pipeline, capture_health.get(), rig_health.get(), refinement, config);
  const nir::ServerStats stats = StopServing(server, pipeline, recorder.get());
  ReportServeTotals(pipeline.metrics(), capture_health.get(), rig_health.get(), stats, server.port(), config.json);
  if (auto error = pipeline.error()) throw std::runtime_error(*error);
  return 0;
}

template <typename T>
void Bind(ServeArguments& args, CLI::Option* option, T nir::ServeConfig::*field) {
  args.bindings.push_back({option, [field](nir::ServeConfig& into, const nir::ServeConfig& from) {
                             into.*field = from.*field;
                           }});
}

}  // namespace

NIR_REGISTER_COMMAND(serve, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<ServeArguments>();
  auto& c = args->cli;
  app.description(
      "Run the tracker and publish every tool's pose over OpenIGTLink (PLUS conventions) until interrupted. "
      "With no source flag it serves the built-in simulated scene.");
  auto* sources = app.add_option_group("source", "At most one; default: the built-in simulated scene");
  sources->add_flag("--simulate", c.simulate, "Serve the simulated scene (the default)");
  sources->add_option("--input", c.input, "Replay a sequence folder (left/, right/), paced at --rate");
  sources->add_option("--cameras", args->cameras, "Two Aravis cameras: LEFT_ID,RIGHT_ID");
  sources->require_option(0, 1);
  Bind(*args, app.add_option("--scene", c.scene, "Simulated scene JSON (default: built-in scene)"), &nir::ServeConfig::scene);
  Bind(*args, app.add_option("--rig", c.rig, "Stereo rig file (default: SEQ/rig.yml)"), &nir::ServeConfig::rig);
  Bind(*args, app.add_option("--tools", c.tools, "Tool definition files or folders (default: SEQ/tools/, the scene's tools, or Resources/Tools)"),
       &nir::ServeConfig::tools);
  Bind(*args, app.add_option("--reference", c.reference, "Send poses as <Tool>To<Reference> relative to this tool"),
       &nir::ServeConfig::reference);
  Bind(*args, app.add_option("--detector", c.detector, "Marker detector: default or paper")->check(CLI::IsMember({"default", "paper"})),
       &nir::ServeConfig::detector);
  Bind(*args, app.add_option("--recognizer", c.recognizer, "Recognizer: default or paper")->check(CLI::IsMember({"default", "paper"})),
       &nir::ServeConfig::recognizer);
  Bind(*args, app.add_option("--full-search-every", c.full_search_every,
                             "Tracking mode: a full search at least every N frames (default 20; 1: every frame)")
                  ->check(CLI::Range(1, 100000)),
       &nir::ServeConfig::full_search_every);
  Bind(*args, app.add_flag("--whole-image", c.whole_image,
                           "Tracking mode: detect the whole image every frame, not only around the tracked tools"),
       &nir::ServeConfig::whole_image);
  Bind(*args, app.add_option("--pose-method", c.pose_method, "rigid or paper")->check(CLI::IsMember({"rigid", "paper"})),
       &nir::ServeConfig::pose_method);
  Bind(*args, app.add_option("--max-tip-error", c.max_tip_error,
                             "Not visible when the tip's predicted RMS error exceeds this, mm (default 0.5; 0: off)"),
       &nir::ServeConfig::max_tip_error);
  Bind(*args, app.add_option("--marker-allowance", c.marker_allowance,
                             "Per-marker error the outlier test allows beyond the measured uncertainty (tool "
                             "manufacture, calibration), mm (default 0.05)"),
       &nir::ServeConfig::marker_allowance);
  Bind(*args, app.add_option("--host", c.host, "Address to bind (default 127.0.0.1; 0.0.0.0 for every interface)"),
       &nir::ServeConfig::host);
  Bind(*args, app.add_option("--port", c.port, "TCP port (default 18944; 0 picks a free one)"), &nir::ServeConfig::port);
  args->rate_option = app.add_option("--rate", c.rate,
                                     "Frames per second of the simulated scene or replay, up to 210 (default 60); "
                                     "with --cameras their free-run rate (default: the cameras' own)");
  Bind(*args, args->rate_option, &nir::ServeConfig::rate);
  Bind(*args, app.add_option("--pixel-format", c.pixel_format, "Cameras: GenICam PixelFormat, e.g. Mono8, Mono12 (default: the camera's)"),
       &nir::ServeConfig::pixel_format);
  Bind(*args, app.add_option("--exposure", c.exposure, "Cameras: exposure time, microseconds (default: the camera's)"),
       &nir::ServeConfig::exposure);
  Bind(*args, app.add_option("--gain", c.gain, "Cameras: gain, camera units (default: the camera's)"), &nir::ServeConfig::gain);
  Bind(*args, app.add_option("--trigger", c.trigger, "Cameras: free-run | software | hardware (default free-run)")
                  ->check(CLI::IsMember({"free-run", "software", "hardware"})),
       &nir::ServeConfig::trigger);
  Bind(*args, app.add_option("--trigger-source", c.trigger_source, "Cameras: hardware trigger input line (default Line0)"),
       &nir::ServeConfig::trigger_source);
  Bind(*args, app.add_option("--give-up-after", c.give_up_after,
                             "Cameras: seconds a camera may stay gone (being reopened) before serve exits with an error; "
                             "0: never (default)"),
       &nir::ServeConfig::give_up_after);
  Bind(*args, app.add_flag("--loop", c.loop, "Replay: start again after the last frame"), &nir::ServeConfig::loop);
  Bind(*args, app.add_flag("--preload", c.preload,
                           "Replay: decode every frame at start and replay from memory (camera rates; at most 2 GB)"),
       &nir::ServeConfig::preload);
  Bind(*args, app.add_flag("--exit-at-end", c.exit_at_end, "Exit once a finite source has ended and its frames are sent"),
       &nir::ServeConfig::exit_at_end);
  Bind(*args, app.add_option("--max-frames", c.max_frames, "Stop the source after this many frames (0: no limit)"),
       &nir::ServeConfig::max_frames);
  Bind(*args, app.add_option("--wait-clients", c.wait_clients, "Start the source once this many clients are connected"),
       &nir::ServeConfig::wait_clients);
  Bind(*args, app.add_option("--metrics-interval", c.metrics_interval, "Seconds between metrics lines on stderr (0: only at exit)"),
       &nir::ServeConfig::metrics_interval);
  Bind(*args, app.add_option("--client-queue", c.client_queue, "Frames queued per client before the oldest is dropped"),
       &nir::ServeConfig::client_queue);
  Bind(*args, app.add_option("--keepalive", c.keepalive, "Seconds without data before a STATUS keep-alive"),
       &nir::ServeConfig::keepalive);
  Bind(*args, app.add_option("--stale-after", c.stale_after, "With --send-invalid: seconds without a frame before header-v2 clients get every tool MISSING"),
       &nir::ServeConfig::stale_after);
  Bind(*args, app.add_flag("--send-invalid", c.send_invalid,
                           "Also send tools that are not valid, as the identity with TransformValid 0 (header-v2 "
                           "clients; PlusServer SendValidTransformsOnly=FALSE). Default: no TRANSFORM for them"),
       &nir::ServeConfig::send_invalid);
  Bind(*args, app.add_option("--max-clients", c.max_clients, "Clients served at once; one more is refused (default 32)"),
       &nir::ServeConfig::max_clients);
  Bind(*args, app.add_option("--recordings", c.recordings,
                             "Folder where StartRecording writes sequence folders (default: recording disabled)"),
       &nir::ServeConfig::recordings);
  Bind(*args, app.add_option("--seed", c.seed, "Seed of the simulated scene"), &nir::ServeConfig::seed);
  Bind(*args, app.add_option("--rig-check", c.rig_check,
                             "on: check the rig against the tracked tools every frame (no tool valid until checked, "
                             "none while BUMPED; docs/calibration.md); off: trust the rig file (default on)")
                  ->check(CLI::IsMember({"on", "off"})),
       &nir::ServeConfig::rig_check);
  Bind(*args, app.add_option("--refine", c.refine,
                             "Refine a rig the check no longer trusts from the tracked tools: ask (propose; apply on "
                             "the ApplyRigRefinement command), auto (apply), off (config key refine, default ask)")
                  ->check(CLI::IsMember({"ask", "auto", "off"})),
       &nir::ServeConfig::refine);
  Bind(*args, app.add_flag("--json", c.json, "At exit, print the metrics as one JSON object on stdout"), &nir::ServeConfig::json);
  app.add_option("--config", args->config_file, "JSON file holding any of these options (keys as flags, '-' as '_'); flags override it");
  return [args] { return RunServe(*args); };
});
