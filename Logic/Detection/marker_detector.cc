// Detector factory: the name chooses between the default detector and the paper's (sec. 2.3).
#include "Detection/marker_detector.h"

#include <stdexcept>

#include "Detection/blob_marker_detector.h"
#include "Detection/paper_marker_detector.h"

namespace nir {

std::unique_ptr<MarkerDetector> MakeMarkerDetector(const std::string& name) {
  if (name == "default") return std::make_unique<BlobMarkerDetector>();
  if (name == "paper") return std::make_unique<PaperMarkerDetector>();
  throw std::invalid_argument("unknown marker detector \"" + name + "\" (choose default or paper)");
}

}  // namespace nir
