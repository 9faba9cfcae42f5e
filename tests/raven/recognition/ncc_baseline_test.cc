// The NCC template-matching baseline (ncc_baseline.h).
#include "raven/recognition/ncc_baseline.h"

#include <random>
#include <stdexcept>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "raven/recognition/sign_views.h"

namespace raven::recognition {
namespace {

cv::Mat RandomImage(std::mt19937& rng, cv::Size size) {
  cv::Mat m(size, CV_8UC3);
  std::uniform_int_distribution<int> d(0, 255);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols * 3; ++x) m.ptr<uchar>(y)[x] = static_cast<uchar>(d(rng));
  return m;
}

// The fast correlation is cv::matchTemplate's TM_CCOEFF_NORMED.
TEST(NccBaseline, CorrelationIsMatchTemplatesCcoeffNormed) {
  std::mt19937 rng(11);
  for (const cv::Size size : {cv::Size(16, 16), cv::Size(7, 5), cv::Size(3, 11)}) {
    for (int trial = 0; trial < 20; ++trial) {
      const cv::Mat a = RandomImage(rng, size);
      cv::Mat b = RandomImage(rng, size);
      if (trial % 3 == 0) cv::addWeighted(a, 0.8, b, 0.2, 10, b);  // correlated pairs too
      cv::Mat result;
      cv::matchTemplate(a, b, result, cv::TM_CCOEFF_NORMED);
      EXPECT_NEAR(NccBaseline::Correlation(a, b), result.at<float>(0, 0), 1e-4) << size << " " << trial;
    }
  }
  // Gain and offset leave it at 1; a flat image is uncorrelated.
  const cv::Mat a = RandomImage(rng, cv::Size(16, 16));
  cv::Mat brighter;
  a.convertTo(brighter, CV_8UC3, 0.5, 40);
  EXPECT_GT(NccBaseline::Correlation(a, brighter), 0.99);
  EXPECT_EQ(NccBaseline::Correlation(a, cv::Mat(16, 16, CV_8UC3, cv::Scalar(9, 9, 9))), 0.0);
  EXPECT_THROW(NccBaseline::Correlation(a, cv::Mat(8, 8, CV_8UC3)), std::invalid_argument);
}

TEST(NccBaseline, LabelsNewInstancesOfClearlyDifferentSigns) {
  SignViewSetOptions views;
  views.views_per_label = 12;
  views.min_distance_m = 8.0;
  views.max_distance_m = 12.0;
  NccBaseline ncc(AsLabelledImages(RenderSignViewSet(views)));
  ASSERT_EQ(ncc.labels().size(), 5u);
  for (double t : ncc.thresholds()) {
    EXPECT_GT(t, 0.0);
    EXPECT_LE(t, 2.0);
  }
  int correct = 0;
  for (int i = 0; i < 5; ++i) {
    SignViewParams p;
    p.label = ncc.labels()[i];
    p.distance_m = 10.0;
    p.seed = 1000 + i;
    const SignView v = RenderSignView(p);
    const NccBaseline::Result r = ncc.Classify(v.image, v.box);
    EXPECT_GT(r.ncc, 0.0) << p.label;
    correct += r.label_index == i ? 1 : 0;
  }
  EXPECT_GE(correct, 4);
  EXPECT_THROW(NccBaseline({}), std::invalid_argument);
}

}  // namespace
}  // namespace raven::recognition
