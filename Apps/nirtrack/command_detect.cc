// nirtrack detect --input SEQ [--rig F] [--out detections.jsonl] [--overlay DIR] (docs/interfaces.md):
// marker centres of every frame of a sequence folder, one JSON line per frame:
//   {"frame": "0007", "left": [[u,v], ...], "right": [[u,v], ...],
//    "markers": {"left": [{...}], "right": [...]}, "rejected": {"left": [{...}], "right": [...]}}
// `left`/`right` are distorted pixel coordinates (pixel centres at integers); `markers` and `rejected`
// are optional extensions with each marker's details and each rejected region's reason.
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "Detection/detection_overlay.h"
#include "Detection/marker_detector.h"
#include "Geometry/stereo_rig.h"
#include "Sequence/sequence_folder.h"
#include "Session/run_setup.h"
#include "command_registry.h"

namespace {

struct DetectArguments {
  std::string input;
  std::string rig;
  std::string out;
  std::string overlay;
  std::string detector = "default";
  bool json = false;
};

nlohmann::json CentresJson(const nir::ViewDetections& view) {
  nlohmann::json centres = nlohmann::json::array();
  for (const auto& m : view.markers) centres.push_back({m.pixel.x(), m.pixel.y()});
  return centres;
}

nlohmann::json MarkersJson(const nir::ViewDetections& view) {
  nlohmann::json markers = nlohmann::json::array();
  for (const auto& m : view.markers) {
    markers.push_back({{"pixel", {m.pixel.x(), m.pixel.y()}},
                       {"normalized", {m.normalized.x(), m.normalized.y()}},
                       {"area_px", m.area_px},
                       {"circularity", m.circularity},
                       {"peak", m.peak},
                       {"saturated", m.saturated},
                       {"sigma_px", m.sigma_px}});
  }
  return markers;
}

nlohmann::json RejectedJson(const nir::ViewDetections& view) {
  nlohmann::json rejected = nlohmann::json::array();
  for (const auto& r : view.rejected) {
    rejected.push_back({{"reason", nir::ToString(r.reason)},
                        {"pixel", {r.pixel.x(), r.pixel.y()}},
                        {"box", {r.bounding_box.x, r.bounding_box.y, r.bounding_box.width, r.bounding_box.height}}});
  }
  return rejected;
}

int RunDetect(const DetectArguments& args) {
  const nir::SequenceReader reader(args.input);
  const nir::StereoRig rig = nir::ResolveSequenceRig(args.rig, reader);
  const std::unique_ptr<nir::MarkerDetector> detector = nir::MakeMarkerDetector(args.detector);

  std::ofstream file;
  if (!args.out.empty()) {
    file.open(args.out);
    if (!file) throw std::runtime_error(fmt::format("cannot write {}", args.out));
  }
  std::ostream& lines = args.out.empty() ? std::cout : file;
  if (!args.overlay.empty()) {
    std::error_code error;
    std::filesystem::create_directories(args.overlay, error);
    if (error) throw std::runtime_error(fmt::format("cannot create {}: {}", args.overlay, error.message()));
  }

  std::size_t left_total = 0, right_total = 0, rejected_total = 0;
  for (std::size_t i = 0; i < reader.size(); ++i) {
    const nir::StereoFrame frame = reader.Read(i);
    nir::ViewDetections left, right;
    try {
      left = detector->Detect(frame.left, rig.left);
      right = detector->Detect(frame.right, rig.right);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("frame {}: {}", frame.name, e.what()));
    }
    left_total += left.markers.size();
    right_total += right.markers.size();
    rejected_total += left.rejected.size() + right.rejected.size();
    const nlohmann::json line = {{"frame", frame.name},
                                 {"left", CentresJson(left)},
                                 {"right", CentresJson(right)},
                                 {"markers", {{"left", MarkersJson(left)}, {"right", MarkersJson(right)}}},
                                 {"rejected", {{"left", RejectedJson(left)}, {"right", RejectedJson(right)}}}};
    lines << line.dump() << "\n";
    if (!args.overlay.empty()) {
      for (const auto& [side, image, view] :
           {std::tuple{"left", &frame.left, &left}, std::tuple{"right", &frame.right, &right}}) {
        const std::string path = (std::filesystem::path(args.overlay) / fmt::format("{}_{}.png", frame.name, side)).string();
        if (!cv::imwrite(path, nir::DrawDetectionOverlay(*image, *view)))
          throw std::runtime_error(fmt::format("cannot write {}", path));
      }
    }
  }
  lines.flush();
  if (!args.out.empty()) {
    if (!file) throw std::runtime_error(fmt::format("error writing {}", args.out));
    if (args.json) {
      std::cout << nlohmann::json{{"frames", reader.size()}, {"detector", detector->name()},
                                  {"left_markers", left_total}, {"right_markers", right_total},
                                  {"rejected_regions", rejected_total}, {"out", args.out}}
                       .dump()
                << "\n";
    } else {
      std::cout << fmt::format("{} frames, {} left and {} right markers, {} rejected regions ({} detector) -> {}\n",
                               reader.size(), left_total, right_total, rejected_total, detector->name(), args.out);
    }
  }
  return 0;
}

}  // namespace

NIR_REGISTER_COMMAND(detect, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<DetectArguments>();
  app.description("Find marker centres in every frame of a sequence folder (JSON Lines, one per frame)");
  app.add_option("--input", args->input, "Sequence folder (left/, right/)")->required();
  app.add_option("--rig", args->rig, "Stereo rig file (default: SEQ/rig.yml)");
  app.add_option("--out", args->out, "Write the JSON Lines here (default: standard output)");
  app.add_option("--overlay", args->overlay, "Write annotated PNGs <frame>_left.png, <frame>_right.png here");
  app.add_option("--detector", args->detector, "default or paper (the paper's sec. 2.3 detector)")
      ->check(CLI::IsMember({"default", "paper"}));
  app.add_flag("--json", args->json, "With --out: print the summary as one JSON object");
  return [args] { return RunDetect(*args); };
});
