// Serve configuration (`nirtrack serve --config serve.json`, docs/streaming.md): the bytes of the file.
// An accepted, validated config must survive its JSON round trip unchanged.
#include <nlohmann/json.hpp>

#include "Tracking/serve_config.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = nir::fuzz::ScratchDir() / "serve.json";
  nir::fuzz::WriteFile(path, data, size);
  nir::ServeConfig config;
  try {
    config = nir::LoadServeConfig(path.string());
    nir::ValidateServeConfig(config, path.string());
  } catch (const nir::ServeConfigError&) {
    return 0;
  }
  const nlohmann::json saved = nir::ServeConfigToJson(config);
  try {
    const nir::ServeConfig again = nir::ServeConfigFromJson(saved, "round trip");
    if (nir::ServeConfigToJson(again) != saved) nir::fuzz::Broken("config changed in a round trip");
  } catch (const nir::ServeConfigError& e) {
    nir::fuzz::Broken(std::string("an accepted config does not parse after saving: ") + e.what());
  }
  return 0;
}
