// ScoredTriples and BaseTriples: collinear triples are never seeds, and every set of min_visible
// markers holds a base triple (the set-cover contract), checked by enumerating the subsets.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "Recognition/default_recognizer_impl.h"

namespace nir::default_recognition {
namespace {

bool Contains(const std::vector<int>& subset, const std::array<int, 3>& triple) {
  int found = 0;
  for (int i : subset)
    for (int t : triple) found += i == t;
  return found == 3;
}

// Every k-subset of n markers.
std::vector<std::vector<int>> Subsets(int n, int k) {
  std::vector<std::vector<int>> all;
  for (unsigned mask = 0; mask < (1u << n); ++mask) {
    if (__builtin_popcount(mask) != k) continue;
    std::vector<int> subset;
    for (int i = 0; i < n; ++i)
      if (mask & (1u << i)) subset.push_back(i);
    all.push_back(subset);
  }
  return all;
}

// Six markers, no three of them collinear (a skewed hexagon with a raised vertex).
std::vector<Eigen::Vector3d> SixMarkers() {
  return {{0, 0, 0}, {50, 0, 0}, {80, 40, 0}, {50, 90, 10}, {0, 70, 0}, {-30, 30, 20}};
}

TEST(ScoredTriplesTest, CollinearTriplesAreLeftOut) {
  // Markers 0, 1, 2 on one line; 3 off it: only the triples with marker 3 remain.
  const std::vector<Eigen::Vector3d> markers = {{0, 0, 0}, {40, 0, 0}, {100, 0, 0}, {30, 60, 0}};
  const auto scored = ScoredTriples(markers);
  ASSERT_EQ(scored.size(), 3u);
  for (const auto& [height, triple] : scored) {
    EXPECT_EQ(triple[2], 3);
    EXPECT_GE(height, 5.0);
  }
  for (std::size_t i = 1; i < scored.size(); ++i) EXPECT_GE(scored[i - 1].first, scored[i].first);
}

TEST(BaseTriplesTest, EverySubsetOfTheMinimumHoldsABaseTriple) {
  const auto markers = SixMarkers();
  for (int min_visible = 3; min_visible <= 6; ++min_visible) {
    const auto triples = BaseTriples(markers, min_visible);
    for (const auto& subset : Subsets(6, min_visible)) {
      bool covered = false;
      for (const auto& t : triples) covered = covered || Contains(subset, t);
      EXPECT_TRUE(covered) << "min_visible " << min_visible;
    }
  }
}

TEST(BaseTriplesTest, ThreeVisibleNeedsEveryTripleAllVisibleNeedsOne) {
  const auto markers = SixMarkers();
  EXPECT_EQ(BaseTriples(markers, 3).size(), ScoredTriples(markers).size());
  EXPECT_EQ(BaseTriples(markers, 6).size(), 1u);
}

}  // namespace
}  // namespace nir::default_recognition
