// Rules 1 and 2 of correspondence.h on one (row, class) pair of lists, and
// why they take one linear pass.
//
// Invariant: within a list pair, the matches are ordered - a right feature
// further right is matched to a left feature further right. Rule 1 keeps it:
// right feature r_i takes the first unmatched left feature with column >=
// lo_i = c(r_i) + min_disparity; when r_{i-1} took l_a, every left feature
// in [lo_{i-1}, c(l_a)) was already matched, and lo_i > lo_{i-1}, so the
// first unmatched one at or after lo_i lies beyond l_a. Rule 2 keeps it too:
// the leftover takes the latest (rightmost) matched left feature and is
// itself the rightmost right feature so far. Two consequences make the pass
// linear: the matched left features at or after lo_i are exactly those up
// to the latest match, so the first free candidate is at max(first index
// with column >= lo_i, latest matched index + 1); and the latest match is the
// only one rule 2 may take without crossing another.
#include "raven/stopgo/correspondence.h"

#include <algorithm>
#include <stdexcept>

namespace raven::stopgo {
namespace {

// Slots of the neighbouring classes of each slot (rule 3): at most 8 (four
// digits, one step down or up each); -1 pads.
struct NeighbourSlots {
  std::array<int8_t, 8> slot{};
  int count = 0;
};
inline constexpr std::array<NeighbourSlots, kClassSlots> kNeighbourSlots = [] {
  std::array<NeighbourSlots, kClassSlots> table{};
  for (int s = 0; s < kClassSlots; ++s) {
    NeighbourSlots n;
    n.slot.fill(-1);
    for (int t = 0; t < kClassSlots; ++t)
      if (AreNeighbouringClasses(ClassOfSlot(s), ClassOfSlot(t))) n.slot[n.count++] = static_cast<int8_t>(t);
    table[s] = n;
  }
  return table;
}();

// Rules 1 and 2 on the right list [rb, re) and left list [lb, le) of one
// (row, class). Partner arrays hold table indices.
void MatchLists(std::span<const FeaturePixel> right, int rb, int re, std::span<const FeaturePixel> left,
                int lb, int le, const CorrespondenceOptions& options, CorrespondenceWorkspace& ws,
                CorrespondenceStats& stats) {
  int lower = lb;           // first left index with column >= lo of the current right feature
  int last_right = -1;      // the latest match
  int last_left = -1;
  for (int i = rb; i < re; ++i) {
    const int lo = right[i].column + options.min_disparity_px;
    const int hi = right[i].column + options.max_disparity_px;
    while (lower < le && left[lower].column < lo) ++lower;
    const int candidate = last_left >= 0 ? std::max(lower, last_left + 1) : lower;
    if (candidate < le && left[candidate].column <= hi) {
      // Rule 1: the first valid unmatched candidate, minimum disparity.
      ws.right_partner[i] = candidate;
      ws.left_partner[candidate] = i;
      ws.right_outcome[i] = RightOutcome::kMatched;
      last_right = i;
      last_left = candidate;
      continue;
    }
    if (options.rematch && last_left >= 0 && left[last_left].column >= lo &&
        left[last_left].column <= hi) {
      // Rule 2: the leftover takes the latest match (a smaller disparity);
      // its old partner becomes an erroneous response for good.
      ws.right_partner[last_right] = -1;
      ws.right_outcome[last_right] = RightOutcome::kErroneous;
      ws.right_partner[i] = last_left;
      ws.left_partner[last_left] = i;
      ws.right_outcome[i] = RightOutcome::kMatched;
      last_right = i;
      ++stats.rematches;
      continue;
    }
    ws.right_outcome[i] = RightOutcome::kUnpaired;
  }
}

// Rule 3 for one unpaired right feature: the leftmost unmatched left feature
// of a neighbouring class within the disparity range, or -1.
int TolerantCandidate(const FeatureTable& left, const FeaturePixel& r, int row, int slot,
                      const CorrespondenceOptions& options, const CorrespondenceWorkspace& ws) {
  const int lo = r.column + options.min_disparity_px;
  const int hi = r.column + options.max_disparity_px;
  const std::span<const FeaturePixel> pixels = left.pixels();
  int best = -1;
  const NeighbourSlots& n = kNeighbourSlots[slot];
  for (int k = 0; k < n.count; ++k) {
    const int b = left.Begin(row, n.slot[k]), e = left.End(row, n.slot[k]);
    // Column-sorted list: binary search for the first column >= lo.
    const auto first = std::lower_bound(pixels.begin() + b, pixels.begin() + e, lo,
                                        [](const FeaturePixel& p, int column) { return p.column < column; });
    for (int j = static_cast<int>(first - pixels.begin()); j < e && pixels[j].column <= hi; ++j) {
      if (ws.left_partner[j] >= 0) continue;
      if (best < 0 || pixels[j].column < pixels[best].column) best = j;
      break;
    }
  }
  return best;
}

}  // namespace

std::string CorrespondenceOptions::Check() const {
  if (min_disparity_px < 0)
    return "min_disparity_px: must be >= 0, got " + std::to_string(min_disparity_px);
  if (max_disparity_px < min_disparity_px)
    return "max_disparity_px: must be >= min_disparity_px (" + std::to_string(min_disparity_px) +
           "), got " + std::to_string(max_disparity_px);
  if (max_disparity_px > 32767)
    return "max_disparity_px: must be <= 32767, got " + std::to_string(max_disparity_px);
  return {};
}

CorrespondenceStats CorrespondFeatures(const FeatureTable& right, const FeatureTable& left,
                                       const CorrespondenceOptions& options,
                                       std::vector<FeatureMatch>& matches,
                                       CorrespondenceWorkspace& ws) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("CorrespondFeatures: " + e);
  if (right.rows() != left.rows() || right.cols() != left.cols())
    throw std::invalid_argument("CorrespondFeatures: the right image is " +
                                std::to_string(right.cols()) + "x" + std::to_string(right.rows()) +
                                ", the left " + std::to_string(left.cols()) + "x" +
                                std::to_string(left.rows()));
  CorrespondenceStats stats;
  stats.right_features = right.size();
  stats.left_features = left.size();
  ws.right_partner.assign(static_cast<size_t>(right.size()), -1);
  ws.left_partner.assign(static_cast<size_t>(left.size()), -1);
  ws.right_outcome.assign(static_cast<size_t>(right.size()), RightOutcome::kUnpaired);
  const std::span<const FeaturePixel> rp = right.pixels(), lp = left.pixels();

  for (int row = 0; row < right.rows(); ++row) {
    // Rules 1 and 2, class by class.
    for (int slot = 0; slot < kClassSlots; ++slot) {
      const int rb = right.Begin(row, slot), re = right.End(row, slot);
      const int lb = left.Begin(row, slot), le = left.End(row, slot);
      if (rb == re) continue;
      if (lb == le) continue;  // nothing to pair with: all stay unpaired
      MatchLists(rp, rb, re, lp, lb, le, options, ws, stats);
    }
    if (!options.class_tolerance) continue;
    // Rule 3: the row's unpaired right features against the neighbouring
    // classes' unmatched left features.
    for (int slot = 0; slot < kClassSlots; ++slot) {
      for (int i = right.Begin(row, slot), re = right.End(row, slot); i < re; ++i) {
        if (ws.right_outcome[i] != RightOutcome::kUnpaired) continue;
        const int j = TolerantCandidate(left, rp[i], row, slot, options, ws);
        if (j < 0) continue;
        ws.right_partner[i] = j;
        ws.left_partner[j] = i;
        ws.right_outcome[i] = RightOutcome::kMatched;
        ++stats.matched_tolerant;
      }
    }
  }

  matches.clear();
  for (int i = 0; i < right.size(); ++i) {
    switch (ws.right_outcome[i]) {
      case RightOutcome::kMatched: {
        const FeaturePixel& r = rp[i];
        const FeaturePixel& l = lp[ws.right_partner[i]];
        FeatureMatch m;
        m.row = r.row;
        m.right_column = r.column;
        m.left_column = l.column;
        m.right_class = r.contrast_class;
        m.left_class = l.contrast_class;
        matches.push_back(m);
        break;
      }
      case RightOutcome::kErroneous: ++stats.erroneous; break;
      case RightOutcome::kUnpaired: ++stats.unpaired; break;
    }
  }
  stats.matched = static_cast<int>(matches.size());
  return stats;
}

}  // namespace raven::stopgo
