// Stop&Go feature correspondence (thesis Appendix A.3, Figure A.6): row by
// row (the epipolar constraint) and class by class (A.2's pixel classes),
// right-image features are paired with left-image features of the same
// class.
//
// The rules, in the order Figure A.6 applies them within one (row, class):
//  1. Minimum disparity. The LEFTMOST remaining right-image feature is
//     paired with the FIRST valid unmatched left-image candidate; valid are
//     the left features to its right, at a disparity (left column - right
//     column) in [min_disparity_px, max_disparity_px]. "By pairing the first
//     feature encountered minimum disparity is guaranteed. This guarantee is
//     important because periodic structures can interfere with the
//     correspondence problem."
//  2. Rematch. When no valid unmatched candidate is left, existing matches
//     are evaluated: "If matching a leftover feature to an existing matched
//     feature reduces disparity, then the old match is broken and the new
//     leftover feature is treated as an erroneous response." The leftover
//     takes the left feature; the right feature that held it is released
//     as an ERRONEOUS response and is never matched again: "Attempting to
//     rematch the more recent leftover feature would violate the ordering
//     constraint" (Figure 2.7: matches must not cross).
//     Which existing match: under rule 1 the matches of one list never cross
//     (a later right feature always gets a left feature further right, see
//     correspondence.cc), so the latest match holds the rightmost matched
//     left feature. Of the matches whose left feature is a valid candidate
//     of the leftover, only that one can be taken without crossing another
//     match; it always reduces disparity (the leftover lies right of the
//     feature that held it). So the rule looks at the latest match alone.
//  3. Misclassification tolerance (optional). A.2: "This problem is solved
//     by allowing small misclassification errors. The unpaired features
//     remaining outside the misclassification tolerance are discarded."
//     With class_tolerance, after every class of a row is done, each right
//     feature still unpaired (not erroneous: those are never re-matched) is
//     paired by rule 1 with a still unmatched left feature of a
//     NEIGHBOURING class: one whose four digits differ from its own in one
//     digit by one step (darker <-> same or same <-> lighter for one
//     neighbour). No rematch in this pass. The rest are discarded.
//
// Disparity is in pixels of the images matched (CONTRACT: right column c is
// left column c + disparity); integer, as the thesis's pixel features are.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "raven/stopgo/feature_table.h"

namespace raven::stopgo {

struct CorrespondenceOptions {
  // Smallest disparity searched, pixels, >= 0. Default 1: A.3's candidates
  // lie "to the right of" the right feature; a zero disparity is a point at
  // infinity, which cannot be located.
  int min_disparity_px = 1;
  // Largest disparity searched, pixels, >= min_disparity_px: the disparity
  // of the nearest range of interest (StopGoPipeline sets it from
  // min_range_m as f s / min_range_m). Bounds the search, and with it the
  // damage a missing partner does: without a bound a right feature whose
  // partner was lost pairs with anything further right.
  int max_disparity_px = 64;
  // Rule 2 (A.3): leftovers take the latest match when that reduces its
  // disparity. On by default, as in Figure A.6; off for comparison.
  // Measured on the ideal drive at 640x480 (`raven eval`): confidence 0.76
  // with it, 0.75 without, phantoms per frame 0.10 and 0.45.
  bool rematch = true;
  // Rule 3 (A.2): second pass against neighbouring classes. Off by
  // default: measured on the ideal drive at 640x480, 53 % of the matches
  // on the targets correct with it against 55 % without, confidence 0.74
  // against 0.76 (the extra pairs are mostly wrong ones).
  bool class_tolerance = false;

  // Empty when valid, else a message naming the bad field.
  std::string Check() const;
};

// One pair: right-image feature (row, right_column) and left-image feature
// (row, left_column), left_column - right_column in [min, max] disparity.
struct FeatureMatch {
  int16_t row = 0;
  int16_t right_column = 0;
  int16_t left_column = 0;
  ContrastClass right_class = kNoFeature;
  ContrastClass left_class = kNoFeature;  // == right_class unless matched with tolerance
  int disparity_px() const { return left_column - right_column; }
};

// What became of each right-image feature.
enum class RightOutcome : uint8_t {
  kUnpaired = 0,   // no valid candidate (discarded)
  kMatched = 1,    // in the output
  kErroneous = 2,  // lost its match to a rematch (rule 2); never matched again
};

struct CorrespondenceStats {
  int right_features = 0, left_features = 0;
  int matched = 0;           // pairs output (== matches.size())
  int matched_tolerant = 0;  // ... of which by rule 3 (neighbouring classes)
  int rematches = 0;         // times rule 2 moved a left feature to a leftover
  int erroneous = 0;         // right features released by rule 2 (== rematches)
  int unpaired = 0;          // right features with no partner at the end
};

// Per-feature state, reused across frames (no allocation once warm).
struct CorrespondenceWorkspace {
  std::vector<int32_t> right_partner;  // per right table index: left table index, or -1
  std::vector<int32_t> left_partner;   // per left table index: right table index, or -1
  std::vector<RightOutcome> right_outcome;  // per right table index
};

// Corresponds the features of one stereo pair. right, left: tables of the
// same size (throws std::invalid_argument otherwise, or when options fail
// Check()). matches is cleared and refilled in the right table's order
// (row, class, column), keeping its capacity. After the call
// workspace.right_outcome[i] tells what became of right.pixels()[i].
CorrespondenceStats CorrespondFeatures(const FeatureTable& right, const FeatureTable& left,
                                       const CorrespondenceOptions& options,
                                       std::vector<FeatureMatch>& matches,
                                       CorrespondenceWorkspace& workspace);

// True when two valid classes differ in exactly one digit by exactly one
// step (rule 3's neighbouring classes). Symmetric; false for a == b.
constexpr bool AreNeighbouringClasses(int a, int b) {
  if (!IsValidContrastClass(a) || !IsValidContrastClass(b) || a == b) return false;
  const ContrastDigits da = DigitsOfContrastClass(a), db = DigitsOfContrastClass(b);
  const int diff[4] = {da.top - db.top, da.bottom - db.bottom, da.left - db.left, da.right - db.right};
  int changed = 0, step = 0;
  for (int d : diff) {
    if (d != 0) {
      ++changed;
      step = d < 0 ? -d : d;
    }
  }
  return changed == 1 && step == 1;
}

}  // namespace raven::stopgo
