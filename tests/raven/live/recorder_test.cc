// Recording: a CONTRACT sequence folder that the sequence reader reads back
// pixel for pixel; never over another recording.
#include "raven/live/recorder.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "../testing/temp_dir.h"
#include "raven/io/rig_file.h"
#include "raven/source/stereo_source.h"

namespace raven::live {
namespace {

Rig SmallRig() {
  Rig rig;
  rig.image_width = 32;
  rig.image_height = 24;
  rig.baseline_m = 0.5;
  rig.hfov_deg = 57;
  rig.vfov_deg = 41;
  return rig;
}

TEST(SequenceRecorder, WritesASequenceFolderThatReadsBack) {
  raven::testing::TempDir tmp;
  const std::string dir = tmp / "rec";
  std::vector<cv::Mat> lefts, rights;
  cv::RNG rng(3);
  {
    SequenceRecorder recorder({dir, 1}, SmallRig());
    for (int i = 0; i < 3; ++i) {
      cv::Mat l(24, 32, CV_8UC3), r(24, 32, CV_8UC3);
      rng.fill(l, cv::RNG::UNIFORM, 0, 256);
      rng.fill(r, cv::RNG::UNIFORM, 0, 256);
      recorder.Write(l, r);
      lefts.push_back(l);
      rights.push_back(r);
    }
    EXPECT_EQ(recorder.frames_written(), 3);
  }
  EXPECT_TRUE(std::filesystem::exists(dir + "/left/000002.png"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/right/000000.png"));
  const Rig rig = ReadRigFile(dir + "/rig.yml");
  EXPECT_EQ(rig.image_width, 32);
  SourceOptions options;
  options.expected_size = cv::Size(32, 24);
  auto source = OpenSequenceFolder(dir, options);
  ASSERT_EQ(source->FrameCount(), 3);
  StereoFrame frame;
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(source->Read(frame).status, ReadStatus::kOk);
    EXPECT_EQ(cv::norm(frame.left, lefts[i], cv::NORM_INF), 0) << i;
    EXPECT_EQ(cv::norm(frame.right, rights[i], cv::NORM_INF), 0) << i;
  }
  // No temporary files left behind.
  for (const auto& e : std::filesystem::directory_iterator(dir + "/left"))
    EXPECT_EQ(e.path().extension(), ".png") << e.path();
}

TEST(SequenceRecorder, RefusesAnExistingRecording) {
  raven::testing::TempDir tmp;
  const std::string dir = tmp / "rec";
  {
    SequenceRecorder recorder({dir, 1}, SmallRig());
    recorder.Write(cv::Mat(24, 32, CV_8UC3, cv::Scalar::all(1)), cv::Mat(24, 32, CV_8UC3, cv::Scalar::all(2)));
  }
  EXPECT_THROW(SequenceRecorder({dir, 1}, SmallRig()), std::runtime_error);
  EXPECT_THROW(SequenceRecorder({"", 1}, SmallRig()), std::invalid_argument);
  EXPECT_THROW(SequenceRecorder({tmp / "x", 12}, SmallRig()), std::invalid_argument);
}

TEST(SequenceRecorder, RejectsBadPairs) {
  raven::testing::TempDir tmp;
  SequenceRecorder recorder({tmp / "rec", 1}, SmallRig());
  EXPECT_THROW(recorder.Write(cv::Mat(24, 32, CV_8UC3), cv::Mat(24, 30, CV_8UC3)), std::invalid_argument);
  EXPECT_THROW(recorder.Write(cv::Mat(24, 32, CV_8UC1), cv::Mat(24, 32, CV_8UC1)), std::invalid_argument);
}

}  // namespace
}  // namespace raven::live
