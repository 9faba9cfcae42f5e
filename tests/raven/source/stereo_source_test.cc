#include "raven/source/stereo_source.h"

#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "../testing/temp_dir.h"
#include "source_test_util.h"

namespace raven {
namespace {

namespace fs = std::filesystem;
using raven::testing::TempDir;
using raven::testing::WriteBytes;
using raven::testing::WriteImage;
using ::testing::AllOf;
using ::testing::HasSubstr;

TEST(SourceOptions, DefaultsAreValidAndFollowTheThesis) {
  const SourceOptions options;
  EXPECT_EQ(options.Check(), "");
  EXPECT_EQ(options.grab_timeout_ms, 100);  // the capture board's timeout (3.3)
  EXPECT_EQ(options.max_grab_retries, 3);
}

TEST(SourceOptions, CheckNamesTheBadField) {
  const struct {
    void (*set)(SourceOptions&);
    const char* field;
  } cases[] = {
      {[](SourceOptions& o) { o.grab_timeout_ms = 0; }, "grab_timeout_ms"},
      {[](SourceOptions& o) { o.max_grab_retries = -1; }, "max_grab_retries"},
      {[](SourceOptions& o) { o.max_consecutive_skips = 0; }, "max_consecutive_skips"},
      {[](SourceOptions& o) { o.max_image_side = 0; }, "max_image_side"},
      {[](SourceOptions& o) { o.max_image_pixels = 0; }, "max_image_pixels"},
      {[](SourceOptions& o) { o.max_file_bytes = int64_t{1} << 40; }, "max_file_bytes"},
      {[](SourceOptions& o) { o.expected_size = cv::Size(0, 10); }, "expected_size.width"},
      {[](SourceOptions& o) { o.expected_size = cv::Size(10, 20000); }, "expected_size.height"},
      {[](SourceOptions& o) { o.camera_width = 640; }, "camera_width, camera_height"},
      {[](SourceOptions& o) { o.camera_width = 640, o.camera_height = -1; }, "camera_height"},
      {[](SourceOptions& o) { o.camera_fps = 0.0; }, "camera_fps"},
      // 5 fps = 200 ms between frames: every grab would time out at 100 ms.
      {[](SourceOptions& o) { o.camera_fps = 5.0; }, "grab_timeout_ms 100"},
  };
  for (const auto& c : cases) {
    SourceOptions options;
    c.set(options);
    EXPECT_THAT(options.Check(), HasSubstr(c.field));
  }
  SourceOptions ok;
  ok.camera_fps = 30;
  ok.camera_width = 640;
  ok.camera_height = 480;
  EXPECT_EQ(ok.Check(), "");
}

TEST(ParseCameraSpec, AcceptsOnlyCamColonDigits) {
  EXPECT_EQ(ParseCameraSpec("cam:0"), 0);
  EXPECT_EQ(ParseCameraSpec("cam:12"), 12);
  EXPECT_EQ(ParseCameraSpec("cam:007"), 7);
  EXPECT_EQ(ParseCameraSpec("cam:999999999"), 999999999);
  EXPECT_EQ(ParseCameraSpec("left"), std::nullopt);
  EXPECT_EQ(ParseCameraSpec("camera.avi"), std::nullopt);
  EXPECT_EQ(ParseCameraSpec("ca"), std::nullopt);
  EXPECT_EQ(ParseCameraSpec(""), std::nullopt);
  for (const char* bad : {"cam:", "cam:x", "cam:-1", "cam:+1", "cam: 1", "cam:1 ", "cam:1x",
                          "cam:0x10", "cam:1.5", "cam:9999999999"}) {
    try {
      ParseCameraSpec(bad);
      ADD_FAILURE() << bad << ": expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(std::string("'") + bad + "'"));
    }
  }
}

TEST(OpenStereoSource, MissingCameraThrowsNamingItWithoutHanging) {
  // No machine running the tests has 100 cameras: the expected path. The
  // VideoCapture backends give up on a missing device quickly.
  const auto start = std::chrono::steady_clock::now();
  try {
    OpenStereoSource("cam:99", "cam:98", {});
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cam:99"));
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(20));
}

TEST(OpenStereoSource, RefusesBadSpecs) {
  TempDir dir;
  fs::create_directories(dir.path() / "left");
  WriteImage(dir.path() / "left" / "0.png", cv::Mat(4, 4, CV_8UC3, cv::Scalar::all(1)));
  WriteBytes(dir.path() / "clip.avi", {'x'});
  const std::string folder = (dir.path() / "left").string();
  const std::string file = (dir.path() / "clip.avi").string();
  const std::string missing = (dir.path() / "missing").string();

  EXPECT_THROW(OpenStereoSource("cam:1", "cam:1", {}), std::invalid_argument);
  EXPECT_THROW(OpenStereoSource("cam:x", "cam:1", {}), std::invalid_argument);
  EXPECT_THROW(OpenStereoSource("", folder, {}), std::invalid_argument);
  try {
    OpenStereoSource(folder, "cam:0", {});
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("an image folder"), HasSubstr("a camera")));
  }
  EXPECT_THROW(OpenStereoSource(folder, file, {}), std::invalid_argument);
  try {
    OpenStereoSource(folder, missing, {});
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr(missing), HasSubstr("no such file or folder")));
  }
  try {
    OpenStereoSource(file, file, {});  // exists but is no video
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr(file), HasSubstr("cannot be opened")));
  }
  SourceOptions bad;
  bad.grab_timeout_ms = -5;
  try {
    OpenStereoSource(folder, folder, bad);
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("grab_timeout_ms"));
  }
}

TEST(OpenStereoSource, OpensTwoImageFolders) {
  TempDir dir;
  for (const char* side : {"a", "b"}) {
    fs::create_directories(dir.path() / side);
    WriteImage(dir.path() / side / "0.png", cv::Mat(4, 6, CV_8UC3, cv::Scalar::all(3)));
  }
  auto source = OpenStereoSource(dir / "a", dir / "b", {});
  EXPECT_EQ(source->FrameCount(), 1);
  StereoFrame frame;
  EXPECT_EQ(source->Read(frame).status, ReadStatus::kOk);
  EXPECT_EQ(frame.left.size(), cv::Size(6, 4));
}

TEST(OpenSequenceFolder, ReadsLeftAndRightSubfolders) {
  TempDir dir;
  fs::create_directories(dir.path() / "left");
  fs::create_directories(dir.path() / "right");
  WriteBytes(dir.path() / "rig.yml", {'%', 'Y', 'A', 'M', 'L', ':', '1', '.', '0', '\n'});
  for (int n = 0; n < 3; ++n) {
    const std::string name = "00000" + std::to_string(n) + ".png";
    WriteImage(dir.path() / "left" / name, cv::Mat(8, 10, CV_8UC3, cv::Scalar(n, 0, 0)));
    WriteImage(dir.path() / "right" / name, cv::Mat(8, 10, CV_8UC3, cv::Scalar(0, n, 0)));
  }
  SourceOptions options;
  options.expected_size = cv::Size(10, 8);
  auto source = OpenSequenceFolder(dir.path().string(), options);
  EXPECT_EQ(source->FrameCount(), 3);
  EXPECT_THAT(source->Describe(), AllOf(HasSubstr("sequence folder"), HasSubstr(dir.path().string())));
  StereoFrame frame;
  for (int n = 0; n < 3; ++n) {
    const ReadResult r = source->Read(frame);
    ASSERT_EQ(r.status, ReadStatus::kOk) << r.reason;
    EXPECT_EQ(r.index, n);
    EXPECT_EQ(frame.index, n);
    EXPECT_EQ(frame.left.at<cv::Vec3b>(7, 9)[0], n);
    EXPECT_EQ(frame.right.at<cv::Vec3b>(7, 9)[1], n);
  }
  EXPECT_EQ(source->Read(frame).status, ReadStatus::kEnd);
}

TEST(OpenSequenceFolder, MissingFoldersThrowNamingThem) {
  TempDir dir;
  const std::string missing = (dir.path() / "no-such-sequence").string();
  try {
    OpenSequenceFolder(missing, {});
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr(missing), HasSubstr("does not exist")));
  }
  fs::create_directories(dir.path() / "left");
  WriteImage(dir.path() / "left" / "0.png", cv::Mat(4, 4, CV_8UC3, cv::Scalar::all(1)));
  try {
    OpenSequenceFolder(dir.path().string(), {});
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr((dir.path() / "right").string()));
  }
}

}  // namespace
}  // namespace raven
