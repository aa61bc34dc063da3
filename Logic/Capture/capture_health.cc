// Camera health text (see capture_health.h).
#include "Capture/capture_health.h"

#include <fmt/format.h>

#include <cctype>
#include <nlohmann/json.hpp>

namespace nir {

bool CaptureHealthSnapshot::streaming() const {
  for (const auto& c : cameras)
    if (c.state != "streaming") return false;
  return true;
}

std::string CaptureHealthSnapshot::StatusText() const {
  std::string text = "cameras:";
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const CameraHealth& c = cameras[i];
    text += fmt::format("{} {} {}", i ? "," : "", c.side, c.name);
    if (c.state == "streaming") {
      text += " streaming";
    } else {
      std::string upper = c.state;
      for (auto& ch : upper) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
      text += fmt::format(" {} {:.1f} s ({}", upper, c.down_for_s, c.reason);
      if (c.state == "lost") text += fmt::format("; reopening, attempt {}", c.reopen_attempts);
      text += ")";
    }
    if (c.reconnects) text += fmt::format(", reconnected {}x", c.reconnects);
  }
  text += "; losses";
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const CameraHealth& c = cameras[i];
    text += fmt::format("{} {} {} ({} incomplete, {} missing, {} unpaired)", i ? "," : "", c.side,
                        c.losses(), c.incomplete, c.missing, c.unpaired);
  }
  if (pairs) text += fmt::format("; skew {:.2f} ms (max {:.2f})", skew_ms, skew_abs_max_ms);
  if (!warning.empty()) text += "; " + warning;
  return text;
}

nlohmann::json CaptureHealthToJson(const CaptureHealthSnapshot& s) {
  nlohmann::json j;
  for (const auto& c : s.cameras)
    j[c.side] = {{"name", c.name},         {"state", c.state},         {"reason", c.reason},
                 {"reconnects", c.reconnects}, {"images", c.images},   {"incomplete", c.incomplete},
                 {"missing", c.missing},   {"unpaired", c.unpaired},   {"losses", c.losses()}};
  j["pairs"] = s.pairs;
  j["skew_ms"] = s.skew_ms;
  j["skew_abs_max_ms"] = s.skew_abs_max_ms;
  j["skew_spread_ms"] = s.skew_spread_ms;
  j["warning"] = s.warning;
  return j;
}

}  // namespace nir
