// Pose hypotheses of the default recognizer (default_recognizer_impl.h): triple distance signatures
// seed rigid fits (Arun, Huang & Blostein 1987; seeds in closed form, Horn 1987), completed with the
// other markers and gated on residuals and the facing side. Base triples by greedy set cover
// (Chvatal 1979). Interpretation-tree matching of rigid point sets after Grimson & Lozano-Perez,
// "Localizing overlapping parts by searching the interpretation tree", PAMI 1987.
#include "Recognition/default_recognizer_impl.h"

#include "Geometry/axis_pose.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>
#include <optional>
#include <tuple>
#include <utility>

namespace nir {
namespace default_recognition {

// Well-conditioned (non-collinear) triples, best conditioned first.
std::vector<std::pair<double, std::array<int, 3>>> ScoredTriples(const std::vector<Eigen::Vector3d>& markers) {
  std::vector<std::pair<double, std::array<int, 3>>> scored;
  const int n = static_cast<int>(markers.size());
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      for (int c = b + 1; c < n; ++c) {
        const Eigen::Vector3d ab = markers[b] - markers[a], ac = markers[c] - markers[a],
                              bc = markers[c] - markers[b];
        const double twice_area = ab.cross(ac).norm();
        const double longest = std::max({ab.norm(), ac.norm(), bc.norm()});
        const double smallest_height = twice_area / longest;
        if (smallest_height < 5.0) continue;  // collinear or nearly: no stable pose from it
        scored.push_back({smallest_height, {a, b, c}});
      }
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& x, const auto& y) { return x.first > y.first; });
  return scored;
}

// Base triples to seed hypotheses from: a greedy set cover such that every set of min_visible
// markers (the fewest a tool may be seen with) contains a base triple, so any visible subset seeds
// its hypothesis (Chvatal 1979, greedy set cover). Falls back to the best conditioned triples when
// there are too many subsets to enumerate.
std::vector<std::array<int, 3>> BaseTriples(const std::vector<Eigen::Vector3d>& markers, int min_visible) {
  const auto scored = ScoredTriples(markers);
  const int n = static_cast<int>(markers.size());
  const int k = std::clamp(min_visible, 3, n);
  double subsets = 1.0;
  for (int i = 0; i < k; ++i) subsets = subsets * (n - i) / (i + 1);
  std::vector<std::array<int, 3>> triples;
  if (subsets > 20000.0 || n > 32) {  // too many to enumerate, or beyond a 32-bit mask
    for (const auto& s : scored) {
      if (static_cast<int>(triples.size()) >= kMaxBaseTriples) break;
      triples.push_back(s.second);
    }
    return triples;
  }
  // Every k-subset as a bit mask.
  std::vector<std::uint32_t> uncovered;
  std::vector<int> pick(k);
  for (int i = 0; i < k; ++i) pick[i] = i;
  while (true) {
    std::uint32_t mask = 0;
    for (int i : pick) mask |= 1u << i;
    uncovered.push_back(mask);
    int i = k - 1;
    while (i >= 0 && pick[i] == n - k + i) --i;
    if (i < 0) break;
    ++pick[i];
    for (int j = i + 1; j < k; ++j) pick[j] = pick[j - 1] + 1;
  }
  auto triple_mask = [](const std::array<int, 3>& t) {
    return (1u << t[0]) | (1u << t[1]) | (1u << t[2]);
  };
  // Which triples each subset contains, and how many uncovered subsets each triple would cover.
  std::vector<std::vector<int>> contained(uncovered.size());
  std::vector<int> gain(scored.size(), 0);
  for (std::size_t u = 0; u < uncovered.size(); ++u)
    for (std::size_t t = 0; t < scored.size(); ++t) {
      const std::uint32_t m = triple_mask(scored[t].second);
      if ((m & uncovered[u]) == m) {
        contained[u].push_back(static_cast<int>(t));
        ++gain[t];
      }
    }
  std::vector<bool> covered(uncovered.size(), false);
  // Subsets without any well-conditioned triple (e.g. all collinear) can never be seeded.
  for (std::size_t u = 0; u < uncovered.size(); ++u) covered[u] = contained[u].empty();
  // A seed's pose predicts the other markers: prefer well-conditioned triples (weight saturates at a
  // 25 mm smallest height).
  auto weight = [&](int t) { return gain[t] * std::min(1.0, scored[t].first / 25.0); };
  while (true) {
    int best = -1;
    for (std::size_t t = 0; t < scored.size(); ++t)
      if (gain[t] > 0 && (best < 0 || weight(static_cast<int>(t)) > weight(best))) best = static_cast<int>(t);
    if (best < 0) break;
    triples.push_back(scored[best].second);
    const std::uint32_t m = triple_mask(scored[best].second);
    for (std::size_t u = 0; u < uncovered.size(); ++u) {
      if (covered[u] || (m & uncovered[u]) != m) continue;
      covered[u] = true;
      for (int t : contained[u]) --gain[t];
    }
  }
  return triples;
}

// Seeds of a 5-DOF tool (markers on a line, Geometry/axis_pose.h): every triple, the widest first, so
// that any min_visible of its markers hold one.
std::vector<std::array<int, 3>> AxisTriples(const std::vector<Eigen::Vector3d>& markers) {
  std::vector<std::pair<double, std::array<int, 3>>> scored;
  const int n = static_cast<int>(markers.size());
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      for (int c = b + 1; c < n; ++c)
        scored.push_back({std::max({std::abs(markers[a].z() - markers[b].z()), std::abs(markers[a].z() - markers[c].z()),
                                    std::abs(markers[b].z() - markers[c].z())}),
                          {a, b, c}});
  std::stable_sort(scored.begin(), scored.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
  std::vector<std::array<int, 3>> triples;
  for (const auto& s : scored)
    if (static_cast<int>(triples.size()) < kMaxBaseTriples) triples.push_back(s.second);
  return triples;
}

}  // namespace default_recognition

using namespace default_recognition;

bool DefaultRecognizer::Impl::FacesCameras(const ToolModel& model, const Hypothesis& h) const {
  if (!model.definition->facing) return true;
  const Eigen::Vector3d facing = (h.tracker_from_tool.linear() * *model.definition->facing).normalized();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int m = 0; m < model.marker_count; ++m)
    if (h.assignment[m] >= 0) centre += candidates[h.assignment[m]].point;
  centre /= h.count;
  for (const Eigen::Vector3d& camera : {Eigen::Vector3d(Eigen::Vector3d::Zero()), right_centre}) {
    const Eigen::Vector3d to_camera = (camera - centre).normalized();
    if (facing.dot(to_camera) < min_facing_cos) return false;
  }
  return true;
}

// Assigns every tool marker to the nearest candidate (among `pool`) within its tolerance, each
// candidate and each detection at most once, nearest first.
std::vector<int> DefaultRecognizer::Impl::Assign(const ToolModel& model, const Eigen::Isometry3d& tracker_from_tool,
                                                 const std::vector<int>& pool) const {
  std::vector<std::tuple<double, int, int>> options_list;
  for (int m = 0; m < model.marker_count; ++m) {
    const Eigen::Vector3d predicted = tracker_from_tool * model.definition->markers[m];
    for (int c : pool) {
      const double d = (candidates[c].point - predicted).norm();
      if (d <= Tolerance(c)) options_list.push_back({d, m, c});
    }
  }
  std::sort(options_list.begin(), options_list.end());
  std::vector<int> assignment(model.marker_count, -1);
  std::vector<int> taken;
  for (const auto& [d, m, c] : options_list) {
    if (assignment[m] >= 0) continue;
    bool conflict = false;
    for (int t : taken)
      if (t == c || SharesDetection(candidates[t], candidates[c])) {
        conflict = true;
        break;
      }
    if (conflict) continue;
    assignment[m] = c;
    taken.push_back(c);
  }
  return assignment;
}

// Rigid fit of the assigned markers; false when fewer than 3 or degenerate.
bool DefaultRecognizer::Impl::Fit(const ToolModel& model, const std::vector<int>& assignment,
                                  Eigen::Isometry3d* tracker_from_tool,
                                  RigidFitResult* result) const {
  std::vector<Eigen::Vector3d> source, target;
  for (int m = 0; m < model.marker_count; ++m)
    if (assignment[m] >= 0) {
      source.push_back(model.definition->markers[m]);
      target.push_back(candidates[assignment[m]].point);
    }
  if (source.size() < 3) return false;
  std::optional<RigidFitResult> fit =
      model.definition->dof == 5 ? TryFitAxisPose(source, target) : TryFitRigid(source, target);
  if (!fit) return false;
  *result = std::move(*fit);
  *tracker_from_tool = result->target_from_source;
  return true;
}

// A hypothesis that passed the fit gates, as `out`; false when it does not face both cameras.
bool DefaultRecognizer::Impl::Accept(const ToolModel& model, std::vector<int> assignment,
                                     const Eigen::Isometry3d& tracker_from_tool, double rms_mm,
                                     int count, Hypothesis* out) const {
  out->tool = model.index;
  out->assignment = std::move(assignment);
  out->tracker_from_tool = tracker_from_tool;
  out->rms_mm = rms_mm;
  out->count = count;
  return FacesCameras(model, *out);
}

// From an initial pose: assign, fit, assign and fit again, then the per-marker gate.
bool DefaultRecognizer::Impl::FitAndGate(const ToolModel& model, const std::vector<int>& pool, int min_matched,
                                         Eigen::Isometry3d* pose, std::vector<int>* assignment_out,
                                         RigidFitResult* fit_out) const {
  Eigen::Isometry3d& tracker_from_tool = *pose;
  std::vector<int>& assignment = *assignment_out;
  RigidFitResult& fit = *fit_out;
  for (int iteration = 0; iteration < 2; ++iteration) {
    std::vector<int> next = Assign(model, tracker_from_tool, pool);
    if (iteration > 0 && next == assignment) break;  // the refit would change nothing
    assignment = std::move(next);
    const int assigned = static_cast<int>(
        std::count_if(assignment.begin(), assignment.end(), [](int c) { return c >= 0; }));
    if (assigned < min_matched) return false;
    if (!Fit(model, assignment, &tracker_from_tool, &fit)) return false;
  }
  // Per-marker gate: drop the worst offender and refit until every residual is within tolerance.
  while (true) {
    int worst = -1, k = 0;
    double worst_excess = 0.0;
    for (int m = 0; m < model.marker_count; ++m) {
      if (assignment[m] < 0) continue;
      const double excess = fit.residuals[k++] - Tolerance(assignment[m]);
      if (excess > worst_excess) {
        worst_excess = excess;
        worst = m;
      }
    }
    if (worst < 0) break;
    assignment[worst] = -1;
    if (!Fit(model, assignment, &tracker_from_tool, &fit)) return false;
  }
  return true;
}

// Completes and gates a hypothesis seeded by three candidates. False when it fails a gate.
bool DefaultRecognizer::Impl::Verify(const ToolModel& model, const std::array<int, 3>& roles,
                                     const std::array<int, 3>& seed, const SeedPass& pass, Hypothesis* out) const {
  const int min_matched = pass.monocular_completion ? 3 : model.min_visible;
  std::array<Eigen::Vector3d, 3> source, target;
  for (int k = 0; k < 3; ++k) {
    source[k] = model.definition->markers[roles[k]];
    target[k] = candidates[seed[k]].point;
  }
  // Closed form: the seed is fitted most often.
  std::optional<RigidFitResult> seed_fit =
      model.definition->dof == 5
          ? TryFitAxisPose(std::vector<Eigen::Vector3d>(source.begin(), source.end()),
                           std::vector<Eigen::Vector3d>(target.begin(), target.end()))
          : TryFitRigidTriangle(source, target);
  if (!seed_fit) return false;
  RigidFitResult fit = std::move(*seed_fit);
  for (int k = 0; k < 3; ++k)
    if (fit.residuals[k] > Tolerance(seed[k])) return false;
  std::vector<int> pool;
  pool.reserve(neighbours[seed[0]].size() + 1);
  pool.push_back(seed[0]);
  for (const auto& [d, c] : neighbours[seed[0]])
    if (!pass.allowed || (*pass.allowed)[c]) pool.push_back(c);

  Eigen::Isometry3d tracker_from_tool = fit.target_from_source;
  std::vector<int> assignment;
  if (!FitAndGate(model, pool, min_matched, &tracker_from_tool, &assignment, &fit)) return false;
  const int count = static_cast<int>(
      std::count_if(assignment.begin(), assignment.end(), [](int c) { return c >= 0; }));
  if (count < min_matched) return false;
  // The second pass only adds what the first could not find.
  if (pass.monocular_completion && !pass.first_pass_too && count >= model.min_visible) return false;
  if (fit.rms_mm > options.max_rms_mm) return false;
  if (!Accept(model, std::move(assignment), tracker_from_tool, fit.rms_mm, count, out)) return false;
  if (pass.monocular_completion && count < model.min_visible) {
    out->monocular = MonocularMarkers(model, *out);
    if (count + RayCount(out->monocular) < model.min_visible) return false;
  }
  return true;
}

void DefaultRecognizer::Impl::Hypothesize(const ToolModel& model, const SeedPass& pass, std::vector<Hypothesis>* hypotheses) const {
  const auto allowed = [&](int c) { return !pass.allowed || (*pass.allowed)[c]; };
  const int n = static_cast<int>(candidates.size());
  const double max_tol = options.max_marker_tolerance_mm;
  std::set<std::vector<int>> seen;
  const std::size_t first = hypotheses->size();
  std::vector<std::vector<int>> by_candidate(n);  // this tool's hypotheses using a candidate
  for (const auto& roles : *pass.triples) {
    const auto [a, b, c] = roles;
    const double d_ab = model.distance(a, b), d_ac = model.distance(a, c),
                 d_bc = model.distance(b, c);
    for (int p = 0; p < n; ++p) {
      if (!allowed(p)) continue;
      const auto& list = neighbours[p];
      const double tol_p = Tolerance(p);
      auto range = [&](double d) {
        const auto lo = std::lower_bound(list.begin(), list.end(),
                                         std::make_pair(d - tol_p - max_tol, -1));
        return lo;
      };
      for (auto iq = range(d_ab); iq != list.end() && iq->first <= d_ab + tol_p + max_tol; ++iq) {
        const int q = iq->second;
        if (!allowed(q) || std::abs(iq->first - d_ab) > tol_p + Tolerance(q)) continue;
        for (auto ir = range(d_ac); ir != list.end() && ir->first <= d_ac + tol_p + max_tol;
             ++ir) {
          const int r = ir->second;
          if (r == q || !allowed(r) || std::abs(ir->first - d_ac) > tol_p + Tolerance(r)) continue;
          if (SharesDetection(candidates[q], candidates[r])) continue;
          const double qr = (candidates[q].point - candidates[r].point).norm();
          if (std::abs(qr - d_bc) > Tolerance(q) + Tolerance(r)) continue;
          // Already explained by a hypothesis of this tool with the same roles: nothing new.
          bool known = false;
          for (int h : by_candidate[p]) {
            const auto& assignment = (*hypotheses)[h].assignment;
            if (assignment[a] == p && assignment[b] == q && assignment[c] == r) {
              known = true;
              break;
            }
          }
          if (known) continue;
          Hypothesis hypothesis;
          if (!Verify(model, roles, {p, q, r}, pass, &hypothesis)) continue;
          if (!seen.insert(hypothesis.assignment).second) continue;
          const int index = static_cast<int>(hypotheses->size());
          for (int cand : hypothesis.assignment)
            if (cand >= 0) by_candidate[cand].push_back(index);
          hypotheses->push_back(std::move(hypothesis));
        }
      }
    }
  }
  // Hypotheses of this tool in (nearly) the same pose are one explanation: keep the best.
  std::vector<Hypothesis> kept;
  for (std::size_t i = first; i < hypotheses->size(); ++i) {
    Hypothesis& h = (*hypotheses)[i];
    bool merged = false;
    for (Hypothesis& k : kept) {
      double displacement = 0.0;
      for (const Eigen::Vector3d& marker : model.definition->markers)
        displacement = std::max(
            displacement, (h.tracker_from_tool * marker - k.tracker_from_tool * marker).norm());
      if (displacement <= max_tol) {
        if (std::tie(h.count, k.rms_mm) > std::tie(k.count, h.rms_mm)) k = h;
        merged = true;
        break;
      }
    }
    if (!merged) kept.push_back(std::move(h));
  }
  hypotheses->resize(first);
  for (Hypothesis& h : kept) hypotheses->push_back(std::move(h));
}

// A hypothesis of `model` with only the markers of `assignment`, refitted and gated as Verify does.
bool DefaultRecognizer::Impl::Refit(const ToolModel& model, std::vector<int> assignment, Hypothesis* out) const {
  const int count = static_cast<int>(
      std::count_if(assignment.begin(), assignment.end(), [](int c) { return c >= 0; }));
  if (count < model.min_visible) return false;
  Eigen::Isometry3d tracker_from_tool;
  RigidFitResult fit;
  if (!Fit(model, assignment, &tracker_from_tool, &fit)) return false;
  int k = 0;
  for (int m = 0; m < model.marker_count; ++m)
    if (assignment[m] >= 0 && fit.residuals[k++] > Tolerance(assignment[m])) return false;
  if (fit.rms_mm > options.max_rms_mm) return false;
  return Accept(model, std::move(assignment), tracker_from_tool, fit.rms_mm, count, out);
}

// Each hypothesis also without the markers whose detections a complete hypothesis of another tool
// uses: when a marker of each of two tools falls on one blob in one view (one sphere hides the other
// there), each tool is still seen without it, and the interpretation needs that choice. Only a
// complete, unrefuted hypothesis may take markers away: a partial one (a ghost, loose spheres) must
// not buy its way into the interpretation with another tool's marker.
void DefaultRecognizer::Impl::AddReducedHypotheses(std::vector<Hypothesis>* hypotheses) const {
  std::vector<Hypothesis> added;
  auto known = [&](const Hypothesis& r) {
    for (const auto* list : {hypotheses, &added})
      for (const Hypothesis& h : *list)
        if (h.tool == r.tool && h.assignment == r.assignment) return true;
    return false;
  };
  for (const Hypothesis& h : *hypotheses)
    for (const Hypothesis& g : *hypotheses) {
      if (h.tool == g.tool || g.count < models[g.tool].marker_count || g.refuted > 0) continue;
      std::vector<int> assignment = h.assignment;
      bool changed = false;
      for (int& c : assignment) {
        if (c < 0) continue;
        for (int d : g.assignment)
          if (d >= 0 && SharesDetection(candidates[c], candidates[d])) {
            c = -1;
            changed = true;
            break;
          }
      }
      if (!changed) continue;
      Hypothesis reduced;
      if (!Refit(models[h.tool], std::move(assignment), &reduced) || known(reduced)) continue;
      reduced.refuted = RefutedMarkers(models[reduced.tool], reduced);
      reduced.monocular = MonocularMarkers(models[reduced.tool], reduced);
      added.push_back(std::move(reduced));
    }
  for (Hypothesis& h : added) hypotheses->push_back(std::move(h));
}

// The second seeding pass (SeedPass) for the tools not reported; true when it added hypotheses.
bool DefaultRecognizer::Impl::CompleteWithMonocular(const std::vector<int>& reported, std::vector<Hypothesis>* hypotheses) const {
  std::vector<bool> tool_reported(models.size(), false);
  std::vector<bool> left_claimed(frame_left->markers.size(), false), right_claimed(frame_right->markers.size(), false);
  for (int i : reported) {
    const Hypothesis& h = (*hypotheses)[i];
    tool_reported[h.tool] = true;
    for (int c : h.assignment)
      if (c >= 0) left_claimed[candidates[c].left] = right_claimed[candidates[c].right] = true;
    for (const MonocularMarker& mono : h.monocular)
      if (mono.has_ray()) (mono.view == 0 ? left_claimed : right_claimed)[mono.detection] = true;
  }
  std::vector<bool> allowed(candidates.size());
  for (std::size_t c = 0; c < candidates.size(); ++c)
    allowed[c] = !left_claimed[candidates[c].left] && !right_claimed[candidates[c].right];
  const std::size_t before = hypotheses->size();
  for (const ToolModel& model : models)
    if (!tool_reported[model.index] && !model.all_triples.empty())
      Hypothesize(model, {&model.all_triples, true, &allowed}, hypotheses);
  // Three markers fix little: any contradiction and the hypothesis goes.
  hypotheses->erase(std::remove_if(hypotheses->begin() + before, hypotheses->end(),
                                   [&](const Hypothesis& h) { return RefutedMarkers(models[h.tool], h) > 0; }),
                    hypotheses->end());
  return hypotheses->size() > before;
}

}  // namespace nir
