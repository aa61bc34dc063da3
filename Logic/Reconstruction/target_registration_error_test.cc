// Predicted target error against Monte Carlo truth: markers perturbed with known covariances, fitted
// by the same least-squares rigid fit the tracker uses (Geometry/rigid_fit.h), the target's empirical
// covariance compared with the prediction; and the isotropic closed form of Fitzpatrick et al. 1998.
#include "Reconstruction/target_registration_error.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <random>

#include "Geometry/axis_pose.h"
#include "Geometry/rigid_fit.h"
#include "Geometry/tool_definition.h"
#include "Testing/random_draws.h"

namespace nir {
namespace {

Eigen::Isometry3d SomePose() {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, 1.0, -0.4).normalized()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(80.0, -30.0, 1500.0);
  return pose;
}

// Depth-elongated covariance, as stereo triangulation gives: sigma along z, lateral elsewhere.
Eigen::Matrix3d StereoLikeCovariance(double lateral, double depth, const Eigen::Vector3d& axis) {
  const Eigen::Vector3d d = axis.normalized();
  return lateral * lateral * (Eigen::Matrix3d::Identity() - d * d.transpose()) + depth * depth * d * d.transpose();
}

// Covariance of the tip over `trials` fits of the markers perturbed with their covariances, by the
// same (optionally weighted) rigid fit the tracker uses.
Eigen::Matrix3d EmpiricalTipCovariance(const ToolDefinition& tool, const std::vector<Eigen::Vector3d>& fitted,
                                       const std::vector<Eigen::Matrix3d>& covariances,
                                       const std::vector<double>& weights, const Eigen::Vector3d& tip,
                                       unsigned seed, int trials = 20000) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::Matrix3d empirical = Eigen::Matrix3d::Zero();
  for (int k = 0; k < trials; ++k) {
    std::vector<Eigen::Vector3d> measured;
    for (std::size_t i = 0; i < fitted.size(); ++i) {
      const Eigen::Matrix3d l = covariances[i].llt().matrixL();
      measured.push_back(fitted[i] + l * testing::DrawVector3(normal, rng));
    }
    const Eigen::Vector3d e = FitRigid(tool.markers, measured, weights).target_from_source * *tool.tip - tip;
    empirical += e * e.transpose();
  }
  return empirical / trials;
}

TEST(TargetRegistrationError, MatchesMonteCarloOfTheRigidFit) {
  const ToolDefinition tool = PaperTool('A');
  const Eigen::Isometry3d pose = SomePose();
  const Eigen::Vector3d tip = pose * *tool.tip;
  std::vector<Eigen::Vector3d> fitted;
  std::vector<Eigen::Matrix3d> covariances;
  for (const auto& m : tool.markers) {
    fitted.push_back(pose * m);
    covariances.push_back(StereoLikeCovariance(0.01, 0.08, pose * m));
  }
  const auto predicted = PredictTargetCovariance(fitted, covariances, tip);
  ASSERT_TRUE(predicted.has_value());

  const Eigen::Matrix3d empirical = EmpiricalTipCovariance(tool, fitted, covariances, {}, tip, 7);
  // Trace (the mean squared tip error) to 3 %: its Monte Carlo standard error is below 1 % here.
  EXPECT_NEAR(std::sqrt(predicted->trace()), std::sqrt(empirical.trace()), 0.03 * std::sqrt(empirical.trace()));
  // Every entry, relative to the largest.
  EXPECT_LT((*predicted - empirical).cwiseAbs().maxCoeff(), 0.06 * empirical.cwiseAbs().maxCoeff());
}

// One marker thirty times less precise than the others (a marker split out of a merged blob has
// sigma ~0.2 px, a whole one ~0.007 px): the prediction for the inverse-variance-weighted fit matches
// its Monte Carlo, and is a fraction of the unweighted fit's.
TEST(TargetRegistrationError, MatchesMonteCarloOfTheWeightedFit) {
  const ToolDefinition tool = PaperTool('B');
  const Eigen::Isometry3d pose = SomePose();
  const Eigen::Vector3d tip = pose * *tool.tip;
  std::vector<Eigen::Vector3d> fitted;
  std::vector<Eigen::Matrix3d> covariances;
  std::vector<double> weights;
  for (std::size_t m = 0; m < tool.markers.size(); ++m) {
    fitted.push_back(pose * tool.markers[m]);
    const double scale = m == 2 ? 30.0 : 1.0;
    covariances.push_back(scale * scale * StereoLikeCovariance(0.01, 0.06, pose * tool.markers[m]));
    weights.push_back(1.0 / covariances.back().trace());
  }
  const auto weighted = PredictTargetCovariance(fitted, covariances, tip, weights);
  const auto unweighted = PredictTargetCovariance(fitted, covariances, tip);
  ASSERT_TRUE(weighted && unweighted);
  EXPECT_LT(weighted->trace(), 0.25 * unweighted->trace());
  const Eigen::Matrix3d empirical = EmpiricalTipCovariance(tool, fitted, covariances, weights, tip, 9);
  EXPECT_NEAR(std::sqrt(weighted->trace()), std::sqrt(empirical.trace()), 0.03 * std::sqrt(empirical.trace()));
}

// Isotropic, equal marker errors: <TRE^2> = <FLE^2>/N (1 + 1/3 sum_k d_k^2 / f_k^2) (Fitzpatrick, West &
// Maurer 1998, eq. 46), d_k the target's distance from principal axis k of the markers, f_k the markers'
// RMS distance from it.
TEST(TargetRegistrationError, ReducesToFitzpatricksFormulaForIsotropicErrors) {
  const ToolDefinition tool = PaperTool('C');
  const double sigma = 0.1;  // per axis, so <FLE^2> = 3 sigma^2
  std::vector<Eigen::Matrix3d> covariances(tool.markers.size(), sigma * sigma * Eigen::Matrix3d::Identity());
  const Eigen::Vector3d target = *tool.tip;
  const auto predicted = PredictTargetCovariance(tool.markers, covariances, target);
  ASSERT_TRUE(predicted.has_value());

  const int n = static_cast<int>(tool.markers.size());
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& m : tool.markers) centroid += m;
  centroid /= n;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& m : tool.markers) scatter += (m - centroid) * (m - centroid).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> axes(scatter);
  double sum = 0.0;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d u = axes.eigenvectors().col(k);
    auto distance_sq = [&](const Eigen::Vector3d& p) {
      const Eigen::Vector3d r = p - centroid;
      return (r - r.dot(u) * u).squaredNorm();
    };
    double f_sq = 0.0;
    for (const auto& m : tool.markers) f_sq += distance_sq(m);
    sum += distance_sq(target) / (f_sq / n);
  }
  const double expected = 3.0 * sigma * sigma / n * (1.0 + sum / 3.0);
  EXPECT_NEAR(predicted->trace(), expected, 1e-9 * expected + 1e-12);
}

TEST(TargetRegistrationError, RefusesTooFewOrCollinearMarkers) {
  const Eigen::Matrix3d c = 0.01 * Eigen::Matrix3d::Identity();
  EXPECT_FALSE(PredictTargetCovariance({{0, 0, 0}, {10, 0, 0}}, {c, c}, {0, 0, 100}).has_value());
  EXPECT_FALSE(
      PredictTargetCovariance({{0, 0, 0}, {10, 0, 0}, {25, 0, 0}}, {c, c, c}, {0, 0, 100}).has_value());
  EXPECT_FALSE(PredictTargetCovariance({{0, 0, 0}, {10, 0, 0}, {0, 10, 0}}, {c, c}, {0, 0, 100}).has_value());
}

// A 5-DOF guide (NDI 8700248's spacing 0, 50, 105 mm), tip 120 mm before the first marker, on its axis.
TEST(TargetRegistrationError, FiveDofToolByHandWithIsotropicErrors) {
  // Hand derivation: the fitted line passes through the markers' centroid, whose error is sigma^2/N
  // in every direction; the line's direction tilts by angles of variance sigma^2 / sum z_i^2 about
  // the two axes across it (z_i centred: -155/3, -5/3, 160/3, sum z_i^2 = 5516.7 mm^2), moving a
  // point at L from the centroid by L times the tilt, across the line only.
  const double sigma = 0.1;
  const std::vector<double> z = {0.0, 50.0, 105.0};
  const double mean = 155.0 / 3.0;
  double sum_sq = 0.0;
  for (double zi : z) sum_sq += (zi - mean) * (zi - mean);  // 5516.67 mm^2
  const double tip_z = -120.0, length = mean - tip_z;        // 171.67 mm from the centroid
  const double along = sigma * sigma / 3.0;
  const double across = sigma * sigma * (1.0 / 3.0 + length * length / sum_sq);
  const Eigen::Isometry3d pose = SomePose();
  std::vector<Eigen::Vector3d> fitted;
  for (double zi : z) fitted.push_back(pose * Eigen::Vector3d(0, 0, zi));
  const std::vector<Eigen::Matrix3d> covariances(3, sigma * sigma * Eigen::Matrix3d::Identity());
  const auto predicted = PredictAxisTargetCovariance(fitted, covariances, pose * Eigen::Vector3d(0, 0, tip_z));
  ASSERT_TRUE(predicted);
  const Eigen::Vector3d axis = pose.linear().col(2);
  EXPECT_NEAR(axis.dot(*predicted * axis), along, 1e-9);
  EXPECT_NEAR(predicted->trace(), along + 2.0 * across, 1e-9);  // = sigma^2 (3/N + 2 L^2 / sum z_i^2)
  EXPECT_NEAR(std::sqrt(predicted->trace()), 0.1 * std::sqrt(1.0 + 2.0 * length * length / sum_sq), 1e-9);
  // The 6-DOF form cannot give it (rotation about the line is free).
  EXPECT_FALSE(PredictTargetCovariance(fitted, covariances, pose * Eigen::Vector3d(0, 0, tip_z)));
}

TEST(TargetRegistrationError, FiveDofToolMatchesMonteCarloOfTheAxisFit) {
  const std::vector<Eigen::Vector3d> markers = {{0, 0, 0}, {0, 0, 50}, {0, 0, 105}};
  const Eigen::Vector3d tip_in_tool(0, 0, -120);
  const Eigen::Isometry3d pose = SomePose();
  std::vector<Eigen::Vector3d> fitted;
  std::vector<Eigen::Matrix3d> covariances;
  for (const auto& m : markers) {
    fitted.push_back(pose * m);
    covariances.push_back(StereoLikeCovariance(0.03, 0.12, fitted.back()));
  }
  const Eigen::Vector3d tip = pose * tip_in_tool;
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  Eigen::Matrix3d empirical = Eigen::Matrix3d::Zero();
  const int trials = 20000;
  for (int k = 0; k < trials; ++k) {
    std::vector<Eigen::Vector3d> measured;
    for (std::size_t i = 0; i < fitted.size(); ++i)
      measured.push_back(fitted[i] + Eigen::Matrix3d(covariances[i].llt().matrixL()) * testing::DrawVector3(normal, rng));
    const Eigen::Vector3d e = TryFitAxisPose(markers, measured)->target_from_source * tip_in_tool - tip;
    empirical += e * e.transpose();
  }
  empirical /= trials;
  const auto predicted = PredictAxisTargetCovariance(fitted, covariances, tip);
  ASSERT_TRUE(predicted);
  EXPECT_NEAR(std::sqrt(predicted->trace()), std::sqrt(empirical.trace()), 0.03 * std::sqrt(empirical.trace()));
  EXPECT_LT((*predicted - empirical).norm(), 0.06 * empirical.norm());
}

TEST(TargetRegistrationError, FiveDofRefusesFewOrOffLineMarkers) {
  const std::vector<Eigen::Matrix3d> c2(2, Eigen::Matrix3d::Identity()), c3(3, Eigen::Matrix3d::Identity());
  EXPECT_FALSE(PredictAxisTargetCovariance({{0, 0, 0}}, {Eigen::Matrix3d::Identity()}, {0, 0, 1}));
  EXPECT_FALSE(PredictAxisTargetCovariance({{0, 0, 0}, {0, 0, 0}}, c2, {0, 0, 1}));
  EXPECT_FALSE(PredictAxisTargetCovariance({{0, 0, 0}, {0, 0, 50}, {5, 0, 100}}, c3, {0, 0, -10}));
  EXPECT_TRUE(PredictAxisTargetCovariance({{0, 0, 0}, {0, 0, 50}}, c2, {0, 0, -10}));
}

}  // namespace
}  // namespace nir
