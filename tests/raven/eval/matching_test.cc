#include "raven/eval/matching.h"

#include <cmath>

#include <gtest/gtest.h>

#include "eval_test_util.h"

namespace raven::eval {
namespace {

TEST(EvalContainedFractionTest, InsideHalfOutsideAndMargin) {
  const BoxPx truth{10, 20, 6, 6};
  EXPECT_DOUBLE_EQ(ContainedFraction(BoxPx{11, 21, 4, 4}, truth, 0), 1.0);
  // Half of a 6x6 window to the right of the box.
  EXPECT_DOUBLE_EQ(ContainedFraction(BoxPx{13, 20, 6, 6}, truth, 0), 0.5);
  EXPECT_DOUBLE_EQ(ContainedFraction(BoxPx{30, 20, 6, 6}, truth, 0), 0.0);
  // An 8x8 window one pixel larger on every side: inside the box grown by
  // 1 px, but only 36/64 inside the box itself.
  EXPECT_DOUBLE_EQ(ContainedFraction(BoxPx{9, 19, 8, 8}, truth, 1), 1.0);
  EXPECT_DOUBLE_EQ(ContainedFraction(BoxPx{9, 19, 8, 8}, truth, 0), 36.0 / 64.0);
}

TEST(EvalContainedFractionTest, ZeroAreaDetectionUsesItsCentre) {
  const BoxPx truth{10, 20, 6, 6};
  EXPECT_DOUBLE_EQ(ContainedFraction(BoxPx{12, 22, 0, 0}, truth, 0), 1.0);
  EXPECT_DOUBLE_EQ(ContainedFraction(BoxPx{12, 22, 0, 3}, truth, 0), 1.0);
  EXPECT_DOUBLE_EQ(ContainedFraction(BoxPx{17, 22, 0, 0}, truth, 0), 0.0);
  EXPECT_DOUBLE_EQ(ContainedFraction(BoxPx{17, 22, 0, 0}, truth, 1), 1.0);
}

TEST(EvalOverlapAreaTest, Basic) {
  EXPECT_DOUBLE_EQ(OverlapArea(BoxPx{0, 0, 4, 4}, BoxPx{2, 2, 4, 4}), 4.0);
  EXPECT_DOUBLE_EQ(OverlapArea(BoxPx{0, 0, 4, 4}, BoxPx{4, 0, 4, 4}), 0.0);
  EXPECT_DOUBLE_EQ(OverlapArea(BoxPx{0, 0, 0, 4}, BoxPx{0, 0, 4, 4}), 0.0);
}

TruthObject Object(const std::string& id, const std::string& label, BoxPx box, double z) {
  TruthObject o;
  o.id = id;
  o.label = label;
  o.bbox = box;
  o.position_m = {0, 0, z};
  o.size_m = {1, 1};
  o.disparity_px = 10;
  return o;
}

Detection Window(BoxPx box, double disparity = 10) {
  Detection d;
  d.bbox = box;
  d.disparity_px = disparity;
  return d;
}

TEST(EvalAssignDetectionsTest, LargestShareThenNearest) {
  const EvalOptions options;
  // A sign (near) in front of a building (far) whose box holds it whole.
  const std::vector<TruthObject> objects = {Object("building-1", "building", {0, 0, 100, 60}, 40),
                                            Object("stop-1", "stop", {40, 20, 10, 10}, 20)};
  const std::vector<Detection> dets = {
      Window({41, 21, 8, 8}),    // all of it in both boxes: tie -> the nearer sign
      Window({10, 10, 20, 20}),  // on the building only
      Window({45, 25, 10, 10}),  // 36 % of it on the sign (grown box), all on the building
      Window({200, 200, 5, 5}),  // on nothing: phantom
  };
  const std::vector<int> owner = AssignDetections(dets, objects, options);
  ASSERT_EQ(owner.size(), 4u);
  EXPECT_EQ(owner[0], 1);
  EXPECT_EQ(owner[1], 0);
  EXPECT_EQ(owner[2], 0);
  EXPECT_EQ(owner[3], -1);
}

TEST(EvalAssignDetectionsTest, TieBetweenEquallyFarObjectsGoesToTheFirst) {
  const std::vector<TruthObject> objects = {Object("a", "stop", {0, 0, 10, 10}, 20),
                                            Object("b", "yield", {0, 0, 10, 10}, 20)};
  EXPECT_EQ(AssignDetections({Window({1, 1, 5, 5})}, objects, EvalOptions{}).front(), 0);
}

TEST(EvalAssignDetectionsTest, ContainmentThresholdIsInclusive) {
  const std::vector<TruthObject> objects = {Object("stop-1", "stop", {10, 10, 10, 10}, 20)};
  EvalOptions options;
  options.box_margin_px = 0;
  // Exactly half the window inside.
  EXPECT_EQ(AssignDetections({Window({15, 10, 10, 10})}, objects, options).front(), 0);
  // Just under half.
  EXPECT_EQ(AssignDetections({Window({15.1, 10, 10, 10})}, objects, options).front(), -1);
}

TEST(EvalAssignDetectionsTest, WindowMuchLargerThanTheTargetIsNotOnIt) {
  const std::vector<TruthObject> objects = {Object("stop-1", "stop", {50, 50, 6, 6}, 40)};
  // 40x40 around a 6x6 sign: (8*8)/(40*40) = 4 % of it inside the grown box.
  EXPECT_EQ(AssignDetections({Window({33, 33, 40, 40})}, objects, EvalOptions{}).front(), -1);
}

TEST(EvalCorrespondenceTest, DisparityToleranceIsInclusiveAtOnePixel) {
  const EvalOptions options;
  TruthObject truth = Object("stop-1", "stop", {0, 0, 5, 5}, 20);
  truth.disparity_px = 1.9;
  EXPECT_TRUE(IsCorrectlyCorresponded(Window({0, 0, 5, 5}, 2.9), truth, options));
  EXPECT_TRUE(IsCorrectlyCorresponded(Window({0, 0, 5, 5}, 0.9), truth, options));
  EXPECT_FALSE(IsCorrectlyCorresponded(Window({0, 0, 5, 5}, 2.95), truth, options));
  EXPECT_FALSE(IsCorrectlyCorresponded(Window({0, 0, 5, 5}, 3.9), truth, options));
}

TEST(EvalCorrespondenceTest, RangeModeJudgesTheEquivalentDisparity) {
  EvalOptions options;
  options.correspondence = Correspondence::kRange;
  TruthObject truth = Object("stop-1", "stop", {0, 0, 5, 5}, 10);
  truth.disparity_px = 8;
  Detection d = Window({0, 0, 5, 5}, 1000);  // its own disparity_px is ignored
  d.position_m = {0, 0, 10 * 8.0 / 7.0};     // d_eq = 8 * 10 / z_det = 7: one pixel off
  EXPECT_NEAR(*JudgedDisparityPx(d, truth, options), 7.0, 1e-12);
  EXPECT_TRUE(IsCorrectlyCorresponded(d, truth, options));
  d.position_m = {0, 0, 20};  // d_eq = 4
  EXPECT_FALSE(IsCorrectlyCorresponded(d, truth, options));
  d.position_m = {0, 0, -3};  // behind the camera: cannot be judged
  EXPECT_FALSE(JudgedDisparityPx(d, truth, options).has_value());
  EXPECT_FALSE(IsCorrectlyCorresponded(d, truth, options));
}

TEST(EvalRelativeErrorsTest, RelativeToStraightLineDistanceAndTrueSize) {
  TruthObject truth;
  truth.position_m = {3, 0, 4};  // D = 5
  truth.size_m = {2, 0.5};
  Detection d;
  d.position_m = {3.5, -0.25, 4};  // |p| = sqrt(12.25 + 0.0625 + 16)
  d.size_m = {2.2, 0.4};
  const RelativeErrors e = ComputeRelativeErrors(d, truth);
  EXPECT_DOUBLE_EQ(*e[kErrorX], 0.1);
  EXPECT_DOUBLE_EQ(*e[kErrorY], -0.05);
  EXPECT_DOUBLE_EQ(*e[kErrorZ], 0.0);
  EXPECT_DOUBLE_EQ(*e[kErrorRange], (std::sqrt(28.3125) - 5) / 5);
  EXPECT_NEAR(*e[kErrorWidth], 0.1, 1e-15);
  EXPECT_NEAR(*e[kErrorHeight], -0.2, 1e-15);
}

TEST(EvalRelativeErrorsTest, UndefinedErrorsAreEmpty) {
  TruthObject truth;  // at the origin, zero size
  Detection d;
  d.position_m = {1, 1, 1};
  d.size_m = {1, 1};
  const RelativeErrors e = ComputeRelativeErrors(d, truth);
  for (const auto& v : e) EXPECT_FALSE(v.has_value());
}

TEST(EvalErrorKindTest, NamesAndKeys) {
  EXPECT_STREQ(ErrorKindName(kErrorRange), "range");
  EXPECT_STREQ(ErrorKindKey(kErrorHeight), "eh");
  EXPECT_STREQ(ErrorKindKey(kErrorX), "ex");
}

}  // namespace
}  // namespace raven::eval
