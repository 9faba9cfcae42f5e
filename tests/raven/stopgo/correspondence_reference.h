// A literal, quadratic reading of Figure A.6 for one (row, class) pair of
// lists, written for checking, not speed: each right feature scans ALL
// left features for the first valid unmatched one; a leftover examines
// ALL existing matches, keeps those whose left feature is a valid
// candidate and whose re-pairing reduces disparity, drops those whose
// re-pairing would cross another match (the ordering constraint), and takes
// the one of smallest new disparity among the rest. The fast linear pass of
// correspondence.cc claims the same outcome (it looks at the latest match
// only); the tests compare the two on random lists.
#pragma once

#include <vector>

namespace raven::stopgo::test {

enum class ReferenceOutcome { kUnpaired, kMatched, kErroneous };

struct ReferenceResult {
  std::vector<int> partner;  // per right feature: index of its left feature, or -1
  std::vector<ReferenceOutcome> outcome;
};

// right, left: column-sorted columns of one (row, class).
inline ReferenceResult ReferenceMatchLists(const std::vector<int>& right, const std::vector<int>& left,
                                           int min_disparity, int max_disparity, bool rematch) {
  ReferenceResult r;
  r.partner.assign(right.size(), -1);
  r.outcome.assign(right.size(), ReferenceOutcome::kUnpaired);
  std::vector<int> left_partner(left.size(), -1);
  auto valid = [&](int i, int j) {
    const int d = left[j] - right[i];
    return d >= min_disparity && d <= max_disparity;
  };
  for (int i = 0; i < static_cast<int>(right.size()); ++i) {
    int first = -1;
    for (int j = 0; j < static_cast<int>(left.size()); ++j) {
      if (left_partner[j] < 0 && valid(i, j)) {
        first = j;
        break;
      }
    }
    if (first >= 0) {
      r.partner[i] = first;
      left_partner[first] = i;
      r.outcome[i] = ReferenceOutcome::kMatched;
      continue;
    }
    if (!rematch) continue;
    int best = -1;
    for (int j = 0; j < static_cast<int>(left.size()); ++j) {
      const int holder = left_partner[j];
      if (holder < 0 || !valid(i, j)) continue;
      if (left[j] - right[i] >= left[j] - right[holder]) continue;  // must reduce disparity
      // Would (i, j) cross another match (k, m), k != holder? Crossing:
      // right and left orders disagree.
      bool crosses = false;
      for (int k = 0; k < static_cast<int>(right.size()) && !crosses; ++k) {
        if (k == holder || k == i || r.partner[k] < 0) continue;
        const int m = r.partner[k];
        crosses = (right[k] < right[i]) != (left[m] < left[j]);
      }
      if (crosses) continue;
      if (best < 0 || left[j] < left[best]) best = j;
    }
    if (best < 0) continue;
    const int holder = left_partner[best];
    r.partner[holder] = -1;
    r.outcome[holder] = ReferenceOutcome::kErroneous;
    r.partner[i] = best;
    left_partner[best] = i;
    r.outcome[i] = ReferenceOutcome::kMatched;
  }
  return r;
}

}  // namespace raven::stopgo::test
