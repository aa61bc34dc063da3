// nirtrack convert --input F --out G [--tool NAME...] (docs/interfaces.md): tracking JSON Lines <-> PLUS
// sequence metafile (.igs.mha / .seq.mha), the direction chosen by the file extensions. Numbers are
// carried exactly (Sequence/plus_sequence_file.h), so JSON Lines -> PLUS -> JSON Lines gives the same text.
#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "Sequence/plus_sequence_file.h"
#include "Sequence/tracking_jsonl.h"
#include "command_registry.h"

namespace {

struct ConvertArguments {
  std::string input;
  std::string out;
  std::vector<std::string> tools;
  bool json = false;
};

bool IsJsonLines(const std::string& path) {
  const auto dot = path.rfind('.');
  const std::string ext = dot == std::string::npos ? "" : path.substr(dot);
  return ext == ".jsonl" || ext == ".json" || ext == ".ndjson";
}

int RunConvert(const ConvertArguments& args) {
  const bool from_plus = nir::IsPlusSequencePath(args.input);
  const bool to_plus = nir::IsPlusSequencePath(args.out);
  if (from_plus == to_plus || (!from_plus && !IsJsonLines(args.input)) || (!to_plus && !IsJsonLines(args.out)))
    throw std::invalid_argument("convert goes between tracking JSON Lines (.jsonl) and a PLUS sequence "
                                "(.igs.mha, .seq.mha, .mha): got " + args.input + " -> " + args.out);
  std::vector<nir::TrackedFrame> frames;
  if (from_plus) {
    frames = nir::PlusSequenceToTrackedFrames(nir::ReadPlusSequence(args.input), args.tools);
    std::ofstream out(args.out);
    if (!out) throw std::runtime_error("cannot write " + args.out);
    for (const auto& frame : frames) out << nir::TrackedFrameToJsonLine(frame) << "\n";
    out.flush();
    if (!out) throw std::runtime_error("error writing " + args.out);
  } else {
    frames = nir::ReadTrackedFrames(args.input);
    if (!args.tools.empty()) {
      for (const std::string& name : args.tools) {
        const bool present = std::any_of(frames.begin(), frames.end(), [&](const auto& f) {
          return std::any_of(f.tools.begin(), f.tools.end(), [&](const auto& t) { return t.name == name; });
        });
        if (!present) throw std::invalid_argument(args.input + ": no tool named '" + name + "'");
      }
      for (auto& frame : frames) {
        std::vector<nir::ToolPose> kept;
        for (const std::string& name : args.tools)
          for (const auto& tool : frame.tools)
            if (tool.name == name) kept.push_back(tool);
        frame.tools = kept;
      }
    }
    nir::WritePlusSequence(args.out, nir::PlusSequenceToolsOf(frames), frames);
  }
  std::vector<std::string> names;
  if (!frames.empty())
    for (const auto& tool : frames.front().tools) names.push_back(tool.name);
  if (args.json) {
    std::cout << nlohmann::json{{"frames", frames.size()}, {"tools", names}, {"input", args.input}, {"out", args.out}}
                     .dump()
              << "\n";
  } else {
    std::cout << fmt::format("{} frames, tools {} -> {}\n", frames.size(), fmt::join(names, ", "), args.out);
  }
  return 0;
}

}  // namespace

NIR_REGISTER_COMMAND(convert, [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<ConvertArguments>();
  app.description("Convert tracking JSON Lines to a PLUS sequence metafile (.igs.mha) or back");
  app.add_option("--input", args->input, "Tracking JSON Lines (.jsonl) or PLUS sequence (.igs.mha, .seq.mha)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--out", args->out, "The other format: .igs.mha / .seq.mha, or .jsonl")->required();
  app.add_option("--tool", args->tools,
                 "Only these tools (repeatable), in this order; for PLUS input a tool name (Stylus -> "
                 "StylusToTracker) or a transform name (StylusToReference). Default: every tool");
  app.add_flag("--json", args->json, "Print the summary as one JSON object");
  return [args] { return RunConvert(*args); };
});
