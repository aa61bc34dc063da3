// ServeConfig <-> JSON (see serve_config.h).
#include "Tracking/serve_config.h"

#include <cstdint>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <type_traits>

namespace nir {
namespace {

std::string Where(const std::string& source, const std::string& key) {
  return (source.empty() ? "" : source + ": ") + "key \"" + key + "\"";
}

// An integer option must be a JSON integer that fits its type: nlohmann converts a number
// such as 2.2e30 (or an integer literal too long for 64 bits, which it reads as a double)
// with a plain cast, which is undefined behaviour when the value does not fit.
template <typename T>
bool FitsInteger(const nlohmann::json& value) {
  if (value.is_number_unsigned()) return value.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<T>::max());
  if (!value.is_number_integer()) return false;
  const std::int64_t v = value.get<std::int64_t>();
  if (v < 0) return std::is_signed_v<T> && v >= static_cast<std::int64_t>(std::numeric_limits<T>::min());
  return static_cast<std::uint64_t>(v) <= static_cast<std::uint64_t>(std::numeric_limits<T>::max());
}

template <typename T>
void Read(const nlohmann::json& j, const char* key, T& out, const std::string& source) {
  if (!j.contains(key)) return;
  const nlohmann::json& value = j.at(key);
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    if (!value.is_number()) throw ServeConfigError(Where(source, key) + " has the wrong type (" + value.dump() + ")");
    if (!FitsInteger<T>(value))
      throw ServeConfigError(Where(source, key) + " must be an integer between " + std::to_string(std::numeric_limits<T>::min()) +
                             " and " + std::to_string(std::numeric_limits<T>::max()) + " (" + value.dump() + ")");
  }
  try {
    out = value.get<T>();
  } catch (const nlohmann::json::exception&) {
    throw ServeConfigError(Where(source, key) + " has the wrong type (" + value.dump() + ")");
  }
}

}  // namespace

std::string ServeConfig::source_name() const {
  if (!input.empty()) return "input";
  if (!cameras.empty()) return "cameras";
  return "simulate";
}

ServeConfig ServeConfigFromJson(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object()) throw ServeConfigError((source.empty() ? "" : source + ": ") + "a serve config is a JSON object");
  static const std::set<std::string> known = {
      "simulate", "input", "cameras", "scene", "rig", "tools", "reference", "detector", "recognizer", "full_search_every", "whole_image",
      "pose_method", "max_tip_error", "marker_allowance", "host", "port", "rate", "loop", "preload", "exit_at_end", "max_frames", "wait_clients",
      "metrics_interval", "client_queue", "keepalive", "stale_after", "send_invalid", "max_clients", "recordings", "seed", "json",
      "pixel_format", "exposure", "gain", "trigger", "trigger_source", "give_up_after", "rig_check", "refine"};
  for (const auto& item : j.items())
    if (!known.count(item.key())) throw ServeConfigError(Where(source, item.key()) + " is not a serve option");
  ServeConfig c;
  Read(j, "simulate", c.simulate, source);
  Read(j, "input", c.input, source);
  if (j.contains("cameras") && j.at("cameras").is_string()) {
    const std::string both = j.at("cameras").get<std::string>();
    const auto comma = both.find(',');
    if (comma == std::string::npos) throw ServeConfigError(Where(source, "cameras") + " must be \"LEFT_ID,RIGHT_ID\"");
    c.cameras = {both.substr(0, comma), both.substr(comma + 1)};
  } else {
    Read(j, "cameras", c.cameras, source);
  }
  Read(j, "scene", c.scene, source);
  Read(j, "rig", c.rig, source);
  if (j.contains("tools") && j.at("tools").is_string()) c.tools = {j.at("tools").get<std::string>()};
  else Read(j, "tools", c.tools, source);
  Read(j, "reference", c.reference, source);
  Read(j, "detector", c.detector, source);
  Read(j, "recognizer", c.recognizer, source);
  Read(j, "full_search_every", c.full_search_every, source);
  Read(j, "whole_image", c.whole_image, source);
  Read(j, "pose_method", c.pose_method, source);
  Read(j, "max_tip_error", c.max_tip_error, source);
  Read(j, "marker_allowance", c.marker_allowance, source);
  Read(j, "host", c.host, source);
  Read(j, "port", c.port, source);
  Read(j, "rate", c.rate, source);
  c.rate_given = j.contains("rate");
  Read(j, "pixel_format", c.pixel_format, source);
  Read(j, "exposure", c.exposure, source);
  Read(j, "gain", c.gain, source);
  Read(j, "trigger", c.trigger, source);
  Read(j, "trigger_source", c.trigger_source, source);
  Read(j, "give_up_after", c.give_up_after, source);
  Read(j, "loop", c.loop, source);
  Read(j, "preload", c.preload, source);
  Read(j, "exit_at_end", c.exit_at_end, source);
  Read(j, "max_frames", c.max_frames, source);
  Read(j, "wait_clients", c.wait_clients, source);
  Read(j, "metrics_interval", c.metrics_interval, source);
  Read(j, "client_queue", c.client_queue, source);
  Read(j, "keepalive", c.keepalive, source);
  Read(j, "stale_after", c.stale_after, source);
  Read(j, "send_invalid", c.send_invalid, source);
  Read(j, "max_clients", c.max_clients, source);
  Read(j, "recordings", c.recordings, source);
  Read(j, "rig_check", c.rig_check, source);
  Read(j, "refine", c.refine, source);
  Read(j, "seed", c.seed, source);
  Read(j, "json", c.json, source);
  ValidateServeConfig(c, source);
  return c;
}

ServeConfig LoadServeConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ServeConfigError(path + ": cannot open the serve config");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for numbers beyond double
    throw ServeConfigError(path + ": not valid JSON (" + e.what() + ")");
  }
  return ServeConfigFromJson(j, path);
}

nlohmann::json ServeConfigToJson(const ServeConfig& c) {
  return {{"simulate", c.simulate}, {"input", c.input}, {"cameras", c.cameras}, {"scene", c.scene}, {"rig", c.rig},
          {"tools", c.tools}, {"reference", c.reference}, {"detector", c.detector},
          {"recognizer", c.recognizer}, {"full_search_every", c.full_search_every}, {"whole_image", c.whole_image}, {"pose_method", c.pose_method}, {"max_tip_error", c.max_tip_error},
          {"marker_allowance", c.marker_allowance}, {"host", c.host},
          {"port", c.port}, {"rate", c.rate}, {"loop", c.loop}, {"preload", c.preload}, {"exit_at_end", c.exit_at_end},
          {"max_frames", c.max_frames}, {"wait_clients", c.wait_clients},
          {"metrics_interval", c.metrics_interval}, {"client_queue", c.client_queue},
          {"keepalive", c.keepalive}, {"stale_after", c.stale_after}, {"send_invalid", c.send_invalid},
          {"max_clients", c.max_clients}, {"recordings", c.recordings}, {"seed", c.seed}, {"json", c.json},
          {"pixel_format", c.pixel_format}, {"exposure", c.exposure}, {"gain", c.gain}, {"trigger", c.trigger},
          {"trigger_source", c.trigger_source}, {"give_up_after", c.give_up_after},
          {"rig_check", c.rig_check}, {"refine", c.refine}};
}

void ValidateServeConfig(const ServeConfig& c, const std::string& source) {
  const int sources = (c.simulate ? 1 : 0) + (!c.input.empty() ? 1 : 0) + (!c.cameras.empty() ? 1 : 0);
  if (sources > 1)
    throw ServeConfigError((source.empty() ? "" : source + ": ") +
                           "give at most one source: simulate, input or cameras");
  if (!c.scene.empty() && (!c.input.empty() || !c.cameras.empty()))
    throw ServeConfigError(Where(source, "scene") + " only applies to the simulated source");
  if (!c.cameras.empty() && (c.cameras.size() != 2 || c.cameras[0].empty() || c.cameras[1].empty()))
    throw ServeConfigError(Where(source, "cameras") + " needs two camera ids, LEFT_ID,RIGHT_ID");
  if (!(c.max_tip_error >= 0.0 && c.max_tip_error < 1e6))
    throw ServeConfigError(Where(source, "max_tip_error") + " must be a number of mm >= 0 (0: no gate)");
  if (!(c.marker_allowance >= 0.0 && c.marker_allowance < 1e3))
    throw ServeConfigError(Where(source, "marker_allowance") + " must be a number of mm >= 0");
  if (!(c.rate > 0.0 && c.rate <= 210.0))
    throw ServeConfigError(Where(source, "rate") + " must be in (0, 210] frames per second, not " + std::to_string(c.rate));
  if (c.port < 0 || c.port > 65535) throw ServeConfigError(Where(source, "port") + " must be 0..65535");
  if (c.host.empty()) throw ServeConfigError(Where(source, "host") + " is empty");
  if (c.max_frames < 0) throw ServeConfigError(Where(source, "max_frames") + " must be >= 0");
  if (c.full_search_every < 1) throw ServeConfigError(Where(source, "full_search_every") + " must be >= 1");
  if (c.wait_clients < 0) throw ServeConfigError(Where(source, "wait_clients") + " must be >= 0");
  if (c.metrics_interval < 0) throw ServeConfigError(Where(source, "metrics_interval") + " must be >= 0");
  if (c.client_queue < 1) throw ServeConfigError(Where(source, "client_queue") + " must be >= 1");
  if (!(c.keepalive > 0)) throw ServeConfigError(Where(source, "keepalive") + " must be > 0");
  if (!(c.stale_after > 0)) throw ServeConfigError(Where(source, "stale_after") + " must be > 0");
  if (c.max_clients < 1 || c.max_clients > 1000)
    throw ServeConfigError(Where(source, "max_clients") + " must be 1..1000");
  if (!(c.exposure >= 0.0 && c.exposure < 1e8))
    throw ServeConfigError(Where(source, "exposure") + " must be a time in us > 0 (0: the camera's)");
  if (!((c.gain >= 0.0 && c.gain < 1e6) || c.gain == -1.0))  // -1: not set
    throw ServeConfigError(Where(source, "gain") + " must be >= 0 (omit it to keep the camera's)");
  if (c.rig_check != "on" && c.rig_check != "off")
    throw ServeConfigError(Where(source, "rig_check") + " must be on or off");
  if (c.refine != "ask" && c.refine != "auto" && c.refine != "off")
    throw ServeConfigError(Where(source, "refine") + " must be ask, auto or off");
  if (c.trigger != "free-run" && c.trigger != "software" && c.trigger != "hardware")
    throw ServeConfigError(Where(source, "trigger") + " must be free-run, software or hardware, not \"" + c.trigger + "\"");
  if (c.trigger == "hardware" && c.trigger_source.empty())
    throw ServeConfigError(Where(source, "trigger_source") + " is empty (the hardware trigger line, e.g. Line0)");
  if (!(c.give_up_after >= 0.0 && c.give_up_after < 1e9))
    throw ServeConfigError(Where(source, "give_up_after") + " must be >= 0 s (0: never give up)");
}

}  // namespace nir
