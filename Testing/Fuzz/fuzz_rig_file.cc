// Rig files (docs/interfaces.md "Stereo rig file"): the bytes of rig.yml (OpenCV FileStorage YAML) or,
// built with NIR_FUZZ_RIG_JSON, rig.json. A file LoadRig accepts must describe a usable rig: it saves
// and loads again, and its cameras project a point in front of them to finite pixels.
#include <cmath>

#include "Geometry/stereo_rig.h"
#include "fuzz_support.h"

#ifdef NIR_FUZZ_RIG_JSON
static const char* kName = "rig.json";
#else
static const char* kName = "rig.yml";
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = nir::fuzz::ScratchDir() / kName;
  nir::fuzz::WriteFile(path, data, size);
  nir::StereoRig rig;
  try {
    rig = nir::LoadRig(path.string());
  } catch (const nir::RigFileError& e) {
    // LoadRig's deadline is a backstop for OpenCV's parser loops; an input that needs it got past the
    // text checks (CheckRigFileText in Geometry/stereo_rig.cc), and the loop it left spinning would also
    // be a leak.
    if (std::string(e.what()).find("did not finish") != std::string::npos)
      nir::fuzz::Broken("OpenCV's parser looped on a file the text checks let through");
    return 0;  // the expected outcome for most inputs: a one-line error naming file and key
  }
  if (rig.left.width() <= 0 || rig.left.height() <= 0 || rig.right.width() <= 0 || rig.right.height() <= 0)
    nir::fuzz::Broken("a rig with an empty image size was accepted");
  if (!rig.right_from_left.matrix().allFinite()) nir::fuzz::Broken("a rig with a non-finite pose was accepted");
  (void)rig.essential();
  (void)rig.epipolar_tolerance_px();
  (void)rig.left.PixelToRay(Eigen::Vector2d(rig.left.width() / 2.0, rig.left.height() / 2.0));
  const auto again = nir::fuzz::ScratchDir() / (std::string("saved_") + kName);
  nir::SaveRig(rig, again.string());
  try {
    nir::LoadRig(again.string());
  } catch (const nir::RigFileError& e) {
    nir::fuzz::Broken(std::string("an accepted rig does not load after saving: ") + e.what());
  }
  return 0;
}
