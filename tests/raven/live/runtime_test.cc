// The pipelined runtime (RunPipeline with RunOptions::pipelined): identical
// lines for files, newest-frame-wins with counted drops for live sources,
// clean stops, and camera faults reported within a second.
#include <atomic>
#include <cmath>
#include <chrono>
#include <deque>
#include <fstream>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../testing/temp_dir.h"
#include "raven/io/rig_file.h"
#include "raven/pipeline/raven_pipeline.h"
#include "raven/pipeline/runner.h"
#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"
#include "raven/source/frame_grabber.h"
#include "raven/source/stereo_source.h"

namespace raven {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// A scripted source: each step is a delay then an outcome. Frame pixels
// encode the index (value index % 251) so processing can be checked.
class ScriptedSource : public StereoSource {
 public:
  struct Step {
    ReadStatus status = ReadStatus::kOk;
    std::chrono::milliseconds delay{0};
    std::string reason;
  };
  ScriptedSource(std::vector<Step> steps, bool live) : steps_(std::move(steps)), live_(live) {}
  ReadResult Read(StereoFrame& frame) override {
    if (next_ >= steps_.size()) return {ReadStatus::kEnd, index_, ""};
    const Step& s = steps_[next_++];
    std::this_thread::sleep_for(s.delay);
    ReadResult r{s.status, index_++, s.reason};
    if (s.status == ReadStatus::kOk) {
      frame.left.create(12, 16, CV_8UC3);
      frame.right.create(12, 16, CV_8UC3);
      frame.left.setTo(cv::Scalar::all(static_cast<double>(r.index % 251)));
      frame.right.setTo(cv::Scalar::all(static_cast<double>(r.index % 251)));
      frame.index = r.index;
      ++stats_.frames_read;
    }
    if (s.status == ReadStatus::kEnd) next_ = steps_.size();
    return r;
  }
  std::string Describe() const override { return "scripted cam:9"; }
  bool IsLive() const override { return live_; }

 private:
  std::vector<Step> steps_;
  size_t next_ = 0;
  int64_t index_ = 0;
  bool live_;
};

// One detection whose disparity is the pixel value: the line says which
// frame's pixels were processed.
class EchoPipeline : public FramePipeline {
 public:
  explicit EchoPipeline(std::chrono::milliseconds cost = 0ms) : cost_(cost) {}
  void Process(const cv::Mat& left, const cv::Mat& right, PipelineFrameResult& result) override {
    std::this_thread::sleep_for(cost_);
    result.detections.assign(1, Detection{});
    result.detections[0].bbox = {1, 1, 4, 4};
    result.detections[0].disparity_px = left.at<cv::Vec3b>(0, 0)[0];
    result.detections[0].position_m = {0, 0, 10};
    right.copyTo(matched_);
  }
  const cv::Mat& matched_right() const override { return matched_; }

 private:
  std::chrono::milliseconds cost_;
  cv::Mat matched_;
};

std::vector<nlohmann::json> ReadLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<nlohmann::json> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

std::vector<ScriptedSource::Step> OkSteps(int n, std::chrono::milliseconds delay = 0ms) {
  return std::vector<ScriptedSource::Step>(n, {ReadStatus::kOk, delay, ""});
}

// A small simulated drive shared by the tests of this file.
const std::string& SimulatedSequence() {
  static raven::testing::TempDir* dir = nullptr;
  static std::string path;
  if (!dir) {
    dir = new raven::testing::TempDir();  // lives for the process: shared fixture
    path = (*dir) / "seq";
    sim::SimulationOptions options = sim::ScenarioOptions("raven");
    options.frames = 12;
    sim::Simulate(options, path);
  }
  return path;
}

TEST(PipelinedRuntime, FilesGiveTheSameLinesAsTheSingleThreadRun) {
  const std::string seq = SimulatedSequence();
  const Rig rig = ReadRigFile(seq + "/rig.yml");
  raven::testing::TempDir tmp;
  std::vector<std::vector<nlohmann::json>> runs;
  for (bool pipelined : {false, true}) {
    SourceOptions source_options;
    source_options.expected_size = cv::Size(rig.image_width, rig.image_height);
    auto source = OpenSequenceFolder(seq, source_options);
    RavenPipeline pipeline(rig);
    RunOptions options;
    options.pipelined = pipelined;
    options.stage_timings = false;
    options.detections_path = tmp / (pipelined ? "p.jsonl" : "s.jsonl");
    int64_t observed = 0;
    const RunSummary s = RunPipeline(*source, pipeline, options, {}, {}, [&](const RunFrameView& v) {
      EXPECT_EQ(v.pipelined, pipelined);
      EXPECT_EQ(v.frame.index, observed);
      EXPECT_FALSE(v.matched_right.empty());
      ++observed;
      return true;
    });
    EXPECT_EQ(s.frames_processed, 12);
    EXPECT_EQ(s.frames_dropped, 0);
    EXPECT_EQ(observed, 12);
    std::vector<nlohmann::json> lines = ReadLines(options.detections_path);
    for (auto& l : lines) l.erase("latency_ms");
    runs.push_back(std::move(lines));
  }
  ASSERT_EQ(runs[0].size(), 12u);
  int objects = 0;
  for (const auto& l : runs[0]) objects += static_cast<int>(l["objects"].size());
  EXPECT_GT(objects, 0) << "the drive has detections to compare";
  EXPECT_EQ(runs[0], runs[1]);
}

// The observer's matched pair (what `raven run --dense` feeds the dense
// view): with an OpenCV calibration in the rig it is the rectified pair the
// pipeline matched, not the raw one, in both runtimes; and it is only
// handed over when asked for.
TEST(PipelinedRuntime, TheObserverGetsTheRectifiedPairThePipelineMatched) {
  const std::string seq = SimulatedSequence();
  Rig rig = ReadRigFile(seq + "/rig.yml");
  // A calibration with barrel distortion: rectification moves every pixel
  // off the centre, so the rectified image is far from the raw one.
  const double fx = 0.5 * rig.image_width / std::tan(0.5 * rig.hfov_deg * CV_PI / 180.0);
  OpenCvCalibration c;
  c.M1 = (cv::Mat_<double>(3, 3) << fx, 0, 0.5 * (rig.image_width - 1), 0, fx,
          0.5 * (rig.image_height - 1), 0, 0, 1);
  c.M2 = c.M1.clone();
  c.D1 = (cv::Mat_<double>(1, 5) << -0.2, 0, 0, 0, 0);
  c.D2 = c.D1.clone();
  c.R = cv::Mat::eye(3, 3, CV_64F);
  c.T = (cv::Mat_<double>(3, 1) << -rig.baseline_m, 0, 0);
  rig.calibration = c;
  for (bool pipelined : {false, true}) {
    for (bool asked : {false, true}) {
      SCOPED_TRACE(std::string(pipelined ? "pipelined" : "single-thread") +
                   (asked ? ", asked" : ", not asked"));
      SourceOptions source_options;
      source_options.expected_size = cv::Size(rig.image_width, rig.image_height);
      auto source = OpenSequenceFolder(seq, source_options);
      RavenPipeline pipeline(rig);
      ASSERT_TRUE(pipeline.geometry().NeedsRectification());
      RavenPipeline reference(rig);  // the same pipeline, run here on the raw pair
      PipelineFrameResult reference_result;
      RunOptions options;
      options.pipelined = pipelined;
      options.max_frames = 4;
      options.observe_matched_left = asked;
      int observed = 0;
      RunPipeline(*source, pipeline, options, {}, {}, [&](const RunFrameView& v) {
        ++observed;
        if (!asked) {
          EXPECT_TRUE(v.matched_left.empty());
          return true;
        }
        reference.Process(v.frame.left, v.frame.right, reference_result);
        EXPECT_EQ(cv::norm(v.matched_left, reference.matched_left(), cv::NORM_INF), 0);
        EXPECT_EQ(cv::norm(v.matched_right, reference.matched_right(), cv::NORM_INF), 0);
        EXPECT_GT(cv::norm(v.matched_left, v.frame.left, cv::NORM_L1),
                  10.0 * v.frame.left.total())
            << "the raw left image, not the rectified one";
        return true;
      });
      EXPECT_EQ(observed, 4);
    }
  }
}

TEST(PipelinedRuntime, SlowProcessingDropsNothingFromFiles) {
  ScriptedSource source(OkSteps(20), /*live=*/false);
  EchoPipeline pipeline(3ms);
  raven::testing::TempDir tmp;
  RunOptions options;
  options.pipelined = true;
  options.detections_path = tmp / "d.jsonl";
  const RunSummary s = RunPipeline(source, pipeline, options);
  EXPECT_EQ(s.frames_processed, 20);
  EXPECT_EQ(s.frames_dropped, 0);
  const auto lines = ReadLines(options.detections_path);
  ASSERT_EQ(lines.size(), 20u);
  for (int i = 0; i < 20; ++i) {
    EXPECT_EQ(lines[i]["frame"], i);
    EXPECT_EQ(lines[i]["objects"][0]["disparity_px"].get<double>(), i);
  }
}

TEST(PipelinedRuntime, LiveSourcesKeepTheNewestFrameAndCountDrops) {
  // Camera at ~500 fps, processing at ~50 fps: most frames must be dropped,
  // and what is processed is always a frame newer than the last one.
  ScriptedSource source(OkSteps(150, 2ms), /*live=*/true);
  EchoPipeline pipeline(20ms);
  raven::testing::TempDir tmp;
  RunOptions options;
  options.pipelined = true;
  options.detections_path = tmp / "d.jsonl";
  const RunSummary s = RunPipeline(source, pipeline, options);
  EXPECT_GT(s.frames_dropped, 50);
  EXPECT_EQ(s.frames_processed + s.frames_dropped, 150);
  const auto lines = ReadLines(options.detections_path);
  ASSERT_EQ(static_cast<int64_t>(lines.size()), s.frames_processed);
  int64_t last = -1;
  for (const auto& l : lines) {
    const int64_t f = l["frame"];
    EXPECT_GT(f, last);
    EXPECT_EQ(l["objects"][0]["disparity_px"].get<double>(), f % 251) << "never mis-paired";
    last = f;
  }
  EXPECT_EQ(last, 149) << "the last frame captured is processed";
}

TEST(PipelinedRuntime, StopFlagFinishesTheFrameInHandAndClosesFiles) {
  for (bool pipelined : {false, true}) {
    ScriptedSource source(OkSteps(1000, 1ms), false);
    EchoPipeline pipeline(1ms);
    raven::testing::TempDir tmp;
    std::atomic<bool> stop{false};
    RunOptions options;
    options.pipelined = pipelined;
    options.stop = &stop;
    options.detections_path = tmp / "d.jsonl";
    const RunSummary s = RunPipeline(source, pipeline, options, {}, {}, [&](const RunFrameView& v) {
      if (v.frames_processed == 10) stop.store(true);
      return true;
    });
    EXPECT_TRUE(s.interrupted);
    EXPECT_GE(s.frames_processed, 10);
    EXPECT_LT(s.frames_processed, 20);
    EXPECT_EQ(static_cast<int64_t>(ReadLines(options.detections_path).size()), s.frames_processed);
  }
}

TEST(PipelinedRuntime, ObserverCanEndTheRun) {
  for (bool pipelined : {false, true}) {
    ScriptedSource source(OkSteps(100), false);
    EchoPipeline pipeline;
    RunOptions options;
    options.pipelined = pipelined;
    const RunSummary s = RunPipeline(source, pipeline, options, {}, {},
                                     [](const RunFrameView& v) { return v.frames_processed < 5; });
    EXPECT_TRUE(s.stopped_by_observer);
    EXPECT_FALSE(s.interrupted);
    EXPECT_LE(s.frames_processed, 5 + 2 + 2);  // the queues may hold a few processed frames
    EXPECT_GE(s.frames_processed, 5);
  }
}

// A camera that stalls mid-stream (grabs time out: the source retries and
// reports kSkipped) and then is lost (kEnd): the stall is reported within a
// second, the run ends cleanly and the detections file stays valid.
TEST(CameraFaults, StallIsReportedWithinASecondAndTheRunEndsCleanly) {
  std::vector<ScriptedSource::Step> steps = OkSteps(5, 5ms);
  for (int i = 0; i < 6; ++i) steps.push_back({ReadStatus::kSkipped, 400ms, "cam:9: grab timed out"});
  steps.push_back({ReadStatus::kEnd, 0ms, "cam:9: 6 pairs in a row failed: camera lost"});
  ScriptedSource source(steps, /*live=*/true);
  EchoPipeline pipeline;
  raven::testing::TempDir tmp;
  RunOptions options;
  options.pipelined = true;
  options.detections_path = tmp / "d.jsonl";
  std::mutex mutex;
  std::vector<std::pair<Clock::time_point, std::string>> warnings;
  Clock::time_point last_frame;
  const RunSummary s = RunPipeline(
      source, pipeline, options, {},
      [&](const std::string& line) {
        std::lock_guard lock(mutex);
        warnings.emplace_back(Clock::now(), line);
      },
      [&](const RunFrameView&) {
        last_frame = Clock::now();
        return true;
      });
  // Live: newest wins, so a pair may be replaced while another is processed.
  EXPECT_EQ(s.frames_processed + s.frames_dropped, 5);
  EXPECT_GE(s.frames_processed, 1);
  EXPECT_EQ(s.frames_skipped, 6);
  EXPECT_NE(s.end_reason.find("camera lost"), std::string::npos) << s.end_reason;
  bool stall_reported = false;
  for (const auto& [when, line] : warnings) {
    if (line.find("stalled or disconnected") == std::string::npos) continue;
    stall_reported = true;
    EXPECT_LT(std::chrono::duration<double>(when - last_frame).count(), 1.0) << line;
    EXPECT_NE(line.find("scripted cam:9"), std::string::npos) << line;
    break;
  }
  EXPECT_TRUE(stall_reported);
  EXPECT_EQ(static_cast<int64_t>(ReadLines(options.detections_path).size()), s.frames_processed);
}

// A camera whose Read() stops delivering (no skips, no end): the run gives
// up after stall_end_ms with a reason, and the outputs are complete.
TEST(CameraFaults, ASilentCameraEndsTheRunAfterStallEnd) {
  std::vector<ScriptedSource::Step> steps = OkSteps(3, 1ms);
  steps.push_back({ReadStatus::kOk, 1500ms, ""});  // finally returns (a real grab times out)
  ScriptedSource source(steps, true);
  EchoPipeline pipeline;
  raven::testing::TempDir tmp;
  RunOptions options;
  options.pipelined = true;
  options.stall_report_ms = 200;
  options.stall_end_ms = 800;
  options.detections_path = tmp / "d.jsonl";
  std::vector<std::string> warnings;
  const auto start = Clock::now();
  const RunSummary s = RunPipeline(source, pipeline, options, {},
                                   [&](const std::string& l) { warnings.push_back(l); });
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), 3.0);
  EXPECT_EQ(s.frames_processed + s.frames_dropped, 3);  // live: newest wins
  EXPECT_NE(s.end_reason.find("source lost"), std::string::npos) << s.end_reason;
  ASSERT_FALSE(warnings.empty());
  EXPECT_NE(warnings[0].find("stalled"), std::string::npos);
  EXPECT_EQ(static_cast<int64_t>(ReadLines(options.detections_path).size()), s.frames_processed);
}

// Camera disconnects through the real camera source (MakeCameraPairSource)
// on the real clock, in both runtimes. A camera delivers a frame every
// millisecond; after `good_grabs` grabs it is unplugged: every grab fails at
// once, as cv::VideoCapture::grab() does on a device that is gone.
class UnpluggableCamera : public FrameGrabber {
 public:
  UnpluggableCamera(std::string name, int64_t good_grabs)
      : name_(std::move(name)), good_grabs_(good_grabs) {}
  bool Grab() override {
    std::this_thread::sleep_for(1ms);
    if (good_grabs_ >= 0 && grabs_ >= good_grabs_) return false;
    ++grabs_;
    return true;
  }
  bool Retrieve(cv::Mat& image) override {
    image.create(12, 16, CV_8UC3);
    image.setTo(cv::Scalar::all(static_cast<double>(grabs_ % 251)));
    return true;
  }
  std::string Name() const override { return name_; }

 private:
  std::string name_;
  int64_t good_grabs_;  // < 0: never unplugged
  int64_t grabs_ = 0;
};

// cam:0 keeps going; cam:1 is unplugged after 5 grabs and its factory
// fails `failed_reopens` times (< 0: always) before opening a good camera.
std::unique_ptr<StereoSource> UnpluggedRightRig(int failed_reopens, std::atomic<int>& reopen_calls) {
  SourceOptions options;
  options.reopen_backoff_ms = 40;
  options.reopen_backoff_max_ms = 80;
  CameraReopen reopen;
  reopen.right = [failed_reopens, &reopen_calls]() -> std::unique_ptr<FrameGrabber> {
    const int call = ++reopen_calls;
    if (failed_reopens < 0 || call <= failed_reopens)
      throw std::runtime_error("cam:1: camera cannot be opened (no such device, or busy)");
    return std::make_unique<UnpluggableCamera>("cam:1", -1);
  };
  return MakeCameraPairSource(std::make_unique<UnpluggableCamera>("cam:0", -1),
                              std::make_unique<UnpluggableCamera>("cam:1", 5), options, {},
                              std::move(reopen));
}

bool AnyContains(const std::vector<std::string>& lines, const std::string& text) {
  for (const std::string& l : lines)
    if (l.find(text) != std::string::npos) return true;
  return false;
}

TEST(CameraFaults, ACameraThatComesBackIsReopenedAndTheRunGoesOn) {
  for (bool pipelined : {false, true}) {
    std::atomic<int> reopen_calls{0};
    auto source = UnpluggedRightRig(/*failed_reopens=*/1, reopen_calls);
    EchoPipeline pipeline;
    raven::testing::TempDir tmp;
    RunOptions options;
    options.pipelined = pipelined;
    options.max_frames = 15;
    options.detections_path = tmp / "d.jsonl";
    std::vector<std::string> warnings;
    const RunSummary s = RunPipeline(*source, pipeline, options, {},
                                     [&](const std::string& l) { warnings.push_back(l); });
    SCOPED_TRACE(pipelined ? "pipelined" : "single-thread");
    EXPECT_EQ(s.frames_processed, 15) << "frames go on being counted after the camera is back";
    EXPECT_EQ(s.end_reason, "");
    EXPECT_EQ(reopen_calls.load(), 2);
    EXPECT_EQ(source->Stats().reopens, 1);
    EXPECT_TRUE(AnyContains(warnings, "cam:1 lost: 8 grabs in a row failed"));
    EXPECT_TRUE(AnyContains(warnings, "cam:1 lost, reopening (attempt 1)"));
    EXPECT_TRUE(AnyContains(warnings, "cam:1 lost, reopening (attempt 2)"));
    EXPECT_TRUE(AnyContains(warnings, "cam:1 back"));
    EXPECT_EQ(static_cast<int64_t>(ReadLines(options.detections_path).size()), s.frames_processed);
  }
}

TEST(CameraFaults, ACameraThatNeverComesBackEndsTheRunCleanly) {
  for (bool pipelined : {false, true}) {
    std::atomic<int> reopen_calls{0};
    auto source = UnpluggedRightRig(/*failed_reopens=*/-1, reopen_calls);
    EchoPipeline pipeline;
    raven::testing::TempDir tmp;
    RunOptions options;
    options.pipelined = pipelined;
    options.stall_report_ms = 100;
    options.stall_end_ms = 500;
    options.detections_path = tmp / "d.jsonl";
    std::vector<std::string> warnings;
    const auto start = Clock::now();
    const RunSummary s = RunPipeline(*source, pipeline, options, {},
                                     [&](const std::string& l) { warnings.push_back(l); });
    SCOPED_TRACE(pipelined ? "pipelined" : "single-thread");
    EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), 3.0);
    EXPECT_NE(s.end_reason.find("source lost"), std::string::npos) << s.end_reason;
    EXPECT_FALSE(s.interrupted);
    EXPECT_GE(s.frames_processed, 1) << "the pairs before the unplugging";
    EXPECT_GE(reopen_calls.load(), 2);
    EXPECT_TRUE(AnyContains(warnings, "stalled or disconnected"));
    EXPECT_TRUE(AnyContains(warnings, "cam:1 lost, reopening (attempt 2)"));
    EXPECT_FALSE(AnyContains(warnings, "cam:1 back"));
    // Every line is whole JSON (ReadLines parses each) and there is one per
    // processed frame.
    EXPECT_EQ(static_cast<int64_t>(ReadLines(options.detections_path).size()), s.frames_processed);
  }
}

// Files are read to their end however slowly: a run of slow skipped pairs
// is reported as a stall but does not end the run (stall_end_ms is for
// cameras).
TEST(CameraFaults, SlowFilesAreReadToTheirEnd) {
  for (bool pipelined : {false, true}) {
    std::vector<ScriptedSource::Step> steps = OkSteps(2);
    for (int i = 0; i < 4; ++i) steps.push_back({ReadStatus::kSkipped, 60ms, "left/000009.png: corrupt"});
    for (const auto& s : OkSteps(2)) steps.push_back(s);
    ScriptedSource source(steps, /*live=*/false);
    EchoPipeline pipeline;
    RunOptions options;
    options.pipelined = pipelined;
    options.stall_report_ms = 100;
    options.stall_end_ms = 150;
    std::vector<std::string> warnings;
    const RunSummary s = RunPipeline(source, pipeline, options, {},
                                     [&](const std::string& l) { warnings.push_back(l); });
    SCOPED_TRACE(pipelined ? "pipelined" : "single-thread");
    EXPECT_EQ(s.frames_processed, 4);
    EXPECT_EQ(s.end_reason, "");
    EXPECT_TRUE(AnyContains(warnings, "stalled or disconnected"));
    EXPECT_TRUE(AnyContains(warnings, "resumed after"));
  }
}

TEST(PipelinedRuntime, SkippedPairsAreReportedOnTheCallingThread) {
  std::vector<ScriptedSource::Step> steps = OkSteps(2);
  steps.push_back({ReadStatus::kSkipped, 0ms, "right/000002.png: corrupt"});
  for (const auto& s : OkSteps(2)) steps.push_back(s);
  ScriptedSource source(steps, false);
  EchoPipeline pipeline;
  RunOptions options;
  options.pipelined = true;
  const std::thread::id caller = std::this_thread::get_id();
  std::vector<std::string> warnings;
  const RunSummary s = RunPipeline(source, pipeline, options, {}, [&](const std::string& l) {
    EXPECT_EQ(std::this_thread::get_id(), caller);
    warnings.push_back(l);
  });
  EXPECT_EQ(s.frames_processed, 4);
  EXPECT_EQ(s.frames_skipped, 1);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], "frame 2 skipped: right/000002.png: corrupt");
}

TEST(PipelinedRuntime, ErrorsOnTheOutputThreadPropagate) {
  ScriptedSource source(OkSteps(50), false);
  EchoPipeline pipeline;
  RunOptions options;
  options.pipelined = true;
  EXPECT_THROW(RunPipeline(source, pipeline, options, {}, {},
                           [](const RunFrameView& v) -> bool {
                             if (v.frames_processed == 3) throw std::runtime_error("display failed");
                             return true;
                           }),
               std::runtime_error);
}

TEST(PipelinedRuntime, RateLimitPacesReads) {
  ScriptedSource source(OkSteps(6), false);
  EchoPipeline pipeline;
  RunOptions options;
  options.pipelined = true;
  options.max_rate_fps = 50;  // 6 frames: >= 100 ms
  const auto start = Clock::now();
  RunPipeline(source, pipeline, options);
  EXPECT_GE(std::chrono::duration<double>(Clock::now() - start).count(), 0.095);
  RunOptions bad;
  bad.queue_capacity = 0;
  EXPECT_NE(bad.Check().find("queue_capacity"), std::string::npos);
}


// Issue 10: a pair the pipeline cannot process inside a run is a warning and
// is skipped (counted), in both runtimes; one that fails before any frame was
// processed ends the run (a rig that does not fit the images).
class ThrowingPipeline : public EchoPipeline {
 public:
  explicit ThrowingPipeline(std::set<int> bad) : bad_(std::move(bad)) {}
  void Process(const cv::Mat& left, const cv::Mat& right, PipelineFrameResult& result) override {
    if (bad_.count(left.at<cv::Vec3b>(0, 0)[0]) > 0)
      throw std::invalid_argument("images are 7x7, the rig expects 16x12");
    EchoPipeline::Process(left, right, result);
  }

 private:
  std::set<int> bad_;
};

TEST(PipelinedRuntime, ABadPairInsideARunIsSkippedWithAWarning) {
  for (bool pipelined : {false, true}) {
    ScriptedSource source(OkSteps(5), /*live=*/false);
    ThrowingPipeline pipeline({2});
    raven::testing::TempDir tmp;
    RunOptions options;
    options.pipelined = pipelined;
    options.detections_path = tmp / "d.jsonl";
    std::vector<std::string> warnings;
    const RunSummary s = RunPipeline(source, pipeline, options, {},
                                     [&](const std::string& w) { warnings.push_back(w); });
    EXPECT_EQ(s.frames_processed, 4) << "pipelined " << pipelined;
    EXPECT_EQ(s.frames_skipped, 1);
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("frame 2 skipped: images are 7x7"), std::string::npos) << warnings[0];
    std::vector<int64_t> frames;
    for (const auto& l : ReadLines(options.detections_path)) frames.push_back(l["frame"]);
    EXPECT_EQ(frames, (std::vector<int64_t>{0, 1, 3, 4}));
  }
}

TEST(PipelinedRuntime, APairThatFailsBeforeAnyFrameEndsTheRun) {
  for (bool pipelined : {false, true}) {
    ScriptedSource source(OkSteps(3), /*live=*/false);
    ThrowingPipeline pipeline({0});
    raven::testing::TempDir tmp;
    RunOptions options;
    options.pipelined = pipelined;
    options.detections_path = tmp / "d.jsonl";
    EXPECT_THROW(RunPipeline(source, pipeline, options), std::invalid_argument)
        << "pipelined " << pipelined;
  }
}

}  // namespace
}  // namespace raven
