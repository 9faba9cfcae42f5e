// The quality goal on real data with ground truth: the Middlebury
// Aloe pair (scripts/fetch_samples.sh), half size (641x555, 128 disparities,
// truth halved), bad-1.0 (the half-size form of bad-2.0) with missing pixels
// counted as bad must be at most 18 %. OpenCV's StereoSGBM gets 32 % here.
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "raven/dense/dense_matcher.h"
#include "raven/dense/dense_metrics.h"

#if defined(__SANITIZE_ADDRESS__)
#define RAVEN_DENSE_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RAVEN_DENSE_SANITIZED 1
#endif
#endif

namespace raven::dense {
namespace {

TEST(Aloe, HalfSizeBadPixelsAtMost18Percent) {
  const std::filesystem::path dir = std::filesystem::path(RAVEN_SOURCE_DIR) / "data" / "opencv-samples";
  if (!std::filesystem::exists(dir / "aloeL.jpg") || !std::filesystem::exists(dir / "aloeGT.png"))
    GTEST_SKIP() << "Aloe data missing in " << dir << " (run scripts/fetch_samples.sh)";
  StereoPairWithTruth pair = LoadStereoPairWithTruth(dir / "aloeL.jpg", dir / "aloeR.jpg", dir / "aloeGT.png", 1.0, 2);
  ASSERT_EQ(pair.left.size(), cv::Size(641, 555));
#ifdef RAVEN_DENSE_SANITIZED
  // Unoptimised sanitizer builds run the vector code many times slower: a
  // full-width band of rows keeps the check meaningful and quick.
  const cv::Rect crop(0, 200, 641, 160);
  pair.left = pair.left(crop).clone();
  pair.right = pair.right(crop).clone();
  pair.truth_px = pair.truth_px(crop).clone();
#endif
  DenseOptions options;  // the defaults are what this measures
  options.max_disparity = 127;
  options.threads = 2;
  DenseMatcher matcher(options);
  const DenseResult result = matcher.Compute(pair.left, pair.right);
  const DisparityErrorStats s = EvaluateDisparity(result.disparity_px, pair.truth_px, 1.0);
  RecordProperty("bad_percent", std::to_string(100 * s.bad_rate()));
  EXPECT_GT(s.known, pair.left.total() * 9 / 10);
  EXPECT_LE(s.bad_rate(), 0.18) << "bad " << 100 * s.bad_rate() << " %, D1 " << 100 * s.d1_rate() << " %";
  EXPECT_LE(s.d1_rate(), 0.15);
  EXPECT_DOUBLE_EQ(s.coverage(), 1.0);  // hole filling leaves nothing unknown
}

}  // namespace
}  // namespace raven::dense
