// "Allocate once per resolution, not per frame" (STYLE.md): a warm call of
// ExtractContrastFeatures must not touch the heap. cv::Mat buffers come from
// cv::fastMalloc, whose reuse the pointer checks in contrast_features_test.cc
// cover; this file counts operator new (std::vector and everything else).
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "../testing/counting_new.h"

#include "feature_test_images.h"
#include "raven/features/contrast_features.h"

using raven::testing::g_allocations;
using raven::testing::g_counting;

namespace raven {
namespace {

TEST(ContrastAllocationTest, AWarmCallDoesNotAllocate) {
  const cv::Mat first = test::RealisticImage({320, 240}, 1);
  const cv::Mat second = test::RealisticImage({320, 240}, 2);
  for (ContrastScheme scheme : {ContrastScheme::kFullContrast, ContrastScheme::kColourContrast,
                                ContrastScheme::kHalfContrast, ContrastScheme::kBlurredHalfContrast}) {
    ContrastOptions options;
    options.scheme = scheme;
    options.compute_class_histogram = true;
    FeatureSet out;
    ContrastWorkspace ws;
    // Warm up on both frames so that the point vector has room for the
    // larger of the two.
    ExtractContrastFeatures(first, options, out, ws);
    ExtractContrastFeatures(second, options, out, ws);
    const uint8_t* classes = out.classes.data;
    g_allocations = 0;
    g_counting = true;
    const ContrastResult a = ExtractContrastFeatures(first, options, out, ws);
    const ContrastResult b = ExtractContrastFeatures(second, options, out, ws);
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0) << ContrastSchemeName(scheme);
    EXPECT_EQ(out.classes.data, classes);
    EXPECT_GT(a.feature_count, 0);
    EXPECT_GT(b.feature_count, 0);
  }
}

}  // namespace
}  // namespace raven
