// The match kernels (match_kernels.h): every kernel set computes the
// weighted L1 distance, prunes exactly the candidates whose full ratio is
// above 1, and agrees with itself to the bit between its pruned, full and
// coarse-level paths; the AVX2 set (when this CPU has it) agrees with the
// portable one to float rounding and gives the same decisions.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "raven/recognition/match_kernels.h"
#include "raven/recognition/object_recognizer.h"
#include "recognition_test_util.h"

namespace raven::recognition {
namespace {

std::vector<const MatchKernels*> AllKernels() {
  std::vector<const MatchKernels*> all = {&PortableMatchKernels()};
  if (const MatchKernels* avx2 = Avx2MatchKernels()) all.push_back(avx2);
  return all;
}

struct Rows {
  MatchRow w, a, v;
};

Rows RandomRows(int n, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  Rows r;
  for (int i = 0; i < n; ++i) {
    r.w.push_back(u(rng) * 0.1f);
    r.a.push_back(u(rng));
    r.v.push_back(u(rng));
  }
  return r;
}

double Reference(const Rows& r) {
  double sum = 0.0;
  for (size_t i = 0; i < r.w.size(); ++i) sum += static_cast<double>(r.w[i]) * std::abs(double{r.a[i]} - r.v[i]);
  return sum;
}

TEST(MatchKernels, BestIsAvx2WhenTheCpuHasIt) {
  EXPECT_STREQ(PortableMatchKernels().name, "portable");
  if (Avx2MatchKernels() != nullptr) {
    EXPECT_STREQ(BestMatchKernels().name, "avx2");
  } else {
    EXPECT_STREQ(BestMatchKernels().name, "portable");
  }
}

TEST(MatchKernels, WeightedL1IsTheDefinitionAndBoundedRatioPrunesExactly) {
  std::mt19937 rng(5);
  for (const MatchKernels* k : AllKernels())
    for (const int n : {1, 3, 5, 7, 8, 9, 13, 16, 20, 24, 31, 32, 33, 80, 100, 320}) {
      for (int trial = 0; trial < 20; ++trial) {
        const Rows r = RandomRows(n, rng);
        const float full = k->weighted_l1(r.w.data(), r.a.data(), r.v.data(), n);
        const double ref = Reference(r);
        EXPECT_NEAR(full, ref, 1e-5 * (1.0 + ref)) << k->name << " n " << n;
        // Scales that put the ratio just below, at and above 1, and far.
        for (const double target : {0.25, 0.999, 1.0, 1.001, 1.5, 40.0}) {
          const float scale = static_cast<float>(target / std::max(ref, 1e-12));
          const float bounded = k->bounded_ratio(r.w.data(), r.a.data(), r.v.data(), n, scale);
          const float exact = full * scale;
          if (exact <= 1.0f) {
            EXPECT_EQ(bounded, exact) << k->name << " n " << n;  // to the bit
          } else {
            EXPECT_GT(bounded, 1.0f) << k->name << " n " << n;
          }
        }
      }
    }
}

TEST(MatchKernels, CoarseAndPruneLevelsKeepExactlyTheCandidatesAtOrBelowOne) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const int count = 61;  // not a multiple of 4 or 8: the scalar tail runs too
  for (const MatchKernels* k : AllKernels()) {
    // Coarse level: value-major rows of n < 8 values.
    for (const int n : {1, 5, 7}) {
      std::vector<float> weights(static_cast<size_t>(n) * count), values(weights.size()), inverse(count);
      std::vector<float> object(n);
      for (float& x : weights) x = u(rng) * 0.3f;
      for (float& x : values) x = u(rng);
      for (float& x : object) x = u(rng);
      // Ratios around 1: the mean sum is n * 0.15 / 3.
      for (float& x : inverse) x = (0.5f + u(rng)) / (n * 0.05f);
      std::vector<int> candidates(count);
      std::vector<float> ratio_sum(count, -1.0f);
      const int first = 3, last = count - 2;
      const int kept = k->coarse_level(weights.data(), values.data(), inverse.data(), count, object.data(), n, first,
                                       last, candidates.data(), ratio_sum.data());
      int expected = 0;
      for (int c = first; c < last; ++c) {
        std::vector<float> w(n), v(n);
        for (int j = 0; j < n; ++j) {
          w[j] = weights[static_cast<size_t>(j) * count + c];
          v[j] = values[static_cast<size_t>(j) * count + c];
        }
        const float ratio = k->weighted_l1(w.data(), object.data(), v.data(), n) * inverse[c];
        if (ratio <= 1.0f) {
          ASSERT_LT(expected, kept) << k->name;
          EXPECT_EQ(candidates[expected], c) << k->name;
          EXPECT_EQ(ratio_sum[c], ratio) << k->name << " candidate " << c;  // to the bit
          ++expected;
        }
      }
      EXPECT_EQ(kept, expected) << k->name << " n " << n;
      EXPECT_GT(kept, 0) << "the data should keep some candidates";
      EXPECT_LT(kept, last - first) << "and prune some";
    }
    // A finer level: candidate-major rows of stride values.
    const int n = 80, stride = 88;
    MatchRow weights(static_cast<size_t>(count) * stride), values(weights.size()), object(n);
    for (float& x : weights) x = u(rng) * 0.02f;
    for (float& x : values) x = u(rng);
    for (float& x : object) x = u(rng);
    std::vector<float> inverse(count);
    for (float& x : inverse) x = (0.8f + 0.4f * u(rng)) / (n * 0.01f / 3.0f);  // ratios around 1
    std::vector<int> candidates;
    for (int c = 0; c < count; c += 2) candidates.push_back(c);
    const std::vector<int> before = candidates;
    std::vector<float> ratio_sum(count, 0.5f);
    const int kept = k->prune_level(weights.data(), values.data(), stride, object.data(), n, inverse.data(),
                                    candidates.data(), static_cast<int>(candidates.size()), ratio_sum.data());
    int expected = 0;
    for (const int c : before) {
      const float ratio =
          k->weighted_l1(weights.data() + static_cast<size_t>(c) * stride, object.data(),
                         values.data() + static_cast<size_t>(c) * stride, n) * inverse[c];
      if (ratio <= 1.0f) {
        ASSERT_LT(expected, kept);
        EXPECT_EQ(candidates[expected], c) << k->name;
        EXPECT_EQ(ratio_sum[c], 0.5f + ratio) << k->name;
        ++expected;
      } else {
        EXPECT_EQ(ratio_sum[c], 0.5f) << k->name << ": a pruned candidate's sum is left alone";
      }
    }
    EXPECT_EQ(kept, expected) << k->name;
    EXPECT_GT(kept, 0);
    EXPECT_LT(kept, static_cast<int>(before.size()));
  }
}

TEST(MatchKernels, RecognizersWithEitherKernelSetDecideAlike) {
  const ObjectLibrary library = BuildLibrary(testing::ShapeViews(6));
  RecognizerOptions portable_options;
  portable_options.use_avx2 = false;
  ObjectRecognizer best(library), portable(library, portable_options);
  EXPECT_STREQ(portable.kernels(), "portable");
  Recognition a, b;
  int matched = 0;
  for (const std::string label : {"bar", "checker", "disc", "flat"})
    for (int size = 6; size <= 24; size += 3)
      for (int seed = 0; seed < 3; ++seed) {
        const cv::Mat image = testing::DrawShape(label, size, 100 * seed + size);
        const cv::Rect box(0, 0, size, size);
        best.Recognize(image, box, a);
        portable.Recognize(image, box, b);
        EXPECT_EQ(a.label_index, b.label_index) << label << size;
        EXPECT_EQ(a.survivors, b.survivors) << label << size;
        EXPECT_NEAR(a.score, b.score, 1e-5) << label << size;
        matched += a.label_index >= 0;
      }
  EXPECT_GT(matched, 0);
}

}  // namespace
}  // namespace raven::recognition
