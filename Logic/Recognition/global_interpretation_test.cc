// BestInterpretation: the maximum-weight conflict-free subset, against totals worked out by hand.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "Recognition/default_recognizer_impl.h"

namespace nir::default_recognition {
namespace {

constexpr std::uint64_t Bit(int i) { return std::uint64_t{1} << i; }

TEST(BestInterpretationTest, TwoCompatibleHypothesesBeatOneThatConflictsWithBoth) {
  // 0 (score 5) conflicts with 1 and 2 (score 3 each), which are compatible: 1 + 2 = 6 > 5.
  const std::vector<int> scores = {5, 3, 3};
  const std::vector<std::uint64_t> conflicts = {Bit(1) | Bit(2), Bit(0), Bit(0)};
  std::uint64_t chosen = 0;
  EXPECT_EQ(BestInterpretation(scores, conflicts, 0, &chosen), 6);
  EXPECT_EQ(chosen, Bit(1) | Bit(2));
}

TEST(BestInterpretationTest, ExcludedHypothesesAreLeftOut) {
  const std::vector<int> scores = {5, 3, 3};
  const std::vector<std::uint64_t> conflicts = {Bit(1) | Bit(2), Bit(0), Bit(0)};
  std::uint64_t chosen = 0;
  // Without 1, the best is 0 alone (5) rather than 2 alone (3).
  EXPECT_EQ(BestInterpretation(scores, conflicts, Bit(1), &chosen), 5);
  EXPECT_EQ(chosen, Bit(0));
}

TEST(BestInterpretationTest, WithoutConflictsEverythingIsTaken) {
  const std::vector<int> scores = {4, 2, 1};
  const std::vector<std::uint64_t> conflicts = {0, 0, 0};
  std::uint64_t chosen = 0;
  EXPECT_EQ(BestInterpretation(scores, conflicts, 0, &chosen), 7);
  EXPECT_EQ(chosen, Bit(0) | Bit(1) | Bit(2));
}

TEST(BestInterpretationTest, TiedExplanationsLoseNothingWhenOneIsLeftOut) {
  // Two equally good explanations of the same detections: leaving either out costs nothing, which is
  // what makes neither certain.
  const std::vector<int> scores = {4, 4};
  const std::vector<std::uint64_t> conflicts = {Bit(1), Bit(0)};
  EXPECT_EQ(BestInterpretation(scores, conflicts, 0, nullptr), 4);
  EXPECT_EQ(BestInterpretation(scores, conflicts, Bit(0), nullptr), 4);
  EXPECT_EQ(BestInterpretation(scores, conflicts, Bit(1), nullptr), 4);
}

TEST(BestInterpretationTest, EmptySetScoresZero) {
  EXPECT_EQ(BestInterpretation({}, {}, 0, nullptr), 0);
}

}  // namespace
}  // namespace nir::default_recognition
