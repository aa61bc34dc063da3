// The paper's recognizer: Wang, Zhong & Zhu, "A near-infrared binocular system for optical instrument
// tracking", Infrared and Laser Engineering 2022, sec. 2.4 (eq. 9-13, Fig. 6-8, Tables 2-3) and
// sec. 2.5 (eq. 14-17, via Geometry's TriangulationMethod::kPaperClosedForm).
#include "Recognition/paper_recognizer.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

#include "Geometry/triangulation.h"
#include "Recognition/stereo_candidates.h"

namespace nir {
namespace {

struct Side {
  int middle;
  int end_a, end_b;
  bool HasEnd(int i) const { return end_a == i || end_b == i; }
  int OtherEnd(int i) const { return end_a == i ? end_b : end_a; }
};

double Cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

double DistanceToSegmentLine(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                             const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double t = (p - a).dot(ab) / ab.squaredNorm();
  if (t < 0.0 || t > 1.0) return std::numeric_limits<double>::infinity();
  return (a + t * ab - p).norm();
}

char TypeFromRatios(double l1_over_l2, double l3_over_l4) {
  if (l1_over_l2 > 1.0 && l3_over_l4 > 1.0) return 'A';
  if (l1_over_l2 < 1.0 && l3_over_l4 < 1.0) return 'B';
  if (l1_over_l2 > 1.0 && l3_over_l4 < 1.0) return 'C';
  return '?';
}

}  // namespace

double PaperPlaneResidual(const std::array<Eigen::Vector2d, 3>& normalized, double focal_mm) {
  // Eq. (10)-(11): image points {x_i, y_i, f}; their rays meet z = 0.5 f and z = 4 f at t = 0.5 and 4.
  std::array<Eigen::Vector3d, 3> image;
  for (int i = 0; i < 3; ++i) image[i] = focal_mm * normalized[i].homogeneous();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : image) centroid += (0.5 + 4.0) * p;
  centroid /= 6.0;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : image)
    for (double t : {0.5, 4.0}) {
      const Eigen::Vector3d d = t * p - centroid;
      scatter += d * d.transpose();
    }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  solver.computeDirect(scatter);
  const Eigen::Vector3d normal = solver.eigenvectors().col(0);
  double sum = 0.0;
  for (const auto& p : image) sum += std::pow((p - centroid).dot(normal), 2);
  return sum;
}

char PaperToolType(const ToolDefinition& tool) {
  const auto& m = tool.markers;
  if (m.size() != 6) return '?';
  constexpr double kTolerance = 1.0;  // mm
  if ((m[0] - 0.5 * (m[1] + m[5])).norm() > kTolerance) return '?';
  if (DistanceToSegmentLine(m[2], m[1], m[3]) > kTolerance) return '?';
  if (DistanceToSegmentLine(m[4], m[3], m[5]) > kTolerance) return '?';
  return TypeFromRatios((m[1] - m[2]).norm() / (m[2] - m[3]).norm(),
                        (m[3] - m[4]).norm() / (m[4] - m[5]).norm());
}

struct PaperRecognizer::Impl {
  StereoRig rig;
  std::vector<ToolDefinition> tools;
  PaperRecognizerOptions options;
  std::map<char, int> tool_of_type;  // configured tool index by paper type
};

PaperRecognizer::PaperRecognizer(const StereoRig& rig, const std::vector<ToolDefinition>& tools,
                                 PaperRecognizerOptions options)
    : impl_(std::make_unique<Impl>()) {
  if (tools.empty()) throw std::invalid_argument("PaperRecognizer: no tools configured");
  impl_->rig = rig;
  impl_->tools = tools;
  impl_->options = options;
  for (std::size_t t = 0; t < tools.size(); ++t) {
    const char type = PaperToolType(tools[t]);
    if (type == '?') continue;
    if (impl_->tool_of_type.count(type))
      throw std::invalid_argument("PaperRecognizer: tools " + tools[impl_->tool_of_type[type]].name +
                                  " and " + tools[t].name + " are both of the paper's type " +
                                  std::string(1, type));
    impl_->tool_of_type[type] = static_cast<int>(t);
  }
}

PaperRecognizer::~PaperRecognizer() = default;

PaperViewResult PaperRecognizer::RecognizeView(const ViewDetections& view, bool left) const {
  const PaperRecognizerOptions& o = impl_->options;
  const CameraModel& camera = left ? impl_->rig.left : impl_->rig.right;
  const double focal_mm = camera.focal_px() * o.pixel_unit;
  const int n = static_cast<int>(view.markers.size());
  std::vector<Eigen::Vector2d> x(n);
  std::vector<Eigen::Vector3d> ray(n);
  for (int i = 0; i < n; ++i) {
    x[i] = view.markers[i].normalized;
    ray[i] = x[i].homogeneous().normalized();
  }
  PaperViewResult result;
  std::vector<Side> symmetric, asymmetric;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      for (int k = j + 1; k < n; ++k) {
        ++result.triplets_tested;
        if (PaperPlaneResidual({x[i], x[j], x[k]}, focal_mm) >= o.plane_threshold) continue;
        ++result.sides_accepted;
        // The middle point lies between the two others: the ends are the farthest pair.
        const double d_ij = (x[i] - x[j]).squaredNorm(), d_ik = (x[i] - x[k]).squaredNorm(),
                     d_jk = (x[j] - x[k]).squaredNorm();
        Side side;
        if (d_ij >= d_ik && d_ij >= d_jk) side = {k, i, j};
        else if (d_ik >= d_jk) side = {j, i, k};
        else side = {i, j, k};
        const double angle_a = std::acos(std::clamp(ray[side.middle].dot(ray[side.end_a]), -1.0, 1.0));
        const double angle_b = std::acos(std::clamp(ray[side.middle].dot(ray[side.end_b]), -1.0, 1.0));
        const double larger = std::max(angle_a, angle_b);
        if (larger <= 0.0) continue;
        const double sigma = std::min(angle_a, angle_b) / larger;
        if (sigma > o.symmetric_min && sigma < o.symmetric_max) {
          symmetric.push_back(side);
          ++result.symmetric_sides;
        } else if (sigma > o.asymmetric_min && sigma < o.asymmetric_max) {
          asymmetric.push_back(side);
          ++result.asymmetric_sides;
        }
      }
  std::set<std::array<int, 6>> seen;
  for (const Side& s : symmetric)
    for (const Side& u : asymmetric) {
      if (!u.HasEnd(s.end_a)) continue;
      const int vertex = u.OtherEnd(s.end_a);  // A4 candidate
      for (const Side& v : asymmetric) {
        if (&v == &u || !v.HasEnd(s.end_b) || v.OtherEnd(s.end_b) != vertex) continue;
        const std::array<int, 6> points{s.middle, s.end_a, s.end_b, vertex, u.middle, v.middle};
        if (std::set<int>(points.begin(), points.end()).size() != 6) continue;
        // Fig. 8a: counter-clockwise numbering seen from the facing side; in image coordinates
        // (y down) A2 is the end with (A2 - A1) x (A4 - A1) < 0.
        const int a1 = s.middle, a4 = vertex;
        const bool a_is_a2 = Cross2(x[s.end_a] - x[a1], x[a4] - x[a1]) < 0.0;
        const int a2 = a_is_a2 ? s.end_a : s.end_b;
        const int a6 = a_is_a2 ? s.end_b : s.end_a;
        const int a3 = a_is_a2 ? u.middle : v.middle;  // on the side A2-A4
        const int a5 = a_is_a2 ? v.middle : u.middle;  // on the side A4-A6
        PaperViewTool tool;
        tool.markers = {a1, a2, a3, a4, a5, a6};
        if (!seen.insert(tool.markers).second) continue;
        tool.type = TypeFromRatios((x[a2] - x[a3]).norm() / (x[a3] - x[a4]).norm(),
                                   (x[a4] - x[a5]).norm() / (x[a5] - x[a6]).norm());
        if (tool.type != '?') result.tools.push_back(tool);
      }
    }
  return result;
}

FrameMatches PaperRecognizer::Recognize(const ViewDetections& left, const ViewDetections& right) {
  const PaperViewResult in_left = RecognizeView(left, true);
  const PaperViewResult in_right = RecognizeView(right, false);
  FrameMatches result;
  std::vector<bool> left_used(left.markers.size(), false), right_used(right.markers.size(), false);
  for (const auto& [type, tool_index] : impl_->tool_of_type) {
    // Matching by type and order (sec. 2.4). When a view holds several groups of one type (false
    // sides from other markers), the paper does not say which to take: every left/right pairing is
    // triangulated and kept only if its inter-marker distances are the tool's; a unique survivor is
    // the match, several mean not visible.
    const ToolDefinition& tool = impl_->tools[tool_index];
    std::vector<ToolMatch> survivors;
    for (const auto& l : in_left.tools) {
      if (l.type != type) continue;
      for (const auto& r : in_right.tools) {
        if (r.type != type) continue;
        ToolMatch match;
        match.tool = tool_index;
        match.markers.resize(6);
        for (int m = 0; m < 6; ++m) {
          const int li = l.markers[m], ri = r.markers[m];
          const TriangulatedPoint p =
              Triangulate(left.markers[li].normalized, right.markers[ri].normalized,
                          impl_->rig.right_from_left, TriangulationMethod::kPaperClosedForm);
          match.markers[m].left = li;
          match.markers[m].right = ri;
          match.markers[m].point = p.point_left;
        }
        bool consistent = true;
        for (int a = 0; a < 6 && consistent; ++a)
          for (int b = a + 1; b < 6 && consistent; ++b) {
            const double measured = (*match.markers[a].point - *match.markers[b].point).norm();
            const double expected = (tool.markers[a] - tool.markers[b]).norm();
            consistent = std::abs(measured - expected) <= impl_->options.distance_tolerance_mm;
          }
        if (consistent) survivors.push_back(std::move(match));
      }
    }
    if (survivors.size() != 1) continue;
    for (const MarkerMatch& m : survivors[0].markers) {
      left_used[m.left] = true;
      right_used[m.right] = true;
    }
    result.tools.push_back(std::move(survivors[0]));
  }
  std::sort(result.tools.begin(), result.tools.end(),
            [](const ToolMatch& a, const ToolMatch& b) { return a.tool < b.tool; });
  CandidateOptions candidate_options;
  candidate_options.epipolar_tolerance_px = impl_->options.epipolar_tolerance_px > 0.0
                                                ? impl_->options.epipolar_tolerance_px
                                                : impl_->rig.epipolar_tolerance_px();
  result.stray_markers = StrayMarkers(FindStereoCandidates(impl_->rig, left, right, candidate_options),
                                      left_used, right_used);
  return result;
}

}  // namespace nir
