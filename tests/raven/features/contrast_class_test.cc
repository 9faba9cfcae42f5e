#include "raven/features/contrast_class.h"

#include <set>

#include <gtest/gtest.h>

namespace raven {
namespace {

TEST(ContrastClassTest, EncodingRoundTripsEveryDigitCombination) {
  std::set<int> seen;
  for (int t = 0; t < 3; ++t)
    for (int b = 0; b < 3; ++b)
      for (int l = 0; l < 3; ++l)
        for (int r = 0; r < 3; ++r) {
          const int c = ContrastClassOf(t, b, l, r);
          ASSERT_GE(c, 0);
          ASSERT_LT(c, kNumContrastClasses);
          const ContrastDigits d = DigitsOfContrastClass(c);
          EXPECT_EQ(d.top, t);
          EXPECT_EQ(d.bottom, b);
          EXPECT_EQ(d.left, l);
          EXPECT_EQ(d.right, r);
          seen.insert(c);
        }
  EXPECT_EQ(seen.size(), 81u);
  // feature_set.h's weights: 27 top, 9 bottom, 3 left, 1 right.
  EXPECT_EQ(ContrastClassOf(1, 0, 0, 0), 27);
  EXPECT_EQ(ContrastClassOf(0, 1, 0, 0), 9);
  EXPECT_EQ(ContrastClassOf(0, 0, 1, 0), 3);
  EXPECT_EQ(ContrastClassOf(0, 0, 0, 1), 1);
  EXPECT_EQ(ContrastClassOf(kDigitSame, kDigitSame, kDigitSame, kDigitSame), kHomogeneousClass);
}

TEST(ContrastClassTest, ExactlyTheHomogeneousAndEightHorizontalOnlyClassesAreInvalid) {
  std::set<int> invalid;
  for (int c = 0; c < kNumContrastClasses; ++c)
    if (!IsValidContrastClass(c)) invalid.insert(c);
  EXPECT_EQ(invalid, (std::set<int>{4, 13, 22, 31, 40, 49, 58, 67, 76}));

  std::set<int> horizontal_only;
  for (int c = 0; c < kNumContrastClasses; ++c)
    if (IsHorizontalOnlyContrastClass(c)) horizontal_only.insert(c);
  EXPECT_EQ(horizontal_only, (std::set<int>{4, 13, 22, 31, 49, 58, 67, 76}));
  EXPECT_FALSE(IsHorizontalOnlyContrastClass(kHomogeneousClass));
}

TEST(ContrastClassTest, ValidMeansAVerticalEdgeTouchesThePixel) {
  int valid = 0;
  for (int c = 0; c < kNumContrastClasses; ++c) {
    const ContrastDigits d = DigitsOfContrastClass(c);
    const bool vertical_edge = d.left != kDigitSame || d.right != kDigitSame;
    EXPECT_EQ(IsValidContrastClass(c), vertical_edge) << "class " << c;
    EXPECT_EQ(kValidContrastClassTable[c], IsValidContrastClass(c)) << "class " << c;
    valid += IsValidContrastClass(c) ? 1 : 0;
  }
  EXPECT_EQ(valid, 72);
}

TEST(ContrastClassTest, ValidClassListIsSortedAndComplete) {
  int previous = -1;
  for (ContrastClass c : kValidContrastClasses) {
    EXPECT_GT(static_cast<int>(c), previous);
    EXPECT_TRUE(IsValidContrastClass(c));
    previous = c;
  }
  EXPECT_EQ(kValidContrastClasses.size(), 72u);
}

TEST(ContrastClassTest, OutOfRangeCodesAreNotValid) {
  EXPECT_FALSE(IsValidContrastClass(kNoFeature));
  EXPECT_FALSE(IsValidContrastClass(-1));
  EXPECT_FALSE(IsValidContrastClass(81));
  EXPECT_FALSE(IsHorizontalOnlyContrastClass(81));
}

}  // namespace
}  // namespace raven
