// The fast census and SGM kernels against the plain references, bit for
// bit, on random images of awkward sizes (libSGM's test/reference.h does the
// same for its GPU stages), and the same results for any number of threads.
#include "raven/dense/sgm.h"

#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "raven/dense/census.h"
#include "raven/dense/worker_pool.h"

namespace raven::dense {
namespace {

struct Case {
  std::string name;
  int width, height;
  int census_w, census_h;
  int min_d, max_d;
  bool bands;  // per-pixel bands (coarse-to-fine) or one uniform band
  int band_lanes;
  int paths;
  int threads;
};

std::string CaseName(const ::testing::TestParamInfo<Case>& info) { return info.param.name; }
void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

// Collects the rows an aggregator hands over into a whole volume.
struct Collector : SgmRowSink {
  std::vector<uint16_t> sum;
  int lanes = 0, width = 0;
  std::vector<int> seen;
  void Row(int, int y, const uint16_t* row) override {
    std::copy(row, row + static_cast<size_t>(width) * lanes, sum.begin() + static_cast<size_t>(y) * width * lanes);
    ++seen[y];
  }
};

// Smooth blobs plus noise: both flat regions (ties in the costs) and texture.
cv::Mat RandomImage(int w, int h, std::mt19937& rng) {
  cv::Mat img(h, w, CV_8UC1);
  std::uniform_int_distribution<int> noise(-12, 12);
  std::uniform_real_distribution<double> phase(0, 6.28);
  const double a = phase(rng), b = phase(rng);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double v = 128 + 60 * std::sin(0.21 * x + a) * std::cos(0.17 * y + b) + noise(rng);
      img.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(v);
    }
  // A few saturated and flat patches.
  if (w > 4 && h > 4) img(cv::Rect(0, 0, w / 3 + 1, h / 4 + 1)).setTo(255);
  return img;
}

// A right image that is the left one shifted by a disparity that varies,
// so that costs have real minima, plus noise.
cv::Mat ShiftedImage(const cv::Mat& left, int shift, std::mt19937& rng) {
  cv::Mat right(left.size(), CV_8UC1);
  std::uniform_int_distribution<int> noise(-4, 4);
  for (int y = 0; y < left.rows; ++y)
    for (int x = 0; x < left.cols; ++x) {
      const int xs = std::min(left.cols - 1, x + shift + (y * 3 / std::max(1, left.rows)));
      right.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(left.at<uint8_t>(y, xs) + noise(rng));
    }
  return right;
}

class SgmKernelTest : public ::testing::TestWithParam<Case> {};

TEST_P(SgmKernelTest, FastMatchesReferenceBitForBit) {
  const Case& c = GetParam();
  std::mt19937 rng(1234 + c.width * 7 + c.height);
  const cv::Mat left = RandomImage(c.width, c.height, rng);
  const cv::Mat right = ShiftedImage(left, std::max(0, (c.min_d + c.max_d) / 2), rng);

  SgmProblem problem;
  problem.width = c.width;
  problem.height = c.height;
  problem.min_disparity = c.min_d;
  problem.max_disparity = c.max_d;
  std::vector<int16_t> bands;
  if (c.bands) {
    problem.lanes = c.band_lanes;
    std::uniform_int_distribution<int> base(c.min_d, c.max_d);
    bands.resize(static_cast<size_t>(c.width) * c.height);
    // Runs of equal bases with jumps: offsets of 0, small and large.
    int current = base(rng);
    for (auto& b : bands) {
      if (rng() % 5 == 0) current = base(rng);
      b = static_cast<int16_t>(current);
    }
    problem.band_base = bands.data();
  } else {
    problem.lanes = (c.max_d - c.min_d + 1 + 15) / 16 * 16;
  }
  problem.guide = left.ptr<uint8_t>(0);
  problem.guide_step = left.step[0];
  problem.paths = c.paths;
  problem.p1 = 9;
  for (int g = 0; g < 256; ++g) problem.p2_by_gradient[g] = static_cast<uint8_t>(std::max(9, 120 * 12 / (12 + g)));
  ASSERT_EQ(problem.Check(), "");

  // Census: fast planes against the reference codes.
  const std::vector<uint64_t> ref_left = CensusTransformReference(left, c.census_w, c.census_h);
  const std::vector<uint64_t> ref_right = CensusTransformReference(right, c.census_w, c.census_h);
  const int bits = CensusBits(c.census_w, c.census_h);
  CensusPlanes planes_left, planes_right;
  PrepareCensusPlanes(c.width, c.height, bits, 16, 16, false, planes_left);
  PrepareCensusPlanes(c.width, c.height, bits, RightCensusPadLeft(problem), RightCensusPadRight(problem), true,
                      planes_right);
  cv::Mat padded_left(CensusPaddedSize(left.size(), c.census_w, c.census_h), CV_8UC1);
  cv::Mat padded_right(padded_left.size(), CV_8UC1);
  PadForCensus(left, c.census_w, c.census_h, 0, padded_left.rows, padded_left);
  PadForCensus(right, c.census_w, c.census_h, 0, padded_right.rows, padded_right);
  CensusTransformRows(padded_left, c.census_w, c.census_h, 0, c.height, planes_left);
  CensusTransformRows(padded_right, c.census_w, c.census_h, 0, c.height, planes_right);
  int census_mismatches = 0;
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      const size_t i = static_cast<size_t>(y) * c.width + x;
      census_mismatches += planes_left.Code(x, y) != ref_left[i];
      census_mismatches += planes_right.Code(x, y) != ref_right[i];
    }
  EXPECT_EQ(census_mismatches, 0);

  std::vector<uint8_t> ref_cost;
  std::vector<uint16_t> ref_sum;
  CostVolumeReference(ref_left, ref_right, problem, ref_cost);
  AggregateReference(ref_cost, problem, ref_sum);

  WorkerPool pool(c.threads);
  SgmAggregator fast;
  fast.Run(planes_left, planes_right, problem, pool);
  ASSERT_EQ(fast.volume_size(), ref_cost.size());
  size_t cost_diff = 0, sum_diff = 0, first_sum_diff = ref_sum.size();
  for (size_t i = 0; i < ref_cost.size(); ++i) {
    cost_diff += fast.cost()[i] != ref_cost[i];
    if (fast.sum()[i] != ref_sum[i]) {
      if (sum_diff == 0) first_sum_diff = i;
      ++sum_diff;
    }
  }
  EXPECT_EQ(cost_diff, 0u);
  EXPECT_EQ(sum_diff, 0u) << "first at pixel " << first_sum_diff / problem.lanes << " lane "
                          << first_sum_diff % problem.lanes;

  // A second run on the same aggregator (warm buffers) gives the same.
  fast.Run(planes_left, planes_right, problem, pool);
  size_t rerun_diff = 0;
  for (size_t i = 0; i < ref_sum.size(); ++i) rerun_diff += fast.sum()[i] != ref_sum[i];
  EXPECT_EQ(rerun_diff, 0u);

  // Row by row through a sink (what the matcher uses): the same sums, every
  // row exactly once.
  Collector rows;
  rows.lanes = problem.lanes;
  rows.width = c.width;
  rows.sum.assign(ref_sum.size(), 0);
  rows.seen.assign(c.height, 0);
  fast.Run(planes_left, planes_right, problem, pool, &rows);
  EXPECT_EQ(rows.seen, std::vector<int>(c.height, 1));
  size_t sink_diff = 0;
  for (size_t i = 0; i < ref_sum.size(); ++i) sink_diff += rows.sum[i] != ref_sum[i];
  EXPECT_EQ(sink_diff, 0u);
  EXPECT_EQ(fast.sum(), nullptr);  // no volume is kept with a sink
}

INSTANTIATE_TEST_SUITE_P(
    AwkwardSizes, SgmKernelTest,
    ::testing::Values(Case{"OnePixel", 1, 1, 9, 7, 0, 0, false, 16, 4, 1},
                      Case{"OnePixelEightPaths", 1, 1, 3, 3, 0, 5, false, 16, 8, 2},
                      Case{"OneRow", 29, 1, 5, 5, 0, 20, false, 32, 8, 2},
                      Case{"OneColumn", 1, 19, 5, 3, 0, 3, false, 16, 8, 3},
                      Case{"Odd37x23Range21", 37, 23, 9, 7, 0, 20, false, 32, 4, 1},
                      Case{"Odd37x23Range21Paths8Threads3", 37, 23, 9, 7, 0, 20, false, 32, 8, 3},
                      Case{"NegativeMin", 45, 17, 7, 5, -6, 11, false, 32, 8, 2},
                      Case{"RangeWiderThanImage", 13, 9, 3, 3, 0, 40, false, 48, 8, 2},
                      Case{"Width70Range33", 70, 12, 9, 7, 3, 35, false, 48, 8, 2},
                      Case{"Bands16", 53, 21, 9, 7, 0, 60, true, 16, 8, 2},
                      Case{"Bands32Paths4", 41, 19, 5, 5, 0, 50, true, 32, 4, 3},
                      Case{"BandsNegative", 66, 15, 9, 7, -9, 30, true, 16, 8, 4},
                      Case{"BandsWideStrips", 131, 9, 7, 7, 0, 90, true, 16, 8, 5},
                      Case{"TwoPathsUniform", 44, 13, 9, 7, 0, 25, false, 32, 2, 2},
                      Case{"TwoPathsBands", 59, 17, 9, 7, 0, 70, true, 16, 2, 3},
                      Case{"TwoPathsBands48OddRows", 38, 7, 7, 5, -3, 60, true, 48, 2, 2}),
    CaseName);

TEST(SgmAggregator, SameSumsForAnyThreadCount) {
  std::mt19937 rng(99);
  const int w = 97, h = 31;
  const cv::Mat left = RandomImage(w, h, rng);
  const cv::Mat right = ShiftedImage(left, 7, rng);
  SgmProblem problem;
  problem.width = w;
  problem.height = h;
  problem.min_disparity = 0;
  problem.max_disparity = 40;
  problem.lanes = 48;
  problem.guide = left.ptr<uint8_t>(0);
  problem.guide_step = left.step[0];
  problem.paths = 8;
  problem.p1 = 8;
  problem.p2_by_gradient.fill(100);
  CensusPlanes pl, pr;
  PrepareCensusPlanes(w, h, 62, 16, 16, false, pl);
  PrepareCensusPlanes(w, h, 62, RightCensusPadLeft(problem), RightCensusPadRight(problem), true, pr);
  cv::Mat padl(CensusPaddedSize(left.size(), 9, 7), CV_8UC1), padr(padl.size(), CV_8UC1);
  PadForCensus(left, 9, 7, 0, padl.rows, padl);
  PadForCensus(right, 9, 7, 0, padr.rows, padr);
  CensusTransformRows(padl, 9, 7, 0, h, pl);
  CensusTransformRows(padr, 9, 7, 0, h, pr);
  std::vector<uint16_t> first;
  for (int threads : {1, 2, 3, 4, 7}) {
    WorkerPool pool(threads);
    SgmAggregator agg;
    agg.Run(pl, pr, problem, pool);
    std::vector<uint16_t> sums(agg.sum(), agg.sum() + agg.volume_size());
    if (first.empty())
      first = sums;
    else
      EXPECT_EQ(sums, first) << threads << " threads";
  }
}

TEST(SgmProblem, CheckNamesTheBadField) {
  cv::Mat guide(4, 4, CV_8UC1, cv::Scalar(0));
  SgmProblem p;
  p.width = 4;
  p.height = 4;
  p.guide = guide.data;
  p.guide_step = guide.step[0];
  p.p2_by_gradient.fill(50);
  EXPECT_EQ(p.Check(), "");
  p.lanes = 24;
  EXPECT_NE(p.Check().find("lanes"), std::string::npos);
  p.lanes = 16;
  p.max_disparity = 20;
  EXPECT_NE(p.Check().find("cover"), std::string::npos);
  p.max_disparity = 15;
  p.paths = 6;
  EXPECT_NE(p.Check().find("paths"), std::string::npos);
  p.paths = 4;
  p.p2_by_gradient[3] = 250;
  EXPECT_NE(p.Check().find("p2_by_gradient[3]"), std::string::npos);
}

TEST(SgmAggregator, RejectsBandsOutsideTheRangeNamingThePixel) {
  cv::Mat img(6, 20, CV_8UC1, cv::Scalar(3));
  SgmProblem p;
  p.width = 20;
  p.height = 6;
  p.min_disparity = 0;
  p.max_disparity = 30;
  p.guide = img.data;
  p.guide_step = img.step[0];
  p.p2_by_gradient.fill(40);
  std::vector<int16_t> bands(120, 5);
  bands[2 * 20 + 7] = 31;
  p.band_base = bands.data();
  CensusPlanes l, r;
  PrepareCensusPlanes(20, 6, 8, 16, 16, false, l);
  PrepareCensusPlanes(20, 6, 8, RightCensusPadLeft(p), RightCensusPadRight(p), true, r);
  WorkerPool pool(1);
  SgmAggregator agg;
  try {
    agg.Run(l, r, p, pool);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("7,2"), std::string::npos) << e.what();
  }
}

TEST(Census, WindowTooLargeIsRejected) {
  cv::Mat img(5, 5, CV_8UC1, cv::Scalar(1));
  EXPECT_THROW(CensusTransformReference(img, 9, 9), std::invalid_argument);
  EXPECT_THROW(CensusTransformReference(img, 4, 3), std::invalid_argument);
}

TEST(Census, ReferenceBitsAreDarkerNeighbours) {
  // 3x3 window: bit i in raster order skipping the centre.
  cv::Mat img = (cv::Mat_<uint8_t>(3, 3) << 10, 50, 10, 50, 20, 50, 50, 10, 50);
  const std::vector<uint64_t> codes = CensusTransformReference(img, 3, 3);
  // Neighbours of the centre (20): 10 50 10 / 50 . 50 / 50 10 50.
  EXPECT_EQ(codes[4], (1u << 0) | (1u << 2) | (1u << 6));
}

TEST(WorkerPool, RunsEveryIndexAndRethrows) {
  WorkerPool pool(3);
  std::vector<int> seen(3, 0);
  pool.Run([&](int i) { seen[i] += 1; });
  EXPECT_EQ(seen, (std::vector<int>{1, 1, 1}));
  EXPECT_THROW(pool.Run([](int i) {
    if (i == 2) throw std::runtime_error("boom");
  }),
               std::runtime_error);
  pool.Run([&](int i) { seen[i] += 1; });  // still usable
  EXPECT_EQ(seen, (std::vector<int>{2, 2, 2}));
  EXPECT_THROW(WorkerPool(0), std::invalid_argument);
}

}  // namespace
}  // namespace raven::dense
