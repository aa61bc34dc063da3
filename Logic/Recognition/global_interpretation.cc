// The default recognizer's global interpretation (default_recognizer_impl.h): the best set of
// hypotheses in which every tool is in one place and every detection explains at most one marker
// (maximum-weight independent set of the conflict graph by branch and bound), and the ambiguity rule:
// a hypothesis is reported only when every best interpretation holds it.
//
// An interpretation is a set of hypotheses in which every tool appears at most once and every
// detection explains at most one marker; its score is the sum of the hypotheses' scores. The best
// interpretation is found exactly (maximum-weight independent set of the conflict graph, by branch
// and bound, per connected component). A hypothesis is reported only when every best interpretation
// contains it, i.e. leaving it out costs score: when two explanations of the same detections are as
// good, neither is reported ("when unsure, not visible").
#include "Recognition/default_recognizer_impl.h"

#include <algorithm>
#include <cmath>

namespace nir {
namespace default_recognition {

int BestInterpretation(const std::vector<int>& scores, const std::vector<std::uint64_t>& conflicts,
                       std::uint64_t excluded, std::uint64_t* best_set) {
  const int n = static_cast<int>(scores.size());
  std::vector<int> suffix(n + 1, 0);  // sum of scores from i on: the bound
  for (int i = n - 1; i >= 0; --i) suffix[i] = suffix[i + 1] + scores[i];
  int best = 0;
  std::uint64_t best_chosen = 0;
  long budget = 200000;
  bool exhausted = false;
  auto search = [&](auto&& self, int i, int score, std::uint64_t chosen, std::uint64_t blocked) -> void {
    if (--budget < 0) {
      exhausted = true;
      return;
    }
    if (score > best) {
      best = score;
      best_chosen = chosen;
    }
    if (i == n || score + suffix[i] <= best) return;
    const std::uint64_t bit = std::uint64_t{1} << i;
    if (!(excluded & bit) && !(blocked & bit)) self(self, i + 1, score + scores[i], chosen | bit, blocked | conflicts[i]);
    self(self, i + 1, score, chosen, blocked);
  };
  search(search, 0, 0, 0, 0);
  if (exhausted) return -1;
  if (best_set) *best_set = best_chosen;
  return best;
}

}  // namespace default_recognition

using namespace default_recognition;

// The same tool in the same pose (every marker within the largest marker tolerance).
bool DefaultRecognizer::Impl::SamePose(const Hypothesis& a, const Hypothesis& b) const {
  if (a.tool != b.tool) return false;
  for (const Eigen::Vector3d& marker : models[a.tool].definition->markers)
    if ((a.tracker_from_tool * marker - b.tracker_from_tool * marker).norm() > options.max_marker_tolerance_mm)
      return false;
  return true;
}

bool DefaultRecognizer::Impl::Conflict(const Hypothesis& a, const Hypothesis& b) const {
  if (a.tool == b.tool) return true;
  for (int ca : a.assignment) {
    if (ca < 0) continue;
    for (int cb : b.assignment)
      if (cb >= 0 && SharesDetection(candidates[ca], candidates[cb])) return true;
  }
  return false;
}

// Indices of the hypotheses to report, by tool.
std::vector<int> DefaultRecognizer::Impl::CertainHypotheses(const std::vector<Hypothesis>& hypotheses) const {
  const int n = static_cast<int>(hypotheses.size());
  std::vector<std::vector<int>> adjacent(n);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (Conflict(hypotheses[i], hypotheses[j])) {
        adjacent[i].push_back(j);
        adjacent[j].push_back(i);
      }
  std::vector<int> reported;
  std::vector<bool> visited(n, false);
  std::vector<int> position(n, -1);  // index of a hypothesis in its (sorted) component
  for (int start = 0; start < n; ++start) {
    if (visited[start]) continue;
    std::vector<int> component = {start};
    visited[start] = true;
    for (std::size_t k = 0; k < component.size(); ++k)
      for (int j : adjacent[component[k]])
        if (!visited[j]) {
          visited[j] = true;
          component.push_back(j);
        }
    // Too large to search exactly (never seen in practice): unsure, so nothing of it is reported.
    if (component.size() > 64) continue;
    std::sort(component.begin(), component.end(),
              [&](int a, int b) { return hypotheses[a].score() > hypotheses[b].score(); });
    const int m = static_cast<int>(component.size());
    std::vector<int> scores(m);
    std::vector<std::uint64_t> conflicts(m, 0);
    for (int a = 0; a < m; ++a) position[component[a]] = a;
    for (int a = 0; a < m; ++a) {
      scores[a] = hypotheses[component[a]].score();
      for (int j : adjacent[component[a]]) conflicts[a] |= std::uint64_t{1} << position[j];
    }
    std::uint64_t best_set = 0;
    const int best = BestInterpretation(scores, conflicts, 0, &best_set);
    if (best < 0) continue;
    // Certainty is judged per tool pose: leaving out every hypothesis of this tool in this pose
    // (the same markers with or without a contested one) must cost score.
    std::vector<std::uint64_t> same_pose(m, 0);
    for (int a = 0; a < m; ++a)
      for (int b = 0; b < m; ++b)
        if (SamePose(hypotheses[component[a]], hypotheses[component[b]])) same_pose[a] |= std::uint64_t{1} << b;
    std::vector<int> certain;
    for (int a = 0; a < m; ++a) {
      if (!(best_set & (std::uint64_t{1} << a))) continue;
      const int without = BestInterpretation(scores, conflicts, same_pose[a], nullptr);
      if (without >= 0 && without < best) certain.push_back(a);
    }
    // A detection that another reported tool's pose could also explain belongs to neither: report
    // the best hypothesis of the same pose without it, when there is one.
    for (int a : certain) {
      std::uint64_t contested = 0;
      for (int b : certain)
        if (b != a) contested |= conflicts[a] & same_pose[b];
      int pick = a;
      if (contested) {
        for (int c = 0; c < m; ++c) {
          if (!((same_pose[a] >> c) & 1)) continue;
          bool clear = true;
          for (int b : certain)
            if (b != a && (conflicts[c] & same_pose[b])) clear = false;
          if (clear && (pick == a || scores[c] > scores[pick])) pick = c;
        }
      }
      reported.push_back(component[pick]);
    }
  }
  return reported;
}

}  // namespace nir
