// The camera capture discipline of thesis 3.3 without hardware: two fake
// cameras on a shared fake clock.
//
// The fake rig: both cameras expose frame n at time n * kPeriodMs (a
// synchronised pair). Grab() waits for a frame newer than the last one it
// delivered, takes kLatencyMs (or, when scripted late or failing,
// kStallMs), and delivers the newest exposure it waited for; Retrieve()
// returns an image that carries the frame number. A pair is correctly
// formed exactly when both images carry the same number: keeping a left
// frame across a failed right grab, or accepting a late frame, shows up as
// different numbers.
#include <chrono>
#include <deque>
#include <memory>
#include <string>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "raven/source/frame_grabber.h"
#include "raven/source/stereo_source.h"
#include "raven/core/supplementary_gray.h"

namespace raven {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

constexpr int kPeriodMs = 33;   // 30 fps
constexpr int kLatencyMs = 2;   // a normal grab once the frame is there
constexpr int kStallMs = 150;   // a grab that hangs past the 100 ms timeout

struct FakeClock {
  int64_t now_ms = 1000;
  SteadyClockFn Fn() {
    return [this] { return Clock::time_point(std::chrono::milliseconds(now_ms)); };
  }
};

enum class Step { kOk, kLate, kFail, kRetrieveFail };

class FakeCamera : public FrameGrabber {
 public:
  FakeCamera(std::string name, FakeClock& clock, cv::Size size = {16, 12})
      : name_(std::move(name)), clock_(clock), size_(size) {}

  bool Grab() override {
    ++grab_calls_;
    const Step step = NextStep();
    if (step == Step::kFail) {
      clock_.now_ms += kStallMs;
      return false;
    }
    // Wait for an exposure newer than the last frame delivered.
    const int64_t newest = clock_.now_ms / kPeriodMs;
    const int64_t frame = std::max(newest, last_frame_ + 1);
    clock_.now_ms = std::max(clock_.now_ms, frame * kPeriodMs);
    clock_.now_ms += step == Step::kLate ? kStallMs : kLatencyMs;
    last_frame_ = frame;
    retrieve_fails_ = step == Step::kRetrieveFail;
    return true;
  }

  bool Retrieve(cv::Mat& image) override {
    if (retrieve_fails_) return false;
    // The frame number in three bytes of the first pixel, and a pattern
    // that varies across the image for the grayscale check.
    image.create(size_, type_);
    image.setTo(cv::Scalar::all(static_cast<double>(last_frame_ % 200)));
    if (type_ == CV_8UC3) {
      image.at<cv::Vec3b>(0, 0) = cv::Vec3b(static_cast<uint8_t>(last_frame_ & 255),
                                            static_cast<uint8_t>((last_frame_ >> 8) & 255),
                                            static_cast<uint8_t>((last_frame_ >> 16) & 255));
      image.at<cv::Vec3b>(size_.height - 1, size_.width - 1) = cv::Vec3b(1, 2, 250);
    }
    return true;
  }

  std::string Name() const override { return name_; }

  std::deque<Step> script_;  // steps for the next grabs; kOk after it runs out
  int type_ = CV_8UC3;       // what Retrieve() delivers
  int grab_calls_ = 0;

 private:
  Step NextStep() {
    if (script_.empty()) return Step::kOk;
    const Step step = script_.front();
    script_.pop_front();
    return step;
  }

  std::string name_;
  FakeClock& clock_;
  cv::Size size_;
  int64_t last_frame_ = -1;
  bool retrieve_fails_ = false;
};

int64_t FrameNumberOf(const cv::Mat& image) {
  const cv::Vec3b p = image.at<cv::Vec3b>(0, 0);
  return int64_t{p[0]} | (int64_t{p[1]} << 8) | (int64_t{p[2]} << 16);
}

// A source over two fake cameras, with raw pointers kept for scripting.
struct Rig {
  FakeClock clock;
  FakeCamera* left = nullptr;
  FakeCamera* right = nullptr;
  std::unique_ptr<StereoSource> source;

  explicit Rig(SourceOptions options = {}, cv::Size right_size = {16, 12}) {
    auto l = std::make_unique<FakeCamera>("cam:0", clock);
    auto r = std::make_unique<FakeCamera>("cam:1", clock, right_size);
    left = l.get();
    right = r.get();
    source = MakeCameraPairSource(std::move(l), std::move(r), options, clock.Fn());
  }
};

// Reads one pair and checks that, when it is kOk, both images are the same
// exposure.
ReadResult ReadChecked(Rig& rig, StereoFrame& frame) {
  ReadResult r = rig.source->Read(frame);
  if (r.status == ReadStatus::kOk) {
    EXPECT_EQ(FrameNumberOf(frame.left), FrameNumberOf(frame.right))
        << "mis-paired: left " << frame.left_name << ", right " << frame.right_name;
  }
  return r;
}

TEST(CameraPairSource, GrabsMatchingPairsFrameAfterFrame) {
  Rig rig;
  EXPECT_TRUE(rig.source->IsLive());
  EXPECT_EQ(rig.source->FrameCount(), std::nullopt);
  EXPECT_EQ(rig.source->Describe(), "cameras cam:0 + cam:1");
  StereoFrame frame;
  int64_t previous = -1;
  for (int k = 0; k < 5; ++k) {
    const ReadResult r = ReadChecked(rig, frame);
    ASSERT_EQ(r.status, ReadStatus::kOk) << r.reason;
    EXPECT_EQ(r.index, k);
    EXPECT_EQ(frame.index, k);
    EXPECT_GT(FrameNumberOf(frame.left), previous);  // a new exposure each time
    previous = FrameNumberOf(frame.left);
    EXPECT_EQ(frame.left_name, "cam:0#" + std::to_string(k));
    EXPECT_EQ(frame.right_name, "cam:1#" + std::to_string(k));
    cv::Mat expected_gray;
    SupplementaryGrayReference(frame.right, expected_gray);
    EXPECT_EQ(cv::norm(frame.right_gray, expected_gray, cv::NORM_INF), 0);
  }
  EXPECT_EQ(rig.source->Stats().frames_read, 5);
  EXPECT_EQ(rig.source->Stats().grab_retries, 0);
}

TEST(CameraPairSource, LeftTimeoutThenSuccessIsRetried) {
  Rig rig;
  rig.left->script_ = {Step::kLate};
  StereoFrame frame;
  const ReadResult r = ReadChecked(rig, frame);
  ASSERT_EQ(r.status, ReadStatus::kOk) << r.reason;
  EXPECT_EQ(rig.source->Stats().grab_retries, 1);
  EXPECT_EQ(rig.left->grab_calls_, 2);
  EXPECT_EQ(rig.right->grab_calls_, 1);  // right is only grabbed after a good left
  // The late frame was thrown away: the names show grab #1, not #0.
  EXPECT_EQ(frame.left_name, "cam:0#1");
}

TEST(CameraPairSource, LeftFailureThenSuccessIsRetried) {
  Rig rig;
  rig.left->script_ = {Step::kFail, Step::kFail};
  StereoFrame frame;
  ASSERT_EQ(ReadChecked(rig, frame).status, ReadStatus::kOk);
  EXPECT_EQ(rig.source->Stats().grab_retries, 2);
  EXPECT_EQ(rig.source->Stats().frames_skipped, 0);
}

TEST(CameraPairSource, PersistentLeftTimeoutSkipsThePair) {
  Rig rig;
  rig.left->script_ = {Step::kLate, Step::kLate, Step::kLate, Step::kLate};
  StereoFrame frame;
  const ReadResult r = ReadChecked(rig, frame);
  EXPECT_EQ(r.status, ReadStatus::kSkipped);
  EXPECT_EQ(r.index, 0);
  EXPECT_THAT(r.reason, AllOf(HasSubstr("pair 0"), HasSubstr("4 attempts"),
                              HasSubstr("cam:0 grab took 150.0 ms, over grab_timeout_ms 100")));
  EXPECT_EQ(rig.source->Stats().grab_retries, 3);
  EXPECT_EQ(rig.source->Stats().frames_skipped, 1);
  EXPECT_EQ(rig.right->grab_calls_, 0);
  // The next pair is a good one.
  const ReadResult next = ReadChecked(rig, frame);
  EXPECT_EQ(next.status, ReadStatus::kOk) << next.reason;
  EXPECT_EQ(next.index, 1);
}

TEST(CameraPairSource, RightFailingOnceDiscardsTheLeftAndRegrabsBoth) {
  Rig rig;
  rig.right->script_ = {Step::kFail};
  StereoFrame frame;
  const ReadResult r = ReadChecked(rig, frame);
  ASSERT_EQ(r.status, ReadStatus::kOk) << r.reason;
  EXPECT_EQ(rig.source->Stats().left_discarded, 1);
  EXPECT_EQ(rig.source->Stats().grab_retries, 1);
  EXPECT_EQ(rig.left->grab_calls_, 2);
  EXPECT_EQ(frame.left_name, "cam:0#1");  // the first left frame was not kept
}

TEST(CameraPairSource, RightFailingAfterLeftSkipsThePairAndNeverMisPairs) {
  Rig rig;
  rig.right->script_ = {Step::kFail, Step::kLate, Step::kFail, Step::kFail};
  StereoFrame frame;
  const ReadResult r = ReadChecked(rig, frame);
  EXPECT_EQ(r.status, ReadStatus::kSkipped);
  EXPECT_THAT(r.reason, AllOf(HasSubstr("cam:1 grab failed after a good cam:0 grab"),
                              HasSubstr("left frame discarded")));
  EXPECT_EQ(rig.source->Stats().left_discarded, 4);
  // The next pairs have matching frame numbers (checked in ReadChecked).
  for (int k = 0; k < 3; ++k) {
    const ReadResult next = ReadChecked(rig, frame);
    ASSERT_EQ(next.status, ReadStatus::kOk) << next.reason;
  }
}

TEST(CameraPairSource, LateRightFrameIsNotPairedWithTheEarlierLeft) {
  Rig rig;
  rig.right->script_ = {Step::kLate};
  StereoFrame frame;
  const ReadResult r = ReadChecked(rig, frame);
  ASSERT_EQ(r.status, ReadStatus::kOk) << r.reason;
  EXPECT_EQ(rig.source->Stats().left_discarded, 1);
}

TEST(CameraPairSource, RetrieveFailureIsRetried) {
  Rig rig;
  rig.left->script_ = {Step::kRetrieveFail};
  StereoFrame frame;
  ASSERT_EQ(ReadChecked(rig, frame).status, ReadStatus::kOk);
  EXPECT_EQ(rig.source->Stats().grab_retries, 1);
}

TEST(CameraPairSource, NoRetriesMeansOneFailureSkips) {
  SourceOptions options;
  options.max_grab_retries = 0;
  Rig rig(options);
  rig.left->script_ = {Step::kFail};
  StereoFrame frame;
  const ReadResult r = ReadChecked(rig, frame);
  EXPECT_EQ(r.status, ReadStatus::kSkipped);
  EXPECT_THAT(r.reason, AllOf(HasSubstr("1 attempt;"), HasSubstr("cam:0 grab failed")));
  EXPECT_EQ(ReadChecked(rig, frame).status, ReadStatus::kOk);
}

TEST(CameraPairSource, SizeMismatchIsSkippedNamingBothSizes) {
  Rig rig({}, cv::Size(8, 6));
  StereoFrame frame;
  const ReadResult r = ReadChecked(rig, frame);
  EXPECT_EQ(r.status, ReadStatus::kSkipped);
  EXPECT_THAT(r.reason, AllOf(HasSubstr("cam:0#0 is 16x12"), HasSubstr("cam:1#0 is 8x6")));
}

TEST(CameraPairSource, FramesOfAnotherSizeThanTheRigAreSkipped) {
  SourceOptions options;
  options.expected_size = cv::Size(640, 480);
  Rig rig(options);
  StereoFrame frame;
  const ReadResult r = ReadChecked(rig, frame);
  EXPECT_EQ(r.status, ReadStatus::kSkipped);
  EXPECT_THAT(r.reason, HasSubstr("rig expects 640x480"));
}

TEST(CameraPairSource, GrayscaleCameraFramesAreConvertedToBgr) {
  Rig rig;
  rig.left->type_ = CV_8UC1;
  rig.right->type_ = CV_8UC1;
  StereoFrame frame;
  ASSERT_EQ(rig.source->Read(frame).status, ReadStatus::kOk);
  EXPECT_EQ(frame.left.type(), CV_8UC3);
  const cv::Vec3b p = frame.left.at<cv::Vec3b>(5, 5);
  EXPECT_EQ(p[0], p[1]);
  EXPECT_EQ(p[1], p[2]);
}

TEST(CameraPairSource, ALostCameraEndsTheStream) {
  SourceOptions options;
  options.max_consecutive_skips = 3;
  options.max_grab_retries = 1;
  Rig rig(options);
  rig.right->script_ = std::deque<Step>(100, Step::kFail);
  StereoFrame frame;
  for (int k = 0; k < 3; ++k) EXPECT_EQ(ReadChecked(rig, frame).status, ReadStatus::kSkipped);
  const ReadResult end = ReadChecked(rig, frame);
  EXPECT_EQ(end.status, ReadStatus::kEnd);
  EXPECT_THAT(end.reason, AllOf(HasSubstr("3 pairs in a row skipped"), HasSubstr("cam:1 grab failed")));
  EXPECT_EQ(ReadChecked(rig, frame).status, ReadStatus::kEnd);
  EXPECT_EQ(rig.source->Stats().frames_skipped, 3);
}

TEST(CameraPairSource, ReusesFrameBuffers) {
  Rig rig;
  StereoFrame frame;
  ASSERT_EQ(rig.source->Read(frame).status, ReadStatus::kOk);
  const uint8_t* left = frame.left.data;
  const uint8_t* gray = frame.right_gray.data;
  for (int k = 0; k < 3; ++k) ASSERT_EQ(rig.source->Read(frame).status, ReadStatus::kOk);
  EXPECT_EQ(frame.left.data, left);
  EXPECT_EQ(frame.right_gray.data, gray);
}

// Reopening a disconnected camera (SourceOptions::reopen_after_failed_grabs):
// the right camera's grabs fail for ever (unplugged); its factory records
// the fake time of every call, throws for the first `failed_reopens` calls
// (the device has not re-enumerated yet; < 0: never comes back) and then
// opens a fresh camera (`mute_after_reopen`: one that fails too).
struct ReopenRig {
  // Counts the right cameras alive, to see the lost one released before
  // the next is opened.
  class CountedCamera : public FakeCamera {
   public:
    CountedCamera(FakeClock& clock, int& alive) : FakeCamera("cam:1", clock), alive_(alive) {
      ++alive_;
    }
    ~CountedCamera() override { --alive_; }

   private:
    int& alive_;
  };

  FakeClock clock;
  FakeCamera* left = nullptr;
  int right_alive = 0;
  int failed_reopens = 0;
  bool mute_after_reopen = false;
  std::vector<int64_t> reopen_ms;  // fake time of each factory call
  std::vector<std::string> notices;
  std::unique_ptr<StereoSource> source;

  explicit ReopenRig(SourceOptions options = {}) {
    auto l = std::make_unique<FakeCamera>("cam:0", clock);
    auto r = std::make_unique<CountedCamera>(clock, right_alive);
    left = l.get();
    r->script_ = std::deque<Step>(1000, Step::kFail);
    CameraReopen reopen;
    reopen.right = [this]() -> std::unique_ptr<FrameGrabber> {
      EXPECT_EQ(right_alive, 0) << "the lost camera is released before it is opened again";
      reopen_ms.push_back(clock.now_ms);
      const int calls = static_cast<int>(reopen_ms.size());
      if (failed_reopens < 0 || calls <= failed_reopens)
        throw std::runtime_error("cam:1: camera cannot be opened (no such device, or busy)");
      auto fresh = std::make_unique<CountedCamera>(clock, right_alive);
      if (mute_after_reopen) fresh->script_ = std::deque<Step>(1000, Step::kFail);
      return fresh;
    };
    reopen.sleep = [this](std::chrono::steady_clock::duration d) {
      clock.now_ms += std::chrono::duration_cast<std::chrono::milliseconds>(d).count();
    };
    source = MakeCameraPairSource(std::move(l), std::move(r), options, clock.Fn(), std::move(reopen));
  }

  ReadResult Read(StereoFrame& frame) {
    ReadResult r = source->Read(frame);
    if (r.status == ReadStatus::kOk) {
      EXPECT_EQ(FrameNumberOf(frame.left), FrameNumberOf(frame.right))
          << "mis-paired: left " << frame.left_name << ", right " << frame.right_name;
    }
    for (std::string& n : source->TakeNotices()) notices.push_back(std::move(n));
    return r;
  }
};

std::vector<int64_t> Gaps(const std::vector<int64_t>& times) {
  std::vector<int64_t> gaps;
  for (size_t i = 1; i < times.size(); ++i) gaps.push_back(times[i] - times[i - 1]);
  return gaps;
}

TEST(CameraReopen, ADisconnectedCameraIsReleasedReopenedAndComesBack) {
  ReopenRig rig;  // defaults: reopened after 8 failed grabs, backoff 250 ms doubling
  rig.failed_reopens = 1;
  StereoFrame frame;
  // Pair 0: four right failures (1 + max_grab_retries), not yet a loss.
  ReadResult r = rig.Read(frame);
  ASSERT_EQ(r.status, ReadStatus::kSkipped);
  EXPECT_THAT(r.reason, HasSubstr("no pair in 4 attempts"));
  EXPECT_TRUE(rig.notices.empty());
  EXPECT_EQ(rig.right_alive, 1);
  // Pair 1: the eighth failure in a row: released.
  r = rig.Read(frame);
  ASSERT_EQ(r.status, ReadStatus::kSkipped);
  EXPECT_THAT(r.reason, AllOf(HasSubstr("pair 1"), HasSubstr("cam:1 lost: 8 grabs in a row failed"),
                              HasSubstr("cam:1 grab failed")));
  EXPECT_EQ(rig.right_alive, 0);
  EXPECT_TRUE(rig.reopen_ms.empty());
  // Pair 2: attempt 1 at once; the device is not there yet.
  r = rig.Read(frame);
  ASSERT_EQ(r.status, ReadStatus::kSkipped);
  EXPECT_THAT(r.reason, AllOf(HasSubstr("cam:1 reopen attempt 1 failed (cam:1: camera cannot be opened"),
                              HasSubstr("next in 250 ms")));
  // Pair 3: attempt 2, 250 ms later, opens it, and the pair is formed.
  r = rig.Read(frame);
  ASSERT_EQ(r.status, ReadStatus::kOk) << r.reason;
  EXPECT_EQ(r.index, 3);
  ASSERT_EQ(rig.reopen_ms.size(), 2u);
  EXPECT_EQ(Gaps(rig.reopen_ms), (std::vector<int64_t>{250}));
  ASSERT_EQ(rig.notices.size(), 3u);
  EXPECT_EQ(rig.notices[0], "cam:1 lost, reopening (attempt 1)");
  EXPECT_EQ(rig.notices[1], "cam:1 lost, reopening (attempt 2)");
  EXPECT_THAT(rig.notices[2], ::testing::StartsWith("cam:1 back (reopened on attempt 2, "));
  // Grab counts go on across the reopen: 8 left grabs were discarded.
  EXPECT_EQ(frame.left_name, "cam:0#8");
  EXPECT_EQ(frame.right_name, "cam:1#0");
  for (int k = 0; k < 5; ++k) ASSERT_EQ(rig.Read(frame).status, ReadStatus::kOk);
  EXPECT_EQ(rig.notices.size(), 3u) << "back is said once";
  EXPECT_EQ(rig.source->Stats().reopen_attempts, 2);
  EXPECT_EQ(rig.source->Stats().reopens, 1);
  EXPECT_EQ(rig.source->Stats().frames_skipped, 3);
  EXPECT_EQ(rig.source->Stats().frames_read, 6);
}

TEST(CameraReopen, ACameraThatNeverComesBackEndsTheStreamAfterBackingOff) {
  SourceOptions options;
  options.max_consecutive_skips = 7;
  ReopenRig rig(options);
  rig.failed_reopens = -1;
  StereoFrame frame;
  for (int k = 0; k < 7; ++k) ASSERT_EQ(rig.Read(frame).status, ReadStatus::kSkipped) << k;
  const ReadResult end = rig.Read(frame);
  ASSERT_EQ(end.status, ReadStatus::kEnd);
  EXPECT_THAT(end.reason, AllOf(HasSubstr("7 pairs in a row skipped"),
                                HasSubstr("cam:1 reopen attempt 5 failed")));
  // Two pairs to find the loss, then five attempts: at once, then after
  // 250, 500 and 1000 ms, then capped at reopen_backoff_max_ms.
  EXPECT_EQ(Gaps(rig.reopen_ms), (std::vector<int64_t>{250, 500, 1000, 1000}));
  ASSERT_EQ(rig.notices.size(), 5u);
  EXPECT_EQ(rig.notices.back(), "cam:1 lost, reopening (attempt 5)");
  EXPECT_EQ(rig.source->Describe(), "cameras cam:0 + cam:1");  // while it has no grabber
  EXPECT_EQ(rig.source->Stats().reopens, 0);
}

TEST(CameraReopen, AReopenedCameraThatStaysMuteIsReleasedAgainAfterTheBackoff) {
  ReopenRig rig;
  rig.mute_after_reopen = true;
  StereoFrame frame;
  for (int k = 0; k < 6; ++k) ASSERT_EQ(rig.Read(frame).status, ReadStatus::kSkipped) << k;
  // Pairs 0-1: lost; 2: reopened (opens), grabs fail 4 times; 3: 8 in a
  // row, released; 4: attempt 2 after 250 ms.
  ASSERT_GE(rig.reopen_ms.size(), 2u);
  EXPECT_GE(rig.reopen_ms[1] - rig.reopen_ms[0], 250);
  EXPECT_EQ(rig.source->Stats().reopens, static_cast<int64_t>(rig.reopen_ms.size()));
  for (const std::string& n : rig.notices) EXPECT_THAT(n, ::testing::Not(HasSubstr("back")));
}

TEST(CameraReopen, ZeroTurnsReopeningOff) {
  SourceOptions options;
  options.reopen_after_failed_grabs = 0;
  options.max_consecutive_skips = 5;
  ReopenRig rig(options);
  StereoFrame frame;
  ReadResult r{ReadStatus::kSkipped, -1, {}};
  for (int k = 0; k < 10 && r.status != ReadStatus::kEnd; ++k) r = rig.Read(frame);
  EXPECT_EQ(r.status, ReadStatus::kEnd);
  EXPECT_TRUE(rig.reopen_ms.empty());
  EXPECT_TRUE(rig.notices.empty());
  EXPECT_EQ(rig.right_alive, 1);  // never released
}

TEST(CameraReopen, OptionsAreChecked) {
  SourceOptions o;
  EXPECT_EQ(o.Check(), "");
  o.reopen_after_failed_grabs = -1;
  EXPECT_THAT(o.Check(), HasSubstr("reopen_after_failed_grabs"));
  o = {};
  o.reopen_backoff_ms = 0;
  EXPECT_THAT(o.Check(), HasSubstr("reopen_backoff_ms"));
  o = {};
  o.reopen_backoff_max_ms = o.reopen_backoff_ms - 1;
  EXPECT_THAT(o.Check(), HasSubstr("reopen_backoff_max_ms"));
}

// One real sleep, to check the default clock is steady_clock and in ms.
class SleepyCamera : public FrameGrabber {
 public:
  explicit SleepyCamera(std::string name, int first_sleep_ms)
      : name_(std::move(name)), sleep_ms_(first_sleep_ms) {}
  bool Grab() override {
    std::this_thread::sleep_for(std::chrono::milliseconds(sleep_ms_));
    sleep_ms_ = 0;
    return true;
  }
  bool Retrieve(cv::Mat& image) override {
    image = cv::Mat(4, 4, CV_8UC3, cv::Scalar::all(9));
    return true;
  }
  std::string Name() const override { return name_; }

 private:
  std::string name_;
  int sleep_ms_;
};

TEST(CameraPairSource, TimesGrabsWithTheSteadyClockByDefault) {
  SourceOptions options;
  options.grab_timeout_ms = 10;
  auto source = MakeCameraPairSource(std::make_unique<SleepyCamera>("cam:0", 40),
                                     std::make_unique<SleepyCamera>("cam:1", 0), options);
  StereoFrame frame;
  ASSERT_EQ(source->Read(frame).status, ReadStatus::kOk);
  // At least the 40 ms grab was retried (a loaded machine may add more).
  EXPECT_GE(source->Stats().grab_retries, 1);
}

TEST(CameraPairSource, RefusesNullGrabbersAndBadOptions) {
  FakeClock clock;
  EXPECT_THROW(MakeCameraPairSource(std::make_unique<FakeCamera>("cam:0", clock), nullptr, {}),
               std::invalid_argument);
  SourceOptions bad;
  bad.max_grab_retries = -1;
  EXPECT_THROW(MakeCameraPairSource(std::make_unique<FakeCamera>("cam:0", clock),
                                    std::make_unique<FakeCamera>("cam:1", clock), bad),
               std::invalid_argument);
}

}  // namespace
}  // namespace raven
