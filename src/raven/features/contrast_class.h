// The contrast class code of feature_set.h, spelled out: building a class
// from its four neighbour digits, taking it apart, and the table of the 72
// valid classes (thesis Appendix A.2, Figure A.3).
//
//   class = 27 * top + 9 * bottom + 3 * left + right
//   digit 0 = the neighbour is darker (colour scheme: duller) than the centre,
//         1 = the same, 2 = lighter (colour scheme: more colourful).
//
// Which classes are never features. A.2: "To narrow the scope of detection
// to vertical edges, the eight classes with only horizontal edges are
// discarded, and the homogeneous class is also discarded." A horizontal
// edge lies between a pixel and its top or bottom neighbour, so the eight
// horizontal-only classes are those with left = right = same and (top,
// bottom) != (same, same): 27 * t + 9 * b + 4 for (t, b) != (1, 1), i.e.
// 4, 13, 22, 31, 49, 58, 67, 76; the homogeneous class is 40. Equivalently,
// and this is what the fast kernels test: a class is valid exactly when its
// left or its right digit differs from "same" - a vertical edge touches the
// pixel. 81 - 8 - 1 = 72 valid classes.
#pragma once

#include <array>

#include "raven/features/feature_set.h"

namespace raven {

// Digit values of one neighbour relative to the centre pixel.
inline constexpr int kDigitDarker = 0;   // colour classifier: duller
inline constexpr int kDigitSame = 1;     // colour classifier: alike
inline constexpr int kDigitLighter = 2;  // colour classifier: more colourful

// The homogeneous class: all four neighbours the same as the centre.
inline constexpr int kHomogeneousClass = 40;
inline constexpr int kNumValidContrastClasses = 72;

// Digits in [0, 2] each; result in [0, 80].
constexpr int ContrastClassOf(int top, int bottom, int left, int right) {
  return 27 * top + 9 * bottom + 3 * left + right;
}

// The four digits of a class in [0, 80].
struct ContrastDigits {
  int top, bottom, left, right;
};
constexpr ContrastDigits DigitsOfContrastClass(int contrast_class) {
  return {contrast_class / 27, (contrast_class / 9) % 3, (contrast_class / 3) % 3,
          contrast_class % 3};
}

// True for the eight classes whose only contrast is with the top and/or
// bottom neighbour (a horizontal edge, A.2).
constexpr bool IsHorizontalOnlyContrastClass(int contrast_class) {
  if (contrast_class < 0 || contrast_class >= kNumContrastClasses) return false;
  const ContrastDigits d = DigitsOfContrastClass(contrast_class);
  return d.left == kDigitSame && d.right == kDigitSame &&
         !(d.top == kDigitSame && d.bottom == kDigitSame);
}

// True for the 72 classes that are features: in [0, 80], neither
// homogeneous nor horizontal-only. kNoFeature (255) and any other value
// outside [0, 80] are not valid.
constexpr bool IsValidContrastClass(int contrast_class) {
  if (contrast_class < 0 || contrast_class >= kNumContrastClasses) return false;
  return contrast_class != kHomogeneousClass && !IsHorizontalOnlyContrastClass(contrast_class);
}

// Validity of every class code, indexed by class (0..80).
inline constexpr std::array<bool, kNumContrastClasses> kValidContrastClassTable = [] {
  std::array<bool, kNumContrastClasses> table{};
  for (int c = 0; c < kNumContrastClasses; ++c) table[c] = IsValidContrastClass(c);
  return table;
}();

// The 72 valid classes in increasing order (e.g. for per-class data
// structures like Figure A.2's, which only need slots for these).
inline constexpr std::array<ContrastClass, kNumValidContrastClasses> kValidContrastClasses = [] {
  std::array<ContrastClass, kNumValidContrastClasses> list{};
  int n = 0;
  for (int c = 0; c < kNumContrastClasses; ++c)
    if (IsValidContrastClass(c)) list[n++] = static_cast<ContrastClass>(c);
  return list;
}();

static_assert([] {
  int valid = 0;
  for (bool v : kValidContrastClassTable) valid += v ? 1 : 0;
  return valid == kNumValidContrastClasses;
}(), "A.2: 81 classes, 72 of them valid");

}  // namespace raven
