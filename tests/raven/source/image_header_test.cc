#include "raven/source/image_header.h"

#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "source_test_util.h"

namespace raven {
namespace {

using raven::testing::CraftPng;
using raven::testing::Encode;

ImageHeader Parse(const std::vector<uint8_t>& bytes) {
  return ParseImageHeader(bytes.data(), bytes.size());
}

TEST(ImageHeader, ReadsPngSizeChannelsAndDepth) {
  const struct {
    int type;
    int channels, depth;
  } cases[] = {{CV_8UC3, 3, 8}, {CV_8UC1, 1, 8}, {CV_8UC4, 4, 8}, {CV_16UC1, 1, 16},
               {CV_16UC3, 3, 16}};
  for (const auto& c : cases) {
    const ImageHeader h = Parse(Encode(".png", cv::Mat(13, 29, c.type, cv::Scalar::all(7))));
    EXPECT_EQ(h.error, "") << cv::typeToString(c.type);
    EXPECT_EQ(h.format, ImageFormat::kPng);
    EXPECT_EQ(h.width, 29);
    EXPECT_EQ(h.height, 13);
    EXPECT_EQ(h.channels, c.channels) << cv::typeToString(c.type);
    EXPECT_EQ(h.bit_depth, c.depth) << cv::typeToString(c.type);
    EXPECT_TRUE(h.has_end_marker);
  }
}

TEST(ImageHeader, ReadsJpegSizeAndComponents) {
  for (int type : {CV_8UC3, CV_8UC1}) {
    const ImageHeader h = Parse(Encode(".jpg", cv::Mat(31, 17, type, cv::Scalar::all(99))));
    EXPECT_EQ(h.error, "");
    EXPECT_EQ(h.format, ImageFormat::kJpeg);
    EXPECT_EQ(h.width, 17);
    EXPECT_EQ(h.height, 31);
    EXPECT_EQ(h.channels, type == CV_8UC3 ? 3 : 1);
    EXPECT_EQ(h.bit_depth, 8);
    EXPECT_TRUE(h.has_end_marker);
  }
}

TEST(ImageHeader, ReadsProgressiveJpeg) {
  std::vector<uint8_t> bytes;
  ASSERT_TRUE(cv::imencode(".jpg", cv::Mat(40, 50, CV_8UC3, cv::Scalar(1, 2, 3)), bytes,
                           {cv::IMWRITE_JPEG_PROGRESSIVE, 1}));
  const ImageHeader h = Parse(bytes);
  EXPECT_EQ(h.error, "");
  EXPECT_EQ(h.width, 50);
  EXPECT_EQ(h.height, 40);
  EXPECT_TRUE(h.has_end_marker);
}

TEST(ImageHeader, CraftedHugePngDeclaresItsSize) {
  const ImageHeader h = Parse(CraftPng(100000, 100000));
  EXPECT_EQ(h.error, "");
  EXPECT_EQ(h.width, 100000);
  EXPECT_EQ(h.height, 100000);
  EXPECT_TRUE(h.has_end_marker);
}

TEST(ImageHeader, TruncatedFilesLackTheirEndMarker) {
  cv::Mat image(60, 80, CV_8UC3);
  cv::randu(image, 0, 256);
  for (const char* ext : {".png", ".jpg"}) {
    std::vector<uint8_t> bytes = Encode(ext, image);
    bytes.resize(bytes.size() * 3 / 4);
    const ImageHeader h = Parse(bytes);
    EXPECT_EQ(h.error, "") << ext;
    EXPECT_FALSE(h.has_end_marker) << ext;
  }
}

TEST(ImageHeader, NamesWhatIsWrong) {
  EXPECT_EQ(Parse({}).error, "empty file");
  EXPECT_EQ(ParseImageHeader(nullptr, 0).error, "empty file");
  EXPECT_EQ(Parse({'G', 'I', 'F', '8', '9', 'a', 0, 0}).error, "neither a PNG nor a JPEG file");
  std::vector<uint8_t> png = CraftPng(10, 10);
  png.resize(20);
  EXPECT_NE(Parse(png).error.find("IHDR"), std::string::npos) << Parse(png).error;
  std::vector<uint8_t> zero = CraftPng(0, 10);
  EXPECT_NE(Parse(zero).error.find("invalid size"), std::string::npos);
  // A JPEG whose header segments are garbage after SOI.
  std::vector<uint8_t> jpeg = Encode(".jpg", cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(50)));
  for (size_t i = 3; i < 40; ++i) jpeg[i] = 0x55;
  EXPECT_NE(Parse(jpeg).error.find("JPEG"), std::string::npos);
  // A JPEG cut inside its header.
  std::vector<uint8_t> short_jpeg = Encode(".jpg", cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(50)));
  short_jpeg.resize(30);
  EXPECT_NE(Parse(short_jpeg).error.find("truncated"), std::string::npos) << Parse(short_jpeg).error;
}

TEST(ImageHeader, EveryPrefixAndRandomDamageIsHandled) {
  // Never reads out of bounds (checked under ASan) and never claims a size
  // it did not parse.
  cv::Mat image(9, 11, CV_8UC3);
  cv::randu(image, 0, 256);
  std::mt19937 rng(42);
  for (const char* ext : {".png", ".jpg"}) {
    const std::vector<uint8_t> whole = Encode(ext, image);
    for (size_t n = 0; n <= whole.size(); ++n) {
      const std::vector<uint8_t> prefix(whole.begin(), whole.begin() + static_cast<long>(n));
      const ImageHeader h = Parse(prefix);
      if (h.error.empty()) {
        EXPECT_EQ(h.width, 11) << ext << " prefix " << n;
        EXPECT_EQ(h.height, 9) << ext << " prefix " << n;
      }
    }
    for (int trial = 0; trial < 300; ++trial) {
      std::vector<uint8_t> damaged = whole;
      std::uniform_int_distribution<size_t> at(0, damaged.size() - 1);
      for (int k = 0; k < 4; ++k) damaged[at(rng)] = static_cast<uint8_t>(rng());
      const ImageHeader h = Parse(damaged);
      if (h.error.empty()) {
        EXPECT_GT(h.width, 0);
        EXPECT_GT(h.height, 0);
      }
    }
  }
}

}  // namespace
}  // namespace raven
