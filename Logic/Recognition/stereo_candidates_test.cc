// Stereo candidates against Monte Carlo truth: a point projected through the paper's rig, centres
// perturbed with known pixel noise, paired and triangulated by FindStereoCandidates; the empirical
// covariance of the triangulated points against the predicted one.
#include "Recognition/stereo_candidates.h"

#include <gtest/gtest.h>

#include <random>
#include "Testing/random_draws.h"

namespace nir {
namespace {

TEST(StereoCandidates, PredictedCovarianceMatchesTriangulationUnderPixelNoise) {
  const StereoRig rig = PaperRig();
  const double sigma_px = 0.05;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, sigma_px);
  for (const Eigen::Vector3d point : {Eigen::Vector3d(215, 0, 1200), Eigen::Vector3d(-150, 120, 1800)}) {
    const auto left_pixel = rig.left.Project(point);
    const auto right_pixel = rig.right.Project(rig.right_from_left * point);
    ASSERT_TRUE(left_pixel && right_pixel);
    const int trials = 4000;
    Eigen::Matrix3d empirical = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d predicted = Eigen::Matrix3d::Zero();
    int n = 0;
    for (int k = 0; k < trials; ++k) {
      ViewDetections left, right;
      MarkerObservation l, r;
      l.pixel = *left_pixel + testing::DrawVector2(noise, rng);
      r.pixel = *right_pixel + testing::DrawVector2(noise, rng);
      l.normalized = *rig.left.PixelToNormalized(l.pixel);
      r.normalized = *rig.right.PixelToNormalized(r.pixel);
      l.sigma_px = r.sigma_px = sigma_px;
      left.markers = {l};
      right.markers = {r};
      const auto candidates = FindStereoCandidates(rig, left, right, CandidateOptions{});
      ASSERT_EQ(candidates.size(), 1u);
      const Eigen::Vector3d e = candidates[0].point - point;
      empirical += e * e.transpose();
      predicted += candidates[0].covariance;
      ++n;
    }
    empirical /= n;
    predicted /= n;
    // Depth variance dominates; the trace to 5 % (its Monte Carlo standard error is ~2 %), every entry
    // relative to the largest to 10 %.
    EXPECT_NEAR(predicted.trace(), empirical.trace(), 0.05 * empirical.trace()) << point.transpose();
    EXPECT_LT((predicted - empirical).cwiseAbs().maxCoeff(), 0.10 * empirical.cwiseAbs().maxCoeff())
        << "predicted\n" << predicted << "\nempirical\n" << empirical;
  }
}

}  // namespace
}  // namespace nir
