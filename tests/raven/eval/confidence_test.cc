#include "raven/eval/confidence.h"

#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

namespace raven::eval {
namespace {

std::vector<int64_t> Frames(int64_t first, int64_t count) {
  std::vector<int64_t> f;
  for (int64_t i = 0; i < count; ++i) f.push_back(first + i);
  return f;
}

// The definition written out literally (thesis 4.4), O(n^2): the reference
// the two-pointer version is checked against.
std::vector<double> ReferenceConfidence(const std::vector<int64_t>& frames,
                                        const std::vector<bool>& detected, int half) {
  std::vector<double> out;
  for (size_t i = 0; i < frames.size(); ++i) {
    int present = 0, hits = 0;
    for (size_t j = 0; j < frames.size(); ++j) {
      if (frames[j] < frames[i] - half || frames[j] > frames[i] + half) continue;
      ++present;
      hits += detected[j] ? 1 : 0;
    }
    out.push_back(static_cast<double>(hits) / present);
  }
  return out;
}

TEST(EvalWindowConfidenceTest, HandMadePatternIncludingTheEnds) {
  // Frames 0..11, detected only at the two ends: 1 1 0 0 0 0 0 0 0 0 1 1.
  const std::vector<int64_t> frames = Frames(0, 12);
  std::vector<bool> detected(12, false);
  detected[0] = detected[1] = detected[10] = detected[11] = true;
  const std::vector<double> c = WindowConfidence(frames, detected, 5);
  ASSERT_EQ(c.size(), 12u);
  EXPECT_DOUBLE_EQ(c[0], 2.0 / 6.0);    // window 0..5 (cut at the start): 0, 1
  EXPECT_DOUBLE_EQ(c[1], 2.0 / 7.0);    // 0..6
  EXPECT_DOUBLE_EQ(c[5], 3.0 / 11.0);   // 0..10: 0, 1, 10
  EXPECT_DOUBLE_EQ(c[6], 3.0 / 11.0);   // 1..11: 1, 10, 11
  EXPECT_DOUBLE_EQ(c[11], 2.0 / 6.0);   // 6..11 (cut at the end): 10, 11
}

TEST(EvalWindowConfidenceTest, AllDetectedIsOneEverywhere) {
  const std::vector<double> c = WindowConfidence(Frames(3, 20), std::vector<bool>(20, true), 5);
  for (double v : c) EXPECT_DOUBLE_EQ(v, 1.0);
}

TEST(EvalWindowConfidenceTest, FramesWhereTheTargetIsAbsentDoNotCount) {
  // Present at 0, 1, 2 and again at 10, 11 (hidden in between).
  const std::vector<int64_t> frames = {0, 1, 2, 10, 11};
  const std::vector<bool> detected = {true, false, true, false, false};
  const std::vector<double> c = WindowConfidence(frames, detected, 5);
  EXPECT_DOUBLE_EQ(c[0], 2.0 / 3.0);  // 0..5 holds 0, 1, 2
  EXPECT_DOUBLE_EQ(c[2], 2.0 / 3.0);  // -3..7: 0, 1, 2
  EXPECT_DOUBLE_EQ(c[3], 0.0);        // 5..15: 10, 11
  EXPECT_DOUBLE_EQ(WindowConfidence(frames, detected, 8)[3], 1.0 / 3.0);  // 2..18: 2, 10, 11
}

TEST(EvalWindowConfidenceTest, HalfWidthZeroIsTheFrameItself) {
  const std::vector<bool> detected = {true, false, false, true};
  const std::vector<double> c = WindowConfidence(Frames(0, 4), detected, 0);
  EXPECT_EQ(c, (std::vector<double>{1, 0, 0, 1}));
}

TEST(EvalWindowConfidenceTest, MatchesTheLiteralDefinitionOnRandomPatterns) {
  std::mt19937 rng(20000);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<int64_t> frames;
    std::vector<bool> detected;
    int64_t f = std::uniform_int_distribution<int>(0, 5)(rng);
    const int n = std::uniform_int_distribution<int>(1, 60)(rng);
    for (int i = 0; i < n; ++i) {
      frames.push_back(f);
      detected.push_back(std::bernoulli_distribution(0.6)(rng));
      f += std::uniform_int_distribution<int>(1, 4)(rng);  // gaps of up to 3 frames
    }
    const int half = std::uniform_int_distribution<int>(0, 7)(rng);
    EXPECT_EQ(WindowConfidence(frames, detected, half), ReferenceConfidence(frames, detected, half))
        << "trial " << trial;
  }
}

TEST(EvalWindowConfidenceTest, EmptyAndBadArguments) {
  EXPECT_TRUE(WindowConfidence({}, {}, 5).empty());
  EXPECT_THROW(WindowConfidence({0, 1}, {true}, 5), std::invalid_argument);
  EXPECT_THROW(WindowConfidence({0, 0}, {true, true}, 5), std::invalid_argument);
  EXPECT_THROW(WindowConfidence({0}, {true}, -1), std::invalid_argument);
}

}  // namespace
}  // namespace raven::eval
