// The recognition protocol at CI size (synthetic detections, exact truth): asserted bounds from the
// issue's targets (>= 99.9 % found of the clear tool-frames; zero wrong identities or tips > 2 mm).
#include "Testing/recognition_protocol.h"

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

// Harsh centre noise (0.05 px, about three times what the detector achieves on rendered frames): poses
// whose tip cannot be trusted must be withheld (the predicted-tip-error gate), never reported wrong.
// Without the gate about 2 in 1000 tool-frames here had tips 2.2-2.6 mm off.
TEST(RecognitionProtocol, HarshNoiseWithholdsPosesRatherThanReportingWrongTips) {
  RecognitionProtocolOptions options;
  options.frames = 1500;
  options.noise_px = 0.05;
  const auto result =
      RunRecognitionProtocol(PaperRig(), {PaperTool('A'), PaperTool('B'), PaperTool('C')}, options);
  EXPECT_EQ(result.wrong_identity, 0);
  EXPECT_EQ(result.wrong_tip, 0);
  EXPECT_LT(result.tip_max_mm, 2.0);
  EXPECT_GT(result.found, 500);  // still tracked where the geometry allows (near, facing)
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
