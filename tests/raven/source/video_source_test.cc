// Video files read in lock step: real MJPG files written with
// cv::VideoWriter, and scripted grabbers for what real files cannot be
// made to do on demand (drifting positions, undecodable grabbed frames).
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/videoio.hpp>

#include "../testing/temp_dir.h"
#include "raven/source/frame_grabber.h"
#include "raven/source/stereo_source.h"

namespace raven {
namespace {

namespace fs = std::filesystem;
using raven::testing::TempDir;
using ::testing::AllOf;
using ::testing::HasSubstr;

// Frame k of a test video is uniform with this brightness: far enough apart
// that MJPG's loss cannot blur one frame number into the next.
int Brightness(int k) { return 10 + 20 * k; }

// Writes frames uniform in one channel (0 blue for left, 1 green for right).
void WriteVideo(const fs::path& path, int frames, cv::Size size, int channel) {
  cv::VideoWriter writer(path.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0, size);
  if (!writer.isOpened()) GTEST_SKIP() << "no MJPG video writer available in this OpenCV build";
  for (int k = 0; k < frames; ++k) {
    cv::Scalar color(0, 0, 0);
    color[channel] = Brightness(k);
    writer.write(cv::Mat(size, CV_8UC3, color));
  }
}

int FrameNumber(const cv::Mat& image, int channel) {
  const int value = image.at<cv::Vec3b>(image.rows / 2, image.cols / 2)[channel];
  return (value - 10 + 10) / 20;  // nearest k of Brightness(k)
}

TEST(VideoPairSource, ReadsTwoFilesInLockStep) {
  TempDir dir;
  const fs::path left = dir.path() / "left.avi", right = dir.path() / "right.avi";
  WriteVideo(left, 8, {64, 48}, 0);
  WriteVideo(right, 8, {64, 48}, 1);
  if (::testing::Test::IsSkipped()) return;
  auto source = OpenStereoSource(left.string(), right.string(), {});
  EXPECT_EQ(source->FrameCount(), 8);
  EXPECT_FALSE(source->IsLive());
  EXPECT_THAT(source->Describe(), HasSubstr("left.avi"));
  StereoFrame frame;
  for (int k = 0; k < 8; ++k) {
    const ReadResult r = source->Read(frame);
    ASSERT_EQ(r.status, ReadStatus::kOk) << k << ": " << r.reason;
    EXPECT_EQ(r.index, k);
    EXPECT_EQ(frame.index, k);
    EXPECT_EQ(frame.left.type(), CV_8UC3);
    EXPECT_EQ(frame.left.size(), cv::Size(64, 48));
    EXPECT_EQ(FrameNumber(frame.left, 0), k);
    EXPECT_EQ(FrameNumber(frame.right, 1), k);
    EXPECT_EQ(frame.left_name, "left.avi#" + std::to_string(k));
    EXPECT_EQ(frame.right_name, "right.avi#" + std::to_string(k));
    EXPECT_EQ(frame.left_gray.type(), CV_8UC1);
    EXPECT_NEAR(frame.left_gray.at<uint8_t>(24, 32), Brightness(k) / 3.0, 3);
  }
  const ReadResult end = source->Read(frame);
  EXPECT_EQ(end.status, ReadStatus::kEnd);
  EXPECT_EQ(end.reason, "");  // both ended together: a normal end
  EXPECT_EQ(source->Stats().frames_read, 8);
}

TEST(VideoPairSource, TheShorterFileEndsTheStreamWithAReason) {
  TempDir dir;
  const fs::path left = dir.path() / "left.avi", right = dir.path() / "right.avi";
  WriteVideo(left, 5, {32, 24}, 0);
  WriteVideo(right, 3, {32, 24}, 1);
  if (::testing::Test::IsSkipped()) return;
  auto source = OpenStereoSource(left.string(), right.string(), {});
  EXPECT_EQ(source->FrameCount(), 3);
  StereoFrame frame;
  for (int k = 0; k < 3; ++k) ASSERT_EQ(source->Read(frame).status, ReadStatus::kOk);
  const ReadResult end = source->Read(frame);
  EXPECT_EQ(end.status, ReadStatus::kEnd);
  EXPECT_THAT(end.reason, AllOf(HasSubstr(right.string() + " ended after 3 frames"),
                                HasSubstr(left.string() + " has more")));
  EXPECT_EQ(source->Read(frame).status, ReadStatus::kEnd);
}

TEST(VideoPairSource, FramesOfDifferentSizesAreSkipped) {
  TempDir dir;
  const fs::path left = dir.path() / "left.avi", right = dir.path() / "right.avi";
  WriteVideo(left, 2, {64, 48}, 0);
  WriteVideo(right, 2, {32, 24}, 1);
  if (::testing::Test::IsSkipped()) return;
  auto source = OpenStereoSource(left.string(), right.string(), {});
  StereoFrame frame;
  for (int k = 0; k < 2; ++k) {
    const ReadResult r = source->Read(frame);
    EXPECT_EQ(r.status, ReadStatus::kSkipped);
    EXPECT_THAT(r.reason, AllOf(HasSubstr("left.avi#" + std::to_string(k) + " is 64x48"),
                                HasSubstr("right.avi#" + std::to_string(k) + " is 32x24")));
  }
  EXPECT_EQ(source->Read(frame).status, ReadStatus::kEnd);
  EXPECT_EQ(source->Stats().frames_skipped, 2);
}

// A scripted video file: frame k is uniform with Brightness(k); Position()
// and FrameCount() as a backend would report them.
class ScriptedVideo : public FrameGrabber {
 public:
  ScriptedVideo(std::string name, int frames) : name_(std::move(name)), frames_(frames) {}

  bool Grab() override {
    while (!drop_before_.empty() && drop_before_.front() == position_) {
      drop_before_.pop_front();
      ++position_;  // the backend silently skips an undecodable frame
    }
    if (position_ >= frames_ - truncated_) return false;
    current_ = position_++;
    return true;
  }
  bool Retrieve(cv::Mat& image) override {
    if (current_ == undecodable_) return false;
    image.create(12, 16, CV_8UC3);
    image.setTo(cv::Scalar::all(Brightness(current_)));
    return true;
  }
  std::optional<int64_t> Position() const override { return position_; }
  std::optional<int64_t> FrameCount() const override { return frames_; }
  std::string Name() const override { return name_; }

  std::deque<int> drop_before_;  // frames the backend skips internally
  int undecodable_ = -1;          // frame whose Retrieve() fails
  int truncated_ = 0;             // last frames that cannot be grabbed

 private:
  std::string name_;
  int frames_;
  int position_ = 0;
  int current_ = -1;
};

TEST(VideoPairSource, AGrabbedButUndecodableFrameIsSkippedAndStepIsKept) {
  auto left = std::make_unique<ScriptedVideo>("l.avi", 4);
  auto right = std::make_unique<ScriptedVideo>("r.avi", 4);
  right->undecodable_ = 1;
  auto source = MakeVideoPairSource(std::move(left), std::move(right), {});
  StereoFrame frame;
  EXPECT_EQ(source->Read(frame).status, ReadStatus::kOk);
  const ReadResult r = source->Read(frame);
  EXPECT_EQ(r.status, ReadStatus::kSkipped);
  EXPECT_THAT(r.reason, HasSubstr("r.avi#1: frame could not be decoded"));
  for (int k = 2; k < 4; ++k) {
    ASSERT_EQ(source->Read(frame).status, ReadStatus::kOk);
    EXPECT_EQ(FrameNumber(frame.left, 0), k);
    EXPECT_EQ(FrameNumber(frame.right, 0), k);
  }
  EXPECT_EQ(source->Read(frame).status, ReadStatus::kEnd);
}

TEST(VideoPairSource, LostLockStepEndsTheStreamRatherThanMisPairing) {
  auto left = std::make_unique<ScriptedVideo>("l.avi", 6);
  auto right = std::make_unique<ScriptedVideo>("r.avi", 6);
  left->drop_before_ = {2};  // left silently jumps from frame 1 to 3
  auto source = MakeVideoPairSource(std::move(left), std::move(right), {});
  StereoFrame frame;
  for (int k = 0; k < 2; ++k) ASSERT_EQ(source->Read(frame).status, ReadStatus::kOk);
  const ReadResult r = source->Read(frame);
  EXPECT_EQ(r.status, ReadStatus::kEnd);
  EXPECT_THAT(r.reason, AllOf(HasSubstr("lost lock step at pair 2"), HasSubstr("l.avi is at frame 4"),
                              HasSubstr("r.avi at frame 3")));
  EXPECT_EQ(source->Read(frame).status, ReadStatus::kEnd);
}

TEST(VideoPairSource, AStopBeforeTheDeclaredCountIsReported) {
  auto left = std::make_unique<ScriptedVideo>("l.avi", 6);
  auto right = std::make_unique<ScriptedVideo>("r.avi", 6);
  left->truncated_ = 3;  // declares 6, only 3 can be read
  right->truncated_ = 3;
  auto source = MakeVideoPairSource(std::move(left), std::move(right), {});
  StereoFrame frame;
  for (int k = 0; k < 3; ++k) ASSERT_EQ(source->Read(frame).status, ReadStatus::kOk);
  const ReadResult r = source->Read(frame);
  EXPECT_EQ(r.status, ReadStatus::kEnd);
  EXPECT_THAT(r.reason, AllOf(HasSubstr("l.avi: frame 3 could not be read although the file "
                                        "declares 6 frames"),
                              HasSubstr("r.avi: frame 3")));
}

TEST(VideoPairSource, RefusesNullGrabbers) {
  EXPECT_THROW(MakeVideoPairSource(nullptr, std::make_unique<ScriptedVideo>("r", 1), {}),
               std::invalid_argument);
}

}  // namespace
}  // namespace raven
