// Recognizer factory: the default recognizer and the paper's (sec. 2.4-2.5).
#include "Recognition/recognizer.h"

#include <stdexcept>

#include "Recognition/default_recognizer.h"
#include "Recognition/paper_recognizer.h"
#include "Recognition/tracking_mode.h"

namespace nir {

std::unique_ptr<Recognizer> MakeRecognizer(const std::string& name, const StereoRig& rig,
                                           const std::vector<ToolDefinition>& tools) {
  if (name == "default") return std::make_unique<DefaultRecognizer>(rig, tools);
  if (name == "tracking") return std::make_unique<TrackingRecognizer>(rig, tools);
  if (name == "paper") return std::make_unique<PaperRecognizer>(rig, tools);
  if (name == "paper-px") {  // extension: the paper's t_s read in px^2 (docs/recognition.md)
    PaperRecognizerOptions options;
    options.pixel_unit = 1.0;
    return std::make_unique<PaperRecognizer>(rig, tools, options);
  }
  throw std::invalid_argument("unknown recognizer '" + name + "' (expected default, tracking, paper or paper-px)");
}

}  // namespace nir
