// Correspondence (A.3, Figure A.6) on hand-made rows with known answers,
// and the fast pass against the literal reference on random rows.
#include "raven/stopgo/correspondence.h"

#include <algorithm>
#include <random>
#include <set>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "correspondence_reference.h"
#include "stopgo_test_util.h"

namespace raven::stopgo {
namespace {

using test::HandFeature;
using test::kEdgeClass;
using test::kEdgeNeighbourClass;
using test::kMirrorClass;
using test::MakeTable;

const cv::Size kSize(64, 4);

// One row, one class: right and left columns.
struct RowCase {
  std::vector<int> right, left;
};

struct Outcome {
  std::vector<std::pair<int, int>> pairs;  // (right column, left column), right order
  std::vector<int> erroneous, unpaired;    // right columns
  CorrespondenceStats stats;
};

Outcome MatchRow(const RowCase& c, CorrespondenceOptions options = {}, int klass = kEdgeClass) {
  std::vector<HandFeature> r, l;
  for (int col : c.right) r.push_back({1, col, klass});
  for (int col : c.left) l.push_back({1, col, klass});
  const FeatureTable right = MakeTable(kSize, r), left = MakeTable(kSize, l);
  std::vector<FeatureMatch> matches;
  CorrespondenceWorkspace ws;
  Outcome o;
  o.stats = CorrespondFeatures(right, left, options, matches, ws);
  for (const FeatureMatch& m : matches) o.pairs.emplace_back(m.right_column, m.left_column);
  for (int i = 0; i < right.size(); ++i) {
    if (ws.right_outcome[i] == RightOutcome::kErroneous) o.erroneous.push_back(right.pixels()[i].column);
    if (ws.right_outcome[i] == RightOutcome::kUnpaired) o.unpaired.push_back(right.pixels()[i].column);
  }
  return o;
}

using Pairs = std::vector<std::pair<int, int>>;

TEST(StopGoCorrespondence, PairsEachRightFeatureWithTheFirstCandidateToItsRight) {
  const Outcome o = MatchRow({{10, 20}, {15, 25}});
  EXPECT_EQ(o.pairs, (Pairs{{10, 15}, {20, 25}}));
  EXPECT_EQ(o.stats.matched, 2);
  EXPECT_EQ(o.stats.rematches, 0);
}

// Periodic structure (A.3, [3]): of several candidates the nearest one, the
// minimum disparity, wins.
TEST(StopGoCorrespondence, MinimumDisparityAmongPeriodicCandidates) {
  const Outcome o = MatchRow({{10}, {13, 18, 23}});
  EXPECT_EQ(o.pairs, (Pairs{{10, 13}}));
}

// Candidates lie to the right: a left feature at or left of the right
// feature's column is never its partner (min_disparity_px = 1).
TEST(StopGoCorrespondence, CandidatesLieToTheRight) {
  const Outcome o = MatchRow({{10}, {5, 10}});
  EXPECT_TRUE(o.pairs.empty());
  EXPECT_EQ(o.unpaired, std::vector<int>{10});
}

TEST(StopGoCorrespondence, DisparityRangeLimitsTheSearch) {
  CorrespondenceOptions options;
  options.max_disparity_px = 5;
  const Outcome o = MatchRow({{10, 30}, {20, 33}}, options);
  EXPECT_EQ(o.pairs, (Pairs{{30, 33}}));
  EXPECT_EQ(o.unpaired, std::vector<int>{10});
  options.min_disparity_px = 4;
  EXPECT_TRUE(MatchRow({{30}, {33}}, options).pairs.empty());
}

// The rematch rule: the leftover right feature 20 finds no free candidate;
// taking 25 from 10 reduces its disparity from 15 to 5, so it does, and 10
// becomes an erroneous response (Figure A.7's E_1 / E_2).
TEST(StopGoCorrespondence, LeftoverTakesAMatchWhenThatReducesDisparity) {
  const Outcome o = MatchRow({{10, 20}, {25}});
  EXPECT_EQ(o.pairs, (Pairs{{20, 25}}));
  EXPECT_EQ(o.erroneous, std::vector<int>{10});
  EXPECT_EQ(o.stats.rematches, 1);
  EXPECT_EQ(o.stats.erroneous, 1);
  EXPECT_TRUE(o.unpaired.empty());
}

TEST(StopGoCorrespondence, WithoutRematchTheLeftoverStaysUnpaired) {
  CorrespondenceOptions options;
  options.rematch = false;
  const Outcome o = MatchRow({{10, 20}, {25}}, options);
  EXPECT_EQ(o.pairs, (Pairs{{10, 25}}));
  EXPECT_EQ(o.unpaired, std::vector<int>{20});
  EXPECT_TRUE(o.erroneous.empty());
}

// A leftover can only take a match whose left feature is one of its own
// valid candidates.
TEST(StopGoCorrespondence, RematchOnlyWithinTheLeftoversRange) {
  const Outcome o = MatchRow({{10, 30}, {25}});
  EXPECT_EQ(o.pairs, (Pairs{{10, 25}}));
  EXPECT_EQ(o.unpaired, std::vector<int>{30});
  EXPECT_TRUE(o.erroneous.empty());
}

// The ordering constraint (Figure 2.7): right 12 is a leftover with two
// matched left features in range, 13 (held by 10) and 14 (held by 11).
// Taking 13 would give the smaller disparity, 1, but 11 -> 14 would then
// cross 12 -> 13; only the latest match can be taken. So 12 -> 14, 11 is
// erroneous and 10 -> 13 stays.
TEST(StopGoCorrespondence, RematchKeepsTheOrderingConstraint) {
  const Outcome o = MatchRow({{10, 11, 12}, {13, 14}});
  EXPECT_EQ(o.pairs, (Pairs{{10, 13}, {12, 14}}));
  EXPECT_EQ(o.erroneous, std::vector<int>{11});
}

// Erroneous responses are never re-matched: 10, 12 lose 20 in turn; the
// last right feature keeps it.
TEST(StopGoCorrespondence, RematchChainsKeepTheLastLeftover) {
  const Outcome o = MatchRow({{10, 12, 14}, {20}});
  EXPECT_EQ(o.pairs, (Pairs{{14, 20}}));
  EXPECT_EQ(o.erroneous, (std::vector<int>{10, 12}));
  EXPECT_EQ(o.stats.rematches, 2);
}

TEST(StopGoCorrespondence, MatchesNeverCrossWithinAList) {
  const Outcome o = MatchRow({{10, 20, 30, 31, 45}, {21, 31, 35, 36, 50, 52}});
  for (size_t i = 1; i < o.pairs.size(); ++i) {
    EXPECT_LT(o.pairs[i - 1].first, o.pairs[i].first);
    EXPECT_LT(o.pairs[i - 1].second, o.pairs[i].second);
  }
  EXPECT_EQ(o.pairs, (Pairs{{10, 21}, {20, 31}, {30, 35}, {31, 36}, {45, 50}}));
}

TEST(StopGoCorrespondence, ClassesAndRowsAreMatchedSeparately) {
  // Right: one feature of each of two classes on row 1, one on row 2.
  const FeatureTable right =
      MakeTable(kSize, {{1, 10, kEdgeClass}, {1, 12, kMirrorClass}, {2, 10, kEdgeClass}});
  // Left: the mirror class first (nearest), then the edge class; row 2 has
  // only the mirror class.
  const FeatureTable left =
      MakeTable(kSize, {{1, 14, kMirrorClass}, {1, 16, kEdgeClass}, {2, 13, kMirrorClass}});
  std::vector<FeatureMatch> matches;
  CorrespondenceWorkspace ws;
  const CorrespondenceStats s = CorrespondFeatures(right, left, {}, matches, ws);
  ASSERT_EQ(matches.size(), 2u);
  std::set<std::pair<int, int>> got;
  for (const FeatureMatch& m : matches) {
    EXPECT_EQ(m.right_class, m.left_class);
    EXPECT_EQ(m.row, 1);
    got.insert({m.right_column, m.left_column});
  }
  EXPECT_EQ(got, (std::set<std::pair<int, int>>{{10, 16}, {12, 14}}));
  EXPECT_EQ(s.unpaired, 1);  // row 2: no edge-class feature on the left
}

// Misclassification tolerance (A.2): an unpaired feature may pair with a
// neighbouring class (one digit one step off), never with another class,
// and never when it is an erroneous response.
TEST(StopGoCorrespondence, ToleranceUsesNeighbouringClassesOnly) {
  static_assert(AreNeighbouringClasses(kEdgeClass, kEdgeNeighbourClass));
  static_assert(!AreNeighbouringClasses(kEdgeClass, kMirrorClass));
  const FeatureTable right = MakeTable(kSize, {{1, 10, kEdgeClass}, {2, 10, kEdgeClass}});
  const FeatureTable left = MakeTable(kSize, {{1, 14, kEdgeNeighbourClass}, {2, 14, kMirrorClass}});
  CorrespondenceOptions options;
  std::vector<FeatureMatch> matches;
  CorrespondenceWorkspace ws;
  EXPECT_EQ(CorrespondFeatures(right, left, options, matches, ws).matched, 0);
  options.class_tolerance = true;
  const CorrespondenceStats s = CorrespondFeatures(right, left, options, matches, ws);
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].row, 1);
  EXPECT_EQ(matches[0].left_column, 14);
  EXPECT_EQ(matches[0].right_class, kEdgeClass);
  EXPECT_EQ(matches[0].left_class, kEdgeNeighbourClass);
  EXPECT_EQ(s.matched_tolerant, 1);
  EXPECT_EQ(s.unpaired, 1);
}

TEST(StopGoCorrespondence, ToleranceTakesTheNearestNeighbouringCandidate) {
  // Two neighbouring classes of the edge class, the nearer one is matched
  // already (by its own class), the next free one wins.
  constexpr int kOther = ContrastClassOf(kDigitSame, kDigitLighter, kDigitDarker, kDigitLighter);
  static_assert(AreNeighbouringClasses(kEdgeClass, kOther));
  const FeatureTable right = MakeTable(kSize, {{1, 10, kEdgeClass}, {1, 11, kOther}});
  const FeatureTable left =
      MakeTable(kSize, {{1, 13, kOther}, {1, 18, kEdgeNeighbourClass}, {1, 16, kOther}});
  CorrespondenceOptions options;
  options.class_tolerance = true;
  std::vector<FeatureMatch> matches;
  CorrespondenceWorkspace ws;
  CorrespondFeatures(right, left, options, matches, ws);
  std::set<std::pair<int, int>> got;
  for (const FeatureMatch& m : matches) got.insert({m.right_column, m.left_column});
  // 11 (kOther) takes 13 by rule 1; 10 then takes the nearest free
  // neighbouring-class feature, 16 (kOther), not 18.
  EXPECT_EQ(got, (std::set<std::pair<int, int>>{{10, 16}, {11, 13}}));
}

TEST(StopGoCorrespondence, ErroneousResponsesAreNeverReMatched) {
  // 10 loses 25 to 20 (rule 2). A free neighbouring-class feature at 30 is
  // within 10's range, but rule 3 must not give it to an erroneous response.
  const FeatureTable right = MakeTable(kSize, {{1, 10, kEdgeClass}, {1, 20, kEdgeClass}});
  const FeatureTable left = MakeTable(kSize, {{1, 25, kEdgeClass}, {1, 30, kEdgeNeighbourClass}});
  CorrespondenceOptions options;
  options.class_tolerance = true;
  std::vector<FeatureMatch> matches;
  CorrespondenceWorkspace ws;
  const CorrespondenceStats s = CorrespondFeatures(right, left, options, matches, ws);
  ASSERT_EQ(matches.size(), 1u);
  EXPECT_EQ(matches[0].right_column, 20);
  EXPECT_EQ(matches[0].left_column, 25);
  EXPECT_EQ(s.erroneous, 1);
  EXPECT_EQ(s.matched_tolerant, 0);
}

TEST(StopGoCorrespondence, NeighbouringClassTable) {
  int pairs = 0;
  for (int a = 0; a < kNumContrastClasses; ++a) {
    int n = 0;
    for (int b = 0; b < kNumContrastClasses; ++b) {
      EXPECT_EQ(AreNeighbouringClasses(a, b), AreNeighbouringClasses(b, a));
      if (AreNeighbouringClasses(a, b)) {
        ++n;
        EXPECT_TRUE(IsValidContrastClass(a) && IsValidContrastClass(b));
      }
    }
    EXPECT_LE(n, 8) << a;
    pairs += n;
  }
  EXPECT_GT(pairs, 0);
  EXPECT_FALSE(AreNeighbouringClasses(kEdgeClass, kEdgeClass));
  // Two steps in one digit are not neighbours.
  EXPECT_FALSE(AreNeighbouringClasses(ContrastClassOf(0, 1, 0, 2), ContrastClassOf(2, 1, 0, 2)));
}

TEST(StopGoCorrespondence, RejectsBadInput) {
  CorrespondenceOptions options;
  options.min_disparity_px = -1;
  EXPECT_THAT(options.Check(), ::testing::HasSubstr("min_disparity_px"));
  options = {};
  options.max_disparity_px = 0;
  EXPECT_THAT(options.Check(), ::testing::HasSubstr("max_disparity_px"));
  const FeatureTable a = MakeTable(kSize, {}), b = MakeTable(cv::Size(32, 4), {});
  std::vector<FeatureMatch> matches;
  CorrespondenceWorkspace ws;
  EXPECT_THROW(CorrespondFeatures(a, b, {}, matches, ws), std::invalid_argument);
  EXPECT_THROW(CorrespondFeatures(a, a, options, matches, ws), std::invalid_argument);
}

// The linear pass against the literal reference (every candidate, every
// existing match, explicit crossing test) on random lists with few
// classes, so that lists are long and rematches frequent.
TEST(StopGoCorrespondence, LinearPassEqualsTheLiteralReference) {
  std::mt19937 rng(7);
  const int width = 120;
  int rematches = 0;
  for (int trial = 0; trial < 400; ++trial) {
    std::uniform_int_distribution<int> count(0, 25);
    auto columns = [&] {
      std::vector<int> c(static_cast<size_t>(width));
      for (int i = 0; i < width; ++i) c[static_cast<size_t>(i)] = i;
      std::shuffle(c.begin(), c.end(), rng);
      c.resize(static_cast<size_t>(count(rng)));
      std::sort(c.begin(), c.end());
      return c;
    };
    const std::vector<int> right = columns(), left = columns();
    CorrespondenceOptions options;
    options.min_disparity_px = std::uniform_int_distribution<int>(0, 3)(rng);
    options.max_disparity_px = options.min_disparity_px + std::uniform_int_distribution<int>(0, 40)(rng);
    options.rematch = trial % 5 != 0;
    std::vector<HandFeature> r, l;
    for (int col : right) r.push_back({0, col, kEdgeClass});
    for (int col : left) l.push_back({0, col, kEdgeClass});
    const FeatureTable rt = MakeTable(cv::Size(width, 1), r), lt = MakeTable(cv::Size(width, 1), l);
    std::vector<FeatureMatch> matches;
    CorrespondenceWorkspace ws;
    rematches += CorrespondFeatures(rt, lt, options, matches, ws).rematches;
    const test::ReferenceResult ref = test::ReferenceMatchLists(
        right, left, options.min_disparity_px, options.max_disparity_px, options.rematch);
    for (size_t i = 0; i < right.size(); ++i) {
      const int fast_partner = ws.right_partner[i];
      ASSERT_EQ(fast_partner, ref.partner[i]) << "trial " << trial << " right feature " << i;
      ASSERT_EQ(static_cast<int>(ws.right_outcome[i]), static_cast<int>(ref.outcome[i]))
          << "trial " << trial << " right feature " << i;
    }
  }
  EXPECT_GT(rematches, 50);  // the rule was exercised
}

}  // namespace
}  // namespace raven::stopgo
