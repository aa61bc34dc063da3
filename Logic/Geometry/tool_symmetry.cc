// Rigid coincidences between tools: for a non-degenerate base triple of the first tool, every ordered
// triple of the second with the same side lengths induces a motion (Kabsch fit of the triple, Arun et al.
// 1987); the motion is kept when it maps every marker onto a distinct marker of the second tool within the
// tolerance. This is the classic congruence test by base triples (Alt, Mehlhorn, Wagner & Welzl 1988).
#include "Geometry/tool_symmetry.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <set>

#include <Eigen/Geometry>

#include "Geometry/rigid_fit.h"

namespace nir {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// The triple of markers spanning the largest triangle: the best-conditioned base.
std::array<int, 3> BaseTriple(const std::vector<Eigen::Vector3d>& m) {
  std::array<int, 3> best{0, 1, 2};
  double best_area = -1.0;
  const int n = static_cast<int>(m.size());
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      for (int c = b + 1; c < n; ++c) {
        const double area = (m[b] - m[a]).cross(m[c] - m[a]).norm();
        if (area > best_area) best_area = area, best = {a, b, c};
      }
  return best;
}

std::vector<double> SegmentLengths(const ToolDefinition& tool) {
  std::vector<double> d;
  for (std::size_t a = 0; a < tool.markers.size(); ++a)
    for (std::size_t b = a + 1; b < tool.markers.size(); ++b) d.push_back((tool.markers[a] - tool.markers[b]).norm());
  return d;
}

double DirectedSeparation(const std::vector<double>& from, const std::vector<double>& to) {
  double worst = 0.0;
  for (double d : from) {
    double nearest = std::numeric_limits<double>::infinity();
    for (double e : to) nearest = std::min(nearest, std::abs(d - e));
    worst = std::max(worst, nearest);
  }
  return worst;
}

// Facing fields of a coincidence under second_from_first.
void SetFacing(const ToolDefinition& first, const ToolDefinition& second, RigidCoincidence* c) {
  if (first.facing && second.facing) {
    const Eigen::Vector3d moved_facing = c->second_from_first.linear() * *first.facing;
    c->facing_angle_deg = std::acos(std::clamp(moved_facing.dot(*second.facing), -1.0, 1.0)) * kRadToDeg;
    c->facing_distinguishes = c->facing_angle_deg > 90.0;
  } else {
    c->facing_angle_deg = std::numeric_limits<double>::quiet_NaN();
  }
}

// A 5-DOF tool (markers on its Z axis, axis_pose.h) coincides with another tool wherever its markers
// land on distinct markers of the other with the first one on some marker q_i and the farthest on
// some q_j: the line q_i q_j then carries the whole tool, whatever the roll. The other tool may have
// more markers (the 5-DOF tool is seen in a line of a larger tool) but not fewer.
std::vector<RigidCoincidence> FindAxisCoincidences(const ToolDefinition& first, const ToolDefinition& second,
                                                   double tolerance_mm, bool exclude_identity) {
  std::vector<RigidCoincidence> found;
  const auto& p = first.markers;
  const auto& q = second.markers;
  const int m = static_cast<int>(p.size()), n = static_cast<int>(q.size());
  if (m < 2 || n < m || (second.dof == 5 && n != m)) return found;
  int far = 0;
  for (int a = 1; a < m; ++a)
    if (std::abs(p[a].z() - p[0].z()) > std::abs(p[far].z() - p[0].z())) far = a;
  const double span = p[far].z() - p[0].z();
  std::set<std::vector<int>> seen;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (i == j || std::abs((q[j] - q[i]).norm() - std::abs(span)) > 2.0 * tolerance_mm) continue;
      const Eigen::Vector3d direction = (q[j] - q[i]).normalized() * (span < 0 ? -1.0 : 1.0);
      Eigen::Isometry3d second_from_first = Eigen::Isometry3d::Identity();
      second_from_first.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), direction).toRotationMatrix();
      second_from_first.translation() = q[i] - second_from_first.linear() * Eigen::Vector3d(0, 0, p[0].z());
      std::vector<int> permutation(m, -1);
      std::vector<bool> used(n, false);
      double worst = 0.0, sum_sq = 0.0;
      for (int a = 0; a < m && worst <= tolerance_mm; ++a) {
        const Eigen::Vector3d moved = second_from_first * Eigen::Vector3d(0, 0, p[a].z());
        int nearest = -1;
        double nearest_distance = std::numeric_limits<double>::infinity();
        for (int b = 0; b < n; ++b)
          if (double d = (moved - q[b]).norm(); !used[b] && d < nearest_distance) nearest_distance = d, nearest = b;
        worst = std::max(worst, nearest_distance);
        if (nearest >= 0) permutation[a] = nearest, used[nearest] = true, sum_sq += nearest_distance * nearest_distance;
      }
      if (worst > tolerance_mm || !seen.insert(permutation).second) continue;
      bool identity = n == m;
      for (int a = 0; a < m; ++a) identity = identity && permutation[a] == a;
      if (exclude_identity && identity) continue;
      RigidCoincidence c;
      c.first = first.name;
      c.second = second.name;
      c.second_from_first = second_from_first;
      c.permutation = permutation;
      c.rms_mm = std::sqrt(sum_sq / m);
      SetFacing(first, second, &c);
      found.push_back(c);
    }
  return found;
}

}  // namespace

std::vector<RigidCoincidence> FindRigidCoincidences(const ToolDefinition& first,
                                                    const ToolDefinition& second,
                                                    double tolerance_mm, bool exclude_identity) {
  if (first.dof == 5) return FindAxisCoincidences(first, second, tolerance_mm, exclude_identity);
  std::vector<RigidCoincidence> found;
  if (second.dof == 5) return found;  // a triangle never lies on a line (the other order finds the reverse)
  const auto& p = first.markers;
  const auto& q = second.markers;
  if (p.size() != q.size() || p.size() < 3) return found;
  const int n = static_cast<int>(p.size());
  const auto base = BaseTriple(p);
  auto dist = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return (a - b).norm(); };
  const double d01 = dist(p[base[0]], p[base[1]]), d02 = dist(p[base[0]], p[base[2]]),
               d12 = dist(p[base[1]], p[base[2]]);
  const double side_tolerance = 2.0 * tolerance_mm;
  std::set<std::vector<int>> seen;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (j == i || std::abs(dist(q[i], q[j]) - d01) > side_tolerance) continue;
      for (int k = 0; k < n; ++k) {
        if (k == i || k == j) continue;
        if (std::abs(dist(q[i], q[k]) - d02) > side_tolerance ||
            std::abs(dist(q[j], q[k]) - d12) > side_tolerance) {
          continue;
        }
        // A triple that is degenerate in floating point (BaseTriple picks the best-spread one; this
        // guards what rounding leaves of it) cannot place the tool: no coincidence there.
        const std::optional<RigidFitResult> fitted =
            TryFitRigid({p[base[0]], p[base[1]], p[base[2]]}, {q[i], q[j], q[k]}, {}, nullptr);
        if (!fitted) continue;
        const RigidFitResult& triple = *fitted;
        // Every marker must land on a distinct marker of the second tool.
        std::vector<int> permutation(n, -1);
        std::vector<bool> used(n, false);
        bool ok = true;
        for (int a = 0; a < n && ok; ++a) {
          const Eigen::Vector3d moved = triple.target_from_source * p[a];
          int nearest = -1;
          double nearest_distance = std::numeric_limits<double>::infinity();
          for (int b = 0; b < n; ++b) {
            if (double d = dist(moved, q[b]); d < nearest_distance) nearest_distance = d, nearest = b;
          }
          if (nearest_distance > side_tolerance || used[nearest]) ok = false;
          else permutation[a] = nearest, used[nearest] = true;
        }
        if (!ok || !seen.insert(permutation).second) continue;
        std::vector<Eigen::Vector3d> target(n);
        for (int a = 0; a < n; ++a) target[a] = q[permutation[a]];
        const std::optional<RigidFitResult> full = TryFitRigid(p, target, {}, nullptr);
        if (!full) continue;
        const RigidFitResult& fit = *full;
        double worst = 0.0;
        for (double r : fit.residuals) worst = std::max(worst, r);
        if (worst > tolerance_mm) continue;
        bool identity = true;
        for (int a = 0; a < n; ++a) identity = identity && permutation[a] == a;
        if (exclude_identity && identity) continue;
        RigidCoincidence c;
        c.first = first.name;
        c.second = second.name;
        c.second_from_first = fit.target_from_source;
        c.permutation = permutation;
        c.rms_mm = fit.rms_mm;
        SetFacing(first, second, &c);
        found.push_back(c);
      }
    }
  return found;
}

ToolSetReport CheckToolSet(const std::vector<ToolDefinition>& tools, double tolerance_mm) {
  ToolSetReport report;
  for (std::size_t a = 0; a < tools.size(); ++a) {
    for (auto& c : FindRigidCoincidences(tools[a], tools[a], tolerance_mm, true)) {
      report.self_symmetries.push_back(std::move(c));
    }
    for (std::size_t b = a + 1; b < tools.size(); ++b) {
      auto coincidences = FindRigidCoincidences(tools[a], tools[b], tolerance_mm, false);
      // A 5-DOF tool can also be seen in a line of markers of a larger 6-DOF tool.
      if (tools[b].dof == 5 && tools[a].dof == 6)
        for (auto& c : FindRigidCoincidences(tools[b], tools[a], tolerance_mm, false)) coincidences.push_back(std::move(c));
      ToolPairReport pair;
      pair.first = tools[a].name;
      pair.second = tools[b].name;
      pair.congruent = !coincidences.empty();
      const auto da = SegmentLengths(tools[a]), db = SegmentLengths(tools[b]);
      pair.smallest_distinguishing_difference_mm = std::max(DirectedSeparation(da, db), DirectedSeparation(db, da));
      report.pairs.push_back(pair);
      for (auto& c : coincidences) report.coincidences.push_back(std::move(c));
    }
  }
  return report;
}

}  // namespace nir
