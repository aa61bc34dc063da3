// Stereo correspondence candidates: every left/right detection pair that satisfies the epipolar
// constraint (Hartley & Zisserman, "Multiple View Geometry", 9.6: x_r^T E x_l = 0) within a tolerance,
// triangulated. Ghosts (pairs of two different markers that happen to lie on one epipolar plane) are
// kept on purpose: the recognizer decides which explanation is consistent.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "Detection/marker_observation.h"
#include "Geometry/stereo_rig.h"
#include "Geometry/triangulation.h"

namespace nir {

struct StereoCandidate {
  int left = -1;                 // index into the left detections
  int right = -1;                // index into the right detections
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // tracker (left camera) frame, mm
  double epipolar_px = 0.0;      // |distance| of the right centre to the left centre's epipolar line
  double sigma_mm = 0.0;         // 1-sigma position uncertainty (depth dominated), mm
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // of point, mm^2 (TriangulationCovariance)
};

struct CandidateOptions {
  double epipolar_tolerance_px = 1.0;
  double min_depth_mm = 200.0;   // candidates nearer or farther than this are dropped
  double max_depth_mm = 6000.0;
  // Centre uncertainty used when a detection reports sigma_px = 0.
  double default_sigma_px = 0.1;
  TriangulationMethod method = TriangulationMethod::kOptimal;
  // False: StereoCandidate::covariance is left zero (for candidates only a stray point is made of).
  bool covariance = true;
};

// First-order covariance of a point triangulated from two views with isotropic centre noise sigma_px:
// the inverse of the summed Fisher information J^T J / sigma^2 of the two projections, J the Jacobian
// of pixel position with respect to the point through pinhole and lens (Hartley & Zisserman, "Multiple
// View Geometry", 5.2.6 and 12.6; Foerstner & Wrobel, "Photogrammetric Computer Vision", 2016, 13.2).
Eigen::Matrix3d TriangulationCovariance(const StereoRig& rig, const Eigen::Vector3d& point_left,
                                        double sigma_left_px, double sigma_right_px);

// All pairs within the tolerance, in front of both cameras, within the depth range. With masks, only
// the detections whose entry is true take part.
std::vector<StereoCandidate> FindStereoCandidates(const StereoRig& rig, const ViewDetections& left,
                                                  const ViewDetections& right,
                                                  const CandidateOptions& options,
                                                  const std::vector<bool>* left_mask = nullptr,
                                                  const std::vector<bool>* right_mask = nullptr);

// The candidate of one left/right pair, empty when it fails the epipolar tolerance, lies behind a
// camera or outside the depth range.
std::optional<StereoCandidate> MakeStereoCandidate(const StereoRig& rig, const ViewDetections& left,
                                                   const ViewDetections& right, int l, int r,
                                                   const CandidateOptions& options);

// Points for the detections no tool claimed: candidates whose two detections are both unused, taken
// by increasing epipolar distance so that each detection is used at most once.
std::vector<Eigen::Vector3d> StrayMarkers(const std::vector<StereoCandidate>& candidates,
                                          std::vector<bool> left_used, std::vector<bool> right_used);

}  // namespace nir
