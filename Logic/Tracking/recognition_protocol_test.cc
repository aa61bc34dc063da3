// The recognition protocol at CI size (synthetic detections, exact truth): asserted bounds from the
// issue's targets (>= 99.9 % found of the clear tool-frames; zero wrong identities or tips > 2 mm).
#include "Tracking/recognition_protocol.h"

#include <gtest/gtest.h>

namespace nir {
namespace {

TEST(RecognitionProtocol, DefaultRecognizerWithLooseSpheresAndGlints) {
  RecognitionProtocolOptions options;
  options.frames = 150;
  options.loose_spheres = 4;
  options.glints_per_view = 3;
  const auto result =
      RunRecognitionProtocol(PaperRig(), {PaperTool('A'), PaperTool('B'), PaperTool('C')}, options);
  EXPECT_GE(result.tool_frames_all_markers, 250);
  EXPECT_EQ(result.wrong_identity, 0);
  EXPECT_EQ(result.wrong_tip, 0);
  EXPECT_GE(result.rate_all_markers(), 0.999);
  EXPECT_GE(result.rate(), 0.97);
  EXPECT_LT(result.tip_max_mm, 2.0);
}

TEST(RecognitionProtocol, PaperRecognizerSideBySide) {
  RecognitionProtocolOptions options;
  options.frames = 100;
  options.recognizer = "paper";
  options.pose.method = PoseMethod::kPaperFrame;
  const auto result =
      RunRecognitionProtocol(PaperRig(), {PaperTool('A'), PaperTool('B'), PaperTool('C')}, options);
  EXPECT_EQ(result.wrong_identity, 0);
  EXPECT_GE(result.rate_all_markers(), 0.8);
}

}  // namespace
}  // namespace nir
