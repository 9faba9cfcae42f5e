// The Stop&Go feature data structure (thesis Appendix A.2, Figure A.2):
// "organized by row, class, and column, in that order. There is an array of
// rows, each pointing to an array of all possible classes. Each class points
// to a variable-length list of all pixels corresponding to that class sorted
// by column. The data structure for each pixel contains fields for
// representing the row and column indices for that pixel [...] and
// information such as the class in which the pixel belongs."
//
// Layout: compressed rows (CSR). All pixel records of an image sit in one
// array, grouped by row, within a row by class, within a class by column;
// an offsets array of rows * 72 + 1 entries says where each (row, class)
// list starts. Only the 72 valid classes of A.2 get a slot (the homogeneous
// class and the 8 horizontal-only classes are never features): the slot of
// a class is its rank among the valid classes (ValidClassSlot).
//
// Why this layout: correspondence (A.3) walks one (row, class) list of each
// image at a time; contiguous, column-sorted lists make that a linear merge
// with no pointer chasing. Built from a FeatureSet by a counting sort (one
// counting pass, one prefix sum, one scatter pass): O(features + rows * 72),
// stable, so the row-major order of FeatureSet::points gives column order
// within every list for free.
//
// Allocation: the offsets are sized once per image height; the pixel array
// keeps its capacity, so once warm (after the frame with the most features)
// Build() does not allocate (STYLE "allocate once per resolution").
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "raven/features/contrast_class.h"
#include "raven/features/feature_set.h"

namespace raven::stopgo {

inline constexpr int kClassSlots = kNumValidContrastClasses;  // 72
inline constexpr int kNoSlot = -1;

// The slot (0..71) of every class code 0..80, kNoSlot for the 9 invalid ones.
inline constexpr std::array<int8_t, kNumContrastClasses> kSlotOfClass = [] {
  std::array<int8_t, kNumContrastClasses> slot{};
  int next = 0;
  for (int c = 0; c < kNumContrastClasses; ++c)
    slot[c] = IsValidContrastClass(c) ? static_cast<int8_t>(next++) : static_cast<int8_t>(kNoSlot);
  return slot;
}();

// Slot of a class code; kNoSlot for invalid codes and kNoFeature.
constexpr int ValidClassSlot(int contrast_class) {
  return contrast_class >= 0 && contrast_class < kNumContrastClasses ? kSlotOfClass[contrast_class]
                                                                     : kNoSlot;
}

// The class code of a slot 0..71.
constexpr ContrastClass ClassOfSlot(int slot) { return kValidContrastClasses[slot]; }

// One pixel record of Figure A.2. 16-bit indices: images up to 32767 pixels
// on a side (checked by Build).
struct FeaturePixel {
  int16_t column = 0;          // zero-based image column (x)
  int16_t row = 0;             // zero-based image row (y)
  ContrastClass contrast_class = kNoFeature;  // 27 t + 9 b + 3 l + r, valid (A.2)
};

class FeatureTable {
 public:
  // Rebuilds the table from one image's features. features.classes is the
  // CV_8UC1 class map, features.points the feature pixels in row-major
  // order (as ExtractContrastFeatures fills them). Points whose class is not
  // one of the 72 valid ones are skipped (counted in skipped()). Throws
  // std::invalid_argument when the class map is not CV_8UC1, larger than
  // 32767 on a side, or a point lies outside it or out of row-major order.
  void Build(const FeatureSet& features);

  int rows() const { return rows_; }
  int cols() const { return cols_; }
  int size() const { return static_cast<int>(pixels_.size()); }
  int skipped() const { return skipped_; }

  // All pixel records, row by row, class slot by class slot, column by
  // column. Indices into this array identify a feature (correspondence
  // keeps its state in arrays indexed the same way).
  std::span<const FeaturePixel> pixels() const { return pixels_; }

  // Index of the first record of (row, slot) in pixels(); the list ends at
  // Begin(row, slot + 1) (slot + 1 may be kClassSlots: the next row's start).
  int Begin(int row, int slot) const { return offsets_[static_cast<size_t>(row) * kClassSlots + slot]; }
  int End(int row, int slot) const { return offsets_[static_cast<size_t>(row) * kClassSlots + slot + 1]; }
  // The column-sorted list of one class in one row.
  std::span<const FeaturePixel> List(int row, int slot) const {
    const int b = Begin(row, slot);
    return std::span<const FeaturePixel>(pixels_).subspan(b, End(row, slot) - b);
  }
  // Every record of one row (class-major).
  int RowBegin(int row) const { return Begin(row, 0); }
  int RowEnd(int row) const { return Begin(row + 1, 0); }

 private:
  int rows_ = 0, cols_ = 0, skipped_ = 0;
  std::vector<int32_t> offsets_;  // rows * 72 + 1
  std::vector<int32_t> cursor_;   // scatter positions, rows * 72
  std::vector<FeaturePixel> pixels_;
};

}  // namespace raven::stopgo
