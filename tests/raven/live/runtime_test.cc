// The pipelined runtime (RunPipeline with RunOptions::pipelined): identical
// lines for files, newest-frame-wins with counted drops for live sources,
// clean stops, and camera faults reported within a second.
#include <atomic>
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
