// The pose from points and rays against its truth: exact observations give back the true pose from a
// perturbed start; the predicted tip covariance matches a Monte Carlo of the same fit with observations
// perturbed by their stated errors; a ray adds information; underdetermined sets are refused.
#include "Reconstruction/ray_constrained_pose.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <limits>
#include <random>

#include "Geometry/tool_definition.h"
#include "Testing/random_draws.h"

namespace nir {
namespace {

Eigen::Isometry3d TruePose() {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(2.6, Eigen::Vector3d(0.1, 1.0, 0.2).normalized()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(120.0, -40.0, 1600.0);
  return pose;
}

const Eigen::Vector3d kLeftCamera(0.0, 0.0, 0.0);
const Eigen::Vector3d kRightCamera(430.0, 0.0, 0.0);  // the paper rig's baseline

// Triangulation-like covariance: lateral sigma across, depth sigma along the line of sight.
Eigen::Matrix3d DepthCovariance(const Eigen::Vector3d& point, double lateral, double depth) {
  const Eigen::Vector3d d = point.normalized();
  return lateral * lateral * (Eigen::Matrix3d::Identity() - d * d.transpose()) + depth * depth * d * d.transpose();
}

struct Observations {
  std::vector<PointObservation> points;
  std::vector<RayObservation> rays;
};

// Tool A's markers 0-3 triangulated, markers 4 and 5 seen by the right and the left camera alone.
Observations ExactObservations(const ToolDefinition& tool, const Eigen::Isometry3d& pose) {
  Observations o;
  for (int m = 0; m < 4; ++m) {
    const Eigen::Vector3d x = pose * tool.markers[m];
    o.points.push_back({tool.markers[m], x, DepthCovariance(x, 0.01, 0.06)});
  }
  for (int m = 4; m < 6; ++m) {
    const Eigen::Vector3d camera = m == 4 ? kRightCamera : kLeftCamera;
    o.rays.push_back({tool.markers[m], camera, (pose * tool.markers[m] - camera).normalized(), 1e-5});
  }
  return o;
}

Eigen::Isometry3d Perturbed(const Eigen::Isometry3d& pose) {
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
  delta.linear() = Eigen::AngleAxisd(0.03, Eigen::Vector3d(1.0, -0.5, 0.3).normalized()).toRotationMatrix();
  delta.translation() = Eigen::Vector3d(3.0, -2.0, 5.0);
  return delta * pose;
}

TEST(RayConstrainedPose, ExactObservationsGiveTheTruePose) {
  const ToolDefinition tool = PaperTool('A');
  const Eigen::Isometry3d truth = TruePose();
  const Observations o = ExactObservations(tool, truth);
  const auto fit = FitPoseWithRays(o.points, o.rays, Perturbed(truth));
  ASSERT_TRUE(fit.has_value());
  EXPECT_LT((fit->tracker_from_tool * *tool.tip - truth * *tool.tip).norm(), 1e-6);
  EXPECT_LT((fit->tracker_from_tool.linear() - truth.linear()).norm(), 1e-9);
  for (double r : fit->point_residuals_mm) EXPECT_LT(r, 1e-6);
  for (double r : fit->ray_residuals_mm) EXPECT_LT(r, 1e-6);
}

TEST(RayConstrainedPose, ThreePointsAndThreeRaysFixThePose) {
  // The case it exists for: three markers seen by both cameras, three by one each.
  const ToolDefinition tool = PaperTool('B');
  const Eigen::Isometry3d truth = TruePose();
  Observations o;
  for (int m = 0; m < 3; ++m) {
    const Eigen::Vector3d x = truth * tool.markers[m];
    o.points.push_back({tool.markers[m], x, DepthCovariance(x, 0.01, 0.06)});
  }
  for (int m = 3; m < 6; ++m) {
    const Eigen::Vector3d camera = m % 2 ? kRightCamera : kLeftCamera;
    o.rays.push_back({tool.markers[m], camera, (truth * tool.markers[m] - camera).normalized(), 1e-5});
  }
  const auto fit = FitPoseWithRays(o.points, o.rays, Perturbed(truth));
  ASSERT_TRUE(fit.has_value());
  EXPECT_LT((fit->tracker_from_tool * *tool.tip - truth * *tool.tip).norm(), 1e-6);
}

TEST(RayConstrainedPose, PredictedTipCovarianceMatchesMonteCarlo) {
  const ToolDefinition tool = PaperTool('A');
  const Eigen::Isometry3d truth = TruePose();
  const Observations exact = ExactObservations(tool, truth);
  const auto reference = FitPoseWithRays(exact.points, exact.rays, truth);
  ASSERT_TRUE(reference.has_value());
  const Eigen::Matrix3d predicted = CarriedPointCovariance(*reference, *tool.tip);

  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  const int trials = 5000;
  Eigen::Matrix3d empirical = Eigen::Matrix3d::Zero();
  for (int k = 0; k < trials; ++k) {
    Observations o = exact;
    for (auto& p : o.points) {
      const Eigen::Matrix3d l = p.covariance.llt().matrixL();
      p.point += l * testing::DrawVector3(normal, rng);
    }
    for (auto& r : o.rays) {
      const Eigen::Vector3d across1 = r.direction.unitOrthogonal();
      const Eigen::Vector3d across2 = r.direction.cross(across1);
      const double along2 = normal(rng);  // the second first (random_draws.h)
      const double along1 = normal(rng);
      r.direction = (r.direction + r.sigma_rad * (along1 * across1 + along2 * across2)).normalized();
    }
    const auto fit = FitPoseWithRays(o.points, o.rays, truth);
    ASSERT_TRUE(fit.has_value());
    const Eigen::Vector3d e = fit->tracker_from_tool * *tool.tip - truth * *tool.tip;
    empirical += e * e.transpose();
  }
  empirical /= trials;
  // RMS to 4 % (the Monte Carlo's standard error of the trace is about 1.5 % here).
  EXPECT_NEAR(std::sqrt(predicted.trace()), std::sqrt(empirical.trace()), 0.04 * std::sqrt(empirical.trace()));
}

TEST(RayConstrainedPose, ARayReducesThePredictedTipError) {
  const ToolDefinition tool = PaperTool('A');
  const Eigen::Isometry3d truth = TruePose();
  const Observations o = ExactObservations(tool, truth);
  const auto without = FitPoseWithRays(o.points, {}, truth);
  const auto with = FitPoseWithRays(o.points, o.rays, truth);
  ASSERT_TRUE(without && with);
  const double rms_without = std::sqrt(CarriedPointCovariance(*without, *tool.tip).trace());
  const double rms_with = std::sqrt(CarriedPointCovariance(*with, *tool.tip).trace());
  EXPECT_LT(rms_with, 0.95 * rms_without) << rms_with << " vs " << rms_without;
}

TEST(RayConstrainedPose, RefusesUnderdeterminedOrInvalidObservations) {
  const ToolDefinition tool = PaperTool('A');
  const Eigen::Isometry3d truth = TruePose();
  const Observations o = ExactObservations(tool, truth);
  // Two points: free to turn about the line through them.
  EXPECT_FALSE(FitPoseWithRays({o.points[0], o.points[1]}, {}, truth).has_value());
  // Three collinear points.
  std::vector<PointObservation> collinear;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d model(20.0 * k, 0.0, 0.0);
    collinear.push_back({model, truth * model, Eigen::Matrix3d::Identity() * 0.01});
  }
  EXPECT_FALSE(FitPoseWithRays(collinear, {}, truth).has_value());
  // A marker behind the camera whose ray it is.
  Observations behind = o;
  behind.rays[0].direction = -behind.rays[0].direction;
  EXPECT_FALSE(FitPoseWithRays(behind.points, behind.rays, truth).has_value());
  // NaN in a ray or a point.
  Observations nan = o;
  nan.rays[0].direction.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(FitPoseWithRays(nan.points, nan.rays, truth).has_value());
  nan = o;
  nan.points[1].point.y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(FitPoseWithRays(nan.points, nan.rays, truth).has_value());
  // A singular point covariance.
  Observations singular = o;
  singular.points[0].covariance.setZero();
  EXPECT_FALSE(FitPoseWithRays(singular.points, singular.rays, truth).has_value());
}

}  // namespace
}  // namespace nir
