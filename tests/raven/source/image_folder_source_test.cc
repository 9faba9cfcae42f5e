#include "raven/source/image_folder_source.h"

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "../testing/temp_dir.h"
#include "raven/source/stereo_source.h"
#include "raven/core/supplementary_gray.h"
#include "source_test_util.h"

namespace raven {
namespace {

namespace fs = std::filesystem;
using raven::testing::CraftPng;
using raven::testing::ReadBytes;
using raven::testing::TempDir;
using raven::testing::WriteBytes;
using raven::testing::WriteImage;
using ::testing::AllOf;
using ::testing::HasSubstr;

constexpr int kWidth = 24, kHeight = 16;

// Left images carry their number in blue, right images in green, so that a
// pair read back shows whether it was formed from the right two files.
cv::Mat LeftImage(int number, cv::Size size = {kWidth, kHeight}) {
  return cv::Mat(size, CV_8UC3, cv::Scalar(number, 10, 20));
}
cv::Mat RightImage(int number, cv::Size size = {kWidth, kHeight}) {
  return cv::Mat(size, CV_8UC3, cv::Scalar(30, number, 40));
}

struct Folders {
  TempDir root;
  fs::path left = root.path() / "left";
  fs::path right = root.path() / "right";
  Folders() {
    fs::create_directories(left);
    fs::create_directories(right);
  }
};

std::string Name(int number, const char* ext = ".png") {
  char text[16];
  std::snprintf(text, sizeof(text), "%06d", number);
  return text + std::string(ext);
}

// Reads every result of a source (bounded, in case Read() never ends).
struct Reading {
  std::vector<ReadResult> results;
  std::vector<StereoFrame> frames;  // clones of the kOk frames, in order
};

Reading ReadAll(StereoSource& source) {
  Reading reading;
  StereoFrame frame;
  for (int i = 0; i < 1000; ++i) {
    ReadResult r = source.Read(frame);
    if (r.status == ReadStatus::kEnd) break;
    if (r.status == ReadStatus::kOk) {
      StereoFrame copy;
      copy.index = frame.index;
      copy.left = frame.left.clone();
      copy.right = frame.right.clone();
      copy.left_gray = frame.left_gray.clone();
      copy.right_gray = frame.right_gray.clone();
      copy.left_name = frame.left_name;
      copy.right_name = frame.right_name;
      reading.frames.push_back(copy);
    }
    reading.results.push_back(std::move(r));
  }
  return reading;
}

TEST(ImageFolderSource, PairsByNameAndNeverWithANeighbour) {
  Folders f;
  for (int n : {0, 1, 2, 4}) WriteImage(f.left / Name(n), LeftImage(n));
  for (int n : {0, 2, 3, 4}) WriteImage(f.right / Name(n), RightImage(n));
  WriteBytes(f.left / "notes.txt", {'h', 'i'});  // not an image: ignored
  auto source = OpenImageFolderPair(f.left.string(), f.right.string(), {});
  EXPECT_EQ(source->FrameCount(), 5);
  EXPECT_FALSE(source->IsLive());
  EXPECT_THAT(source->Describe(), HasSubstr("5 names"));

  const Reading reading = ReadAll(*source);
  ASSERT_EQ(reading.results.size(), 5u);
  const ReadStatus expected[] = {ReadStatus::kOk, ReadStatus::kSkipped, ReadStatus::kOk,
                                 ReadStatus::kSkipped, ReadStatus::kOk};
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(reading.results[i].status, expected[i]) << i << ": " << reading.results[i].reason;
    EXPECT_EQ(reading.results[i].index, i);
  }
  // 000001 exists only on the left, 000003 only on the right.
  EXPECT_THAT(reading.results[1].reason,
              AllOf(HasSubstr((f.left / "000001.png").string()), HasSubstr("no partner")));
  EXPECT_THAT(reading.results[3].reason,
              AllOf(HasSubstr((f.right / "000003.png").string()), HasSubstr("no partner")));
  // Every pair read is made of the two files with the same number.
  ASSERT_EQ(reading.frames.size(), 3u);
  const int numbers[] = {0, 2, 4};
  for (size_t k = 0; k < 3; ++k) {
    const StereoFrame& frame = reading.frames[k];
    EXPECT_EQ(frame.left.type(), CV_8UC3);
    EXPECT_EQ(frame.left.at<cv::Vec3b>(0, 0)[0], numbers[k]);
    EXPECT_EQ(frame.right.at<cv::Vec3b>(0, 0)[1], numbers[k]);
    EXPECT_EQ(frame.left_name, Name(numbers[k]));
    EXPECT_EQ(frame.right_name, Name(numbers[k]));
  }
  EXPECT_EQ(source->Stats().frames_read, 3);
  EXPECT_EQ(source->Stats().frames_skipped, 2);
  // The end is sticky.
  StereoFrame frame;
  EXPECT_EQ(source->Read(frame).status, ReadStatus::kEnd);
  EXPECT_EQ(source->Read(frame).status, ReadStatus::kEnd);
}

TEST(ImageFolderSource, FormsTheSupplementaryGrayscaleImages) {
  Folders f;
  cv::Mat left(kHeight, kWidth, CV_8UC3), right(kHeight, kWidth, CV_8UC3);
  cv::randu(left, 0, 256);
  cv::randu(right, 0, 256);
  WriteImage(f.left / Name(0), left);
  WriteImage(f.right / Name(0), right);
  auto source = OpenImageFolderPair(f.left.string(), f.right.string(), {});
  StereoFrame frame;
  ASSERT_EQ(source->Read(frame).status, ReadStatus::kOk);
  cv::Mat expected_left, expected_right;
  SupplementaryGrayReference(left, expected_left);
  SupplementaryGrayReference(right, expected_right);
  EXPECT_EQ(cv::norm(frame.left, left, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(frame.left_gray, expected_left, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(frame.right_gray, expected_right, cv::NORM_INF), 0);
}

TEST(ImageFolderSource, AcceptsJpegAndAnyExtensionCase) {
  Folders f;
  WriteImage(f.left / "a.PNG", LeftImage(5));
  WriteImage(f.right / "a.jpg", RightImage(5));
  WriteImage(f.left / "b.JpEg", LeftImage(6));
  WriteImage(f.right / "b.jpeg", RightImage(6));
  auto source = OpenImageFolderPair(f.left.string(), f.right.string(), {});
  const Reading reading = ReadAll(*source);
  ASSERT_EQ(reading.frames.size(), 2u) << (reading.results.empty() ? "" : reading.results[0].reason);
  EXPECT_EQ(reading.frames[0].left_name, "a.PNG");
  EXPECT_EQ(reading.frames[0].right_name, "a.jpg");
  EXPECT_NEAR(reading.frames[0].right.at<cv::Vec3b>(8, 8)[1], 5, 3);  // lossy
  EXPECT_NEAR(reading.frames[1].left.at<cv::Vec3b>(8, 8)[0], 6, 3);
}

TEST(ImageFolderSource, TwoFilesOfOneNameAreAmbiguous) {
  Folders f;
  WriteImage(f.left / "000000.png", LeftImage(0));
  WriteImage(f.left / "000000.jpg", LeftImage(0));
  WriteImage(f.right / "000000.png", RightImage(0));
  auto source = OpenImageFolderPair(f.left.string(), f.right.string(), {});
  StereoFrame frame;
  const ReadResult r = source->Read(frame);
  EXPECT_EQ(r.status, ReadStatus::kSkipped);
  EXPECT_THAT(r.reason, AllOf(HasSubstr("000000.jpg"), HasSubstr("000000.png"), HasSubstr("ambiguous")));
}

TEST(ImageFolderSource, TruncatedPngIsSkippedWithItsName) {
  Folders f;
  cv::Mat noisy(kHeight * 4, kWidth * 4, CV_8UC3);
  cv::randu(noisy, 0, 256);
  for (int n = 0; n < 3; ++n) {
    WriteImage(f.left / Name(n), n == 1 ? noisy : LeftImage(n, noisy.size()));
    WriteImage(f.right / Name(n), RightImage(n, noisy.size()));
  }
  std::vector<uint8_t> bytes = ReadBytes(f.left / Name(1));
  bytes.resize(bytes.size() / 2);
  WriteBytes(f.left / Name(1), bytes);
  auto source = OpenImageFolderPair(f.left.string(), f.right.string(), {});
  const Reading reading = ReadAll(*source);
  ASSERT_EQ(reading.results.size(), 3u);
  EXPECT_EQ(reading.results[1].status, ReadStatus::kSkipped);
  EXPECT_THAT(reading.results[1].reason,
              AllOf(HasSubstr((f.left / Name(1)).string()), HasSubstr("truncated PNG")));
  // The stream goes on, correctly paired.
  EXPECT_EQ(reading.results[2].status, ReadStatus::kOk);
  ASSERT_EQ(reading.frames.size(), 2u);
  EXPECT_EQ(reading.frames[1].left.at<cv::Vec3b>(0, 0)[0], 2);
}

TEST(ImageFolderSource, PngWithIntactEndButCorruptDataIsSkipped) {
  Folders f;
  cv::Mat noisy(kHeight * 4, kWidth * 4, CV_8UC3);
  cv::randu(noisy, 0, 256);
  WriteImage(f.left / Name(0), noisy);
  WriteImage(f.right / Name(0), noisy);
  // Cut the middle out of the compressed data, keeping header and IEND.
  std::vector<uint8_t> bytes = ReadBytes(f.right / Name(0));
  bytes.erase(bytes.begin() + 100, bytes.end() - 100);
  WriteBytes(f.right / Name(0), bytes);
  auto source = OpenImageFolderPair(f.left.string(), f.right.string(), {});
  StereoFrame frame;
  const ReadResult r = source->Read(frame);
  EXPECT_EQ(r.status, ReadStatus::kSkipped);
  EXPECT_THAT(r.reason, AllOf(HasSubstr((f.right / Name(0)).string()), HasSubstr("corrupt PNG")));
}

TEST(ImageFolderSource, CorruptAndTruncatedJpegAreSkippedWithTheirNames) {
  Folders f;
  cv::Mat noisy(kHeight * 4, kWidth * 4, CV_8UC3);
  cv::randu(noisy, 0, 256);
  for (int n = 0; n < 3; ++n) {
    // Noise makes the entropy-coded data long: the cut below falls into it.
    WriteImage(f.left / Name(n, ".jpg"), noisy);
    WriteImage(f.right / Name(n, ".jpg"), noisy);
  }
  // 000000: header segments overwritten with garbage.
  std::vector<uint8_t> corrupt = ReadBytes(f.right / Name(0, ".jpg"));
  for (size_t i = 4; i < 120 && i < corrupt.size(); ++i) corrupt[i] = 0x5A;
  WriteBytes(f.right / Name(0, ".jpg"), corrupt);
  // 000001: cut short (libjpeg alone would pad it with grey and succeed).
  std::vector<uint8_t> cut = ReadBytes(f.left / Name(1, ".jpg"));
  cut.resize(cut.size() - 400);
  WriteBytes(f.left / Name(1, ".jpg"), cut);
  // 000002: not a JPEG at all despite its name.
  WriteBytes(f.left / Name(2, ".jpg"), {'n', 'o', 't', ' ', 'j', 'p', 'g'});

  auto source = OpenImageFolderPair(f.left.string(), f.right.string(), {});
  const Reading reading = ReadAll(*source);
  ASSERT_EQ(reading.results.size(), 3u);
  for (const ReadResult& r : reading.results) EXPECT_EQ(r.status, ReadStatus::kSkipped) << r.reason;
  EXPECT_THAT(reading.results[0].reason, AllOf(HasSubstr((f.right / Name(0, ".jpg")).string()),
                                               HasSubstr("JPEG")));
  EXPECT_THAT(reading.results[1].reason, AllOf(HasSubstr((f.left / Name(1, ".jpg")).string()),
                                               HasSubstr("truncated JPEG")));
  EXPECT_THAT(reading.results[2].reason, AllOf(HasSubstr((f.left / Name(2, ".jpg")).string()),
                                               HasSubstr("neither a PNG nor a JPEG")));
}

TEST(ImageFolderSource, SizeMismatchIsSkippedNamingBothSizes) {
  Folders f;
  WriteImage(f.left / Name(0), LeftImage(0, {24, 16}));
  WriteImage(f.right / Name(0), RightImage(0, {12, 8}));
  WriteImage(f.left / Name(1), LeftImage(1));
  WriteImage(f.right / Name(1), RightImage(1));
  auto source = OpenImageFolderPair(f.left.string(), f.right.string(), {});
  const Reading reading = ReadAll(*source);
  ASSERT_EQ(reading.results.size(), 2u);
  EXPECT_EQ(reading.results[0].status, ReadStatus::kSkipped);
  EXPECT_THAT(reading.results[0].reason,
              AllOf(HasSubstr("24x16"), HasSubstr("12x8"), HasSubstr((f.left / Name(0)).string()),
                    HasSubstr((f.right / Name(0)).string())));
  EXPECT_EQ(reading.results[1].status, ReadStatus::kOk);
}

TEST(ImageFolderSource, FramesOfAnotherSizeThanTheRigAreSkipped) {
  Folders f;
  WriteImage(f.left / Name(0), LeftImage(0));
  WriteImage(f.right / Name(0), RightImage(0));
  SourceOptions options;
  options.expected_size = cv::Size(160, 120);
  auto source = OpenImageFolderPair(f.left.string(), f.right.string(), options);
  StereoFrame frame;
  const ReadResult r = source->Read(frame);
  EXPECT_EQ(r.status, ReadStatus::kSkipped);
  EXPECT_THAT(r.reason, AllOf(HasSubstr("24x16"), HasSubstr("rig expects 160x120")));
}

TEST(ImageFolderSource, GrayscaleSixteenBitAndAlphaInputsBecomeEightBitBgr) {
  Folders f;
  // Pair 0: greyscale left, BGRA right.
  WriteImage(f.left / Name(0), cv::Mat(kHeight, kWidth, CV_8UC1, cv::Scalar(77)));
  WriteImage(f.right / Name(0), cv::Mat(kHeight, kWidth, CV_8UC4, cv::Scalar(11, 22, 33, 128)));
  // Pair 1: 16-bit colour left (high byte kept), 16-bit grey right.
  WriteImage(f.left / Name(1),
             cv::Mat(kHeight, kWidth, CV_16UC3, cv::Scalar(257 * 10, 257 * 20 + 200, 257 * 30)));
  WriteImage(f.right / Name(1), cv::Mat(kHeight, kWidth, CV_16UC1, cv::Scalar(257 * 99)));
  // Pair 2: greyscale JPEG on both sides.
  WriteImage(f.left / Name(2, ".jpg"), cv::Mat(kHeight, kWidth, CV_8UC1, cv::Scalar(140)));
  WriteImage(f.right / Name(2, ".jpg"), cv::Mat(kHeight, kWidth, CV_8UC1, cv::Scalar(60)));
  auto source = OpenImageFolderPair(f.left.string(), f.right.string(), {});
  const Reading reading = ReadAll(*source);
  ASSERT_EQ(reading.frames.size(), 3u);
  for (const StereoFrame& frame : reading.frames) {
    EXPECT_EQ(frame.left.type(), CV_8UC3);
    EXPECT_EQ(frame.right.type(), CV_8UC3);
    EXPECT_EQ(frame.left_gray.type(), CV_8UC1);
    EXPECT_EQ(frame.left.size(), cv::Size(kWidth, kHeight));
  }
  EXPECT_EQ(reading.frames[0].left.at<cv::Vec3b>(3, 3), cv::Vec3b(77, 77, 77));
  EXPECT_EQ(reading.frames[0].right.at<cv::Vec3b>(3, 3), cv::Vec3b(11, 22, 33));
  EXPECT_EQ(reading.frames[0].right_gray.at<uint8_t>(3, 3), 22);
  EXPECT_EQ(reading.frames[1].left.at<cv::Vec3b>(3, 3), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(reading.frames[1].right.at<cv::Vec3b>(3, 3), cv::Vec3b(99, 99, 99));
  EXPECT_NEAR(reading.frames[2].left.at<cv::Vec3b>(3, 3)[2], 140, 2);
  EXPECT_NEAR(reading.frames[2].right_gray.at<uint8_t>(3, 3), 60, 2);
}

TEST(ImageFolderSource, HugeDeclaredSizesAreRefusedBeforeDecoding) {
  Folders f;
  // 100000 x 100000: over the side limit (and OpenCV's own pixel limit).
  WriteBytes(f.left / Name(0), CraftPng(100000, 100000));
  WriteImage(f.right / Name(0), RightImage(0));
  // 20000 x 100: over max_image_side 16384, under the pixel limit; OpenCV
  // alone would allocate and try to decode it.
  WriteImage(f.left / Name(1), LeftImage(1));
  WriteBytes(f.right / Name(1), CraftPng(20000, 100));
  // 10000 x 10000: each side allowed, 10^8 pixels over max_image_pixels.
  WriteBytes(f.left / Name(2), CraftPng(10000, 10000));
  WriteImage(f.right / Name(2), RightImage(2));
  auto source = OpenImageFolderPair(f.left.string(), f.right.string(), {});
  const Reading reading = ReadAll(*source);
  ASSERT_EQ(reading.results.size(), 3u);
  for (const ReadResult& r : reading.results) {
    EXPECT_EQ(r.status, ReadStatus::kSkipped);
    EXPECT_THAT(r.reason, HasSubstr("refused before decoding"));
  }
  EXPECT_THAT(reading.results[0].reason,
              AllOf(HasSubstr((f.left / Name(0)).string()), HasSubstr("100000x100000"),
                    HasSubstr("max_image_side 16384")));
  EXPECT_THAT(reading.results[1].reason,
              AllOf(HasSubstr((f.right / Name(1)).string()), HasSubstr("20000x100")));
  EXPECT_THAT(reading.results[2].reason, HasSubstr("max_image_pixels"));
}

TEST(ImageFolderSource, FilesOverTheByteLimitAreNotRead) {
  Folders f;
  WriteImage(f.left / Name(0), LeftImage(0));
  WriteImage(f.right / Name(0), RightImage(0));
  SourceOptions options;
  options.max_file_bytes = 10;
  auto source = OpenImageFolderPair(f.left.string(), f.right.string(), options);
  StereoFrame frame;
  const ReadResult r = source->Read(frame);
  EXPECT_EQ(r.status, ReadStatus::kSkipped);
  EXPECT_THAT(r.reason, HasSubstr("over max_file_bytes 10"));
}

TEST(ImageFolderSource, ReusesFrameBuffersOnceSizesAreStable) {
  Folders f;
  for (int n = 0; n < 3; ++n) {
    WriteImage(f.left / Name(n), LeftImage(n));
    WriteImage(f.right / Name(n), RightImage(n));
  }
  auto source = OpenImageFolderPair(f.left.string(), f.right.string(), {});
  StereoFrame frame;
  ASSERT_EQ(source->Read(frame).status, ReadStatus::kOk);
  const uint8_t* buffers[] = {frame.left.data, frame.right.data, frame.left_gray.data,
                              frame.right_gray.data};
  for (int n = 1; n < 3; ++n) {
    ASSERT_EQ(source->Read(frame).status, ReadStatus::kOk);
    EXPECT_EQ(frame.left.data, buffers[0]);
    EXPECT_EQ(frame.right.data, buffers[1]);
    EXPECT_EQ(frame.left_gray.data, buffers[2]);
    EXPECT_EQ(frame.right_gray.data, buffers[3]);
    EXPECT_EQ(frame.left.at<cv::Vec3b>(0, 0)[0], n);
  }
}

TEST(ImageFolderSource, MissingOrEmptyFoldersThrowNamingThem) {
  Folders f;
  WriteImage(f.left / Name(0), LeftImage(0));
  const std::string missing = (f.root.path() / "nope").string();
  try {
    OpenImageFolderPair(f.left.string(), missing, {});
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr(missing), HasSubstr("does not exist")));
  }
  try {
    OpenImageFolderPair(f.left.string(), f.right.string(), {});  // right/ is empty
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr(f.right.string()), HasSubstr("no .png")));
  }
  try {
    OpenImageFolderPair((f.left / Name(0)).string(), f.left.string(), {});
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("is not a folder"));
  }
}

}  // namespace
}  // namespace raven
