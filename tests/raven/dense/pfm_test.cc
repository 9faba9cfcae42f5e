#include "raven/dense/pfm.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "../testing/temp_dir.h"

namespace raven::dense {
namespace {

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(Pfm, LittleEndianBottomRowFirstWithInf) {
  raven::testing::TempDir dir;
  cv::Mat m = (cv::Mat_<float>(2, 3) << 1.5f, -2.0f, 3.25f, std::numeric_limits<float>::infinity(), 0.0f, 7.0f);
  const std::string path = dir / "d.pfm";
  WritePfm(path, m);
  const std::string bytes = ReadBytes(path);
  const std::string header = "Pf\n3 2\n-1.0\n";
  ASSERT_EQ(bytes.size(), header.size() + 6 * 4);
  EXPECT_EQ(bytes.substr(0, header.size()), header);
  // The first row stored is the image's bottom row (inf, 0, 7), little-endian.
  float first;
  std::memcpy(&first, bytes.data() + header.size(), 4);
  EXPECT_TRUE(std::isinf(first) && first > 0);
  const unsigned char* b = reinterpret_cast<const unsigned char*>(bytes.data() + header.size() + 8);
  EXPECT_EQ(b[0] | b[1] << 8 | b[2] << 16 | b[3] << 24, 0x40e00000);  // 7.0f
  const cv::Mat back = ReadPfm(path);
  ASSERT_EQ(back.type(), CV_32FC1);
  ASSERT_EQ(back.size(), m.size());
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) {
      if (std::isinf(m.at<float>(y, x)))
        EXPECT_TRUE(std::isinf(back.at<float>(y, x)));
      else
        EXPECT_EQ(back.at<float>(y, x), m.at<float>(y, x));
    }
}

TEST(Pfm, ReadsBigEndianAndColour) {
  raven::testing::TempDir dir;
  const std::string path = dir / "big.pfm";
  {
    std::ofstream out(path, std::ios::binary);
    out << "PF\n1 1\n1.0\n";
    const unsigned char rgb[12] = {0x3f, 0x80, 0, 0, 0x40, 0, 0, 0, 0x40, 0x40, 0, 0};  // 1, 2, 3 big-endian
    out.write(reinterpret_cast<const char*>(rgb), 12);
  }
  const cv::Mat m = ReadPfm(path);
  ASSERT_EQ(m.type(), CV_32FC3);
  EXPECT_EQ(m.at<cv::Vec3f>(0, 0), cv::Vec3f(1, 2, 3));
}

TEST(Pfm, ErrorsNameTheFile) {
  raven::testing::TempDir dir;
  const std::string missing = dir / "missing.pfm";
  try {
    ReadPfm(missing);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.pfm"), std::string::npos);
  }
  const std::string bad = dir / "bad.pfm";
  std::ofstream(bad) << "P6\n1 1\n255\n";
  EXPECT_THROW(ReadPfm(bad), std::runtime_error);
  const std::string short_file = dir / "short.pfm";
  std::ofstream(short_file) << "Pf\n4 4\n-1.0\nabc";
  try {
    ReadPfm(short_file);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos);
  }
  EXPECT_THROW(WritePfm(dir / "x.pfm", cv::Mat(2, 2, CV_8UC1)), std::invalid_argument);
  EXPECT_THROW(WritePfm(dir.path() / "no-such-dir" / "x.pfm", cv::Mat(2, 2, CV_32FC1)), std::runtime_error);
}

}  // namespace
}  // namespace raven::dense
