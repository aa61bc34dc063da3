// nirtrack cameras: lists the cameras Aravis sees (docs/interfaces.md).
#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "command_registry.h"
#ifdef NIR_HAVE_ARAVIS
#include "Capture/aravis_camera.h"
#endif

namespace {

struct CamerasArguments {
  bool json = false;
  bool fake = false;
};

int RunCameras(const CamerasArguments& args) {
#ifdef NIR_HAVE_ARAVIS
  const auto cameras = nir::ListAravisCameras(args.fake);
  if (args.json) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& camera : cameras)
      list.push_back({{"id", camera.id},
                      {"protocol", camera.protocol},
                      {"vendor", camera.vendor},
                      {"model", camera.model},
                      {"serial", camera.serial},
                      {"address", camera.address},
                      {"physical_id", camera.physical_id}});
    std::cout << nlohmann::json{{"cameras", list}}.dump() << "\n";
    return 0;
  }
  if (cameras.empty()) {
    std::cout << "no cameras found\n";
    return 0;
  }
  std::cout << fmt::format("{:<28} {:<11} {:<16} {:<16} {:<15} {}\n", "id", "protocol", "vendor",
                           "model", "serial", "address");
  for (const auto& camera : cameras)
    std::cout << fmt::format("{:<28} {:<11} {:<16} {:<16} {:<15} {}\n", camera.id,
                             camera.protocol, camera.vendor, camera.model, camera.serial,
                             camera.address);
  return 0;
#else
  throw std::runtime_error("this nirtrack was built without Aravis (NIR_WITH_ARAVIS, aravis-0.8)");
#endif
}

}  // namespace

NIR_REGISTER_COMMAND(cameras, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<CamerasArguments>();
  app.description("List the GigE Vision / USB3 Vision cameras Aravis sees");
  app.add_flag("--json", args->json, "Print one JSON object {\"cameras\": [...]}");
  app.add_flag("--fake", args->fake, "Include Aravis's built-in fake camera (Fake_1), for testing");
  return [args] { return RunCameras(*args); };
});
