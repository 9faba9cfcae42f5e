// A bounded soak (issue 10): random and simulated stereo frames through the
// runner and the RavenVision pipeline, as `raven run` drives them, with
// resident memory sampled from /proc/self/statm. After a warm-up the
// resident set must not grow: a warm pipeline allocates nothing per frame
// (STYLE "Allocate once per resolution"), so growth means a leak or an
// unbounded cache. The source also skips one pair in 97, as a camera or a
// corrupt file would, so the skip path is soaked too.
//
// The length is RAVEN_SOAK_FRAMES (default 2000, a few seconds; 300 under
// the sanitizers, whose allocator quarantine makes resident memory
// meaningless, so the figures are printed but not judged there).
// scripts/soak.sh runs the long version (100 000 frames) for the figures.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "../testing/temp_dir.h"
#include "raven/core/supplementary_gray.h"
#include "raven/pipeline/raven_pipeline.h"
#include "raven/pipeline/runner.h"
#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"
#include "raven/source/stereo_source.h"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define RAVEN_SOAK_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define RAVEN_SOAK_SANITIZED 1
#endif
#endif
#ifndef RAVEN_SOAK_SANITIZED
#define RAVEN_SOAK_SANITIZED 0
#endif

namespace raven::testing {
namespace {

// Resident set size of this process, bytes (statm's second field, pages).
int64_t ResidentBytes() {
  std::ifstream statm("/proc/self/statm");
  int64_t size_pages = 0, resident_pages = 0;
  statm >> size_pages >> resident_pages;
  return resident_pages * static_cast<int64_t>(::sysconf(_SC_PAGESIZE));
}

double MiB(int64_t bytes) { return static_cast<double>(bytes) / (1 << 20); }

// Frames of four kinds, in turn: a simulated drive (a pool of rendered
// pairs, cycled), uniform noise, random rectangles at a random disparity,
// and a flat grey pair; every 97th index is skipped.
class SoakSource : public StereoSource {
 public:
  SoakSource(int64_t frames, std::vector<sim::RenderedStereoFrame> pool, cv::Size size)
      : frames_(frames), pool_(std::move(pool)), size_(size), rng_(20261214) {}

  ReadResult Read(StereoFrame& frame) override {
    if (next_ >= frames_) return {ReadStatus::kEnd, next_, {}};
    const int64_t index = next_++;
    frame.index = index;
    if (index % 97 == 96) {
      ++stats_.frames_skipped;
      return {ReadStatus::kSkipped, index, "soak: a simulated bad pair"};
    }
    frame.left.create(size_, CV_8UC3);
    frame.right.create(size_, CV_8UC3);
    switch (index % 4) {
      case 0: {
        const sim::RenderedStereoFrame& f = pool_[static_cast<size_t>(index / 4) % pool_.size()];
        f.left.copyTo(frame.left);
        f.right.copyTo(frame.right);
        break;
      }
      case 1:
        rng_.fill(frame.left, cv::RNG::UNIFORM, 0, 256);
        rng_.fill(frame.right, cv::RNG::UNIFORM, 0, 256);
        break;
      case 2: {
        frame.right.setTo(cv::Scalar(rng_.uniform(0, 256), rng_.uniform(0, 256), rng_.uniform(0, 256)));
        frame.left.setTo(cv::Scalar::all(0));
        const int rects = rng_.uniform(1, 12);
        for (int k = 0; k < rects; ++k) {
          const cv::Point a(rng_.uniform(0, size_.width), rng_.uniform(0, size_.height));
          const cv::Point b(rng_.uniform(0, size_.width), rng_.uniform(0, size_.height));
          cv::rectangle(frame.right, a, b,
                        cv::Scalar(rng_.uniform(0, 256), rng_.uniform(0, 256), rng_.uniform(0, 256)),
                        cv::FILLED);
        }
        // The left camera sees it `shift` columns further right.
        const int shift = rng_.uniform(0, 24);
        frame.right(cv::Rect(0, 0, size_.width - shift, size_.height))
            .copyTo(frame.left(cv::Rect(shift, 0, size_.width - shift, size_.height)));
        break;
      }
      default:
        frame.left.setTo(cv::Scalar::all(128));
        frame.right.setTo(cv::Scalar::all(128));
        break;
    }
    SupplementaryGray(frame.left, frame.left_gray);
    SupplementaryGray(frame.right, frame.right_gray);
    frame.left_name = frame.right_name = "soak#" + std::to_string(index);
    ++stats_.frames_read;
    return {ReadStatus::kOk, index, {}};
  }

  std::optional<int64_t> FrameCount() const override { return frames_; }
  std::string Describe() const override { return "soak source"; }

 private:
  int64_t frames_;
  std::vector<sim::RenderedStereoFrame> pool_;
  cv::Size size_;
  cv::RNG rng_;
  int64_t next_ = 0;
};

int64_t SoakFrames() {
  if (const char* env = std::getenv("RAVEN_SOAK_FRAMES")) {
    const long long n = std::atoll(env);
    if (n > 0) return n;
  }
  return RAVEN_SOAK_SANITIZED ? 300 : 2000;
}

TEST(Soak, ResidentMemoryIsFlatAfterWarmUp) {
  const int64_t frames = SoakFrames();
  sim::SimulationOptions options = sim::ScenarioOptions("raven");
  options.frames = 40;
  sim::Simulator simulator(options);
  std::vector<sim::RenderedStereoFrame> pool(static_cast<size_t>(options.frames));
  for (int f = 0; f < options.frames; ++f) simulator.Render(f, &pool[static_cast<size_t>(f)]);
  const Rig rig = simulator.NominalRig();
  const cv::Size size(rig.image_width, rig.image_height);

  TempDir dir;
  SoakSource source(frames, std::move(pool), size);
  RavenPipeline pipeline(rig);
  RunOptions run;
  run.detections_path = dir / "soak.jsonl";

  // Warm-up: the first tenth (at least 200 frames): buffers reach their
  // working size, the allocator its steady state.
  const int64_t warm_up = std::max<int64_t>(200, frames / 10);
  const int64_t every = std::max<int64_t>(1, frames / 200);
  int64_t rss_warm = 0, rss_peak_after = 0, rss_end = 0;
  std::vector<std::pair<int64_t, int64_t>> samples;
  const int64_t rss_start = ResidentBytes();
  auto progress = [&](int64_t done, std::optional<int64_t>) {
    if (done % every != 0) return;
    const int64_t rss = ResidentBytes();
    samples.emplace_back(done, rss);
    if (done <= warm_up) rss_warm = rss;
    else rss_peak_after = std::max(rss_peak_after, rss);
    rss_end = rss;
  };
  int64_t warnings = 0;
  const RunSummary summary =
      RunPipeline(source, pipeline, run, progress, [&](const std::string&) { ++warnings; });
  rss_end = ResidentBytes();
  rss_peak_after = std::max(rss_peak_after, rss_end);

  const int64_t skipped = frames / 97;
  EXPECT_EQ(summary.frames_skipped, skipped);
  EXPECT_EQ(summary.frames_processed, frames - skipped);
  EXPECT_GE(warnings, skipped);  // one per skipped pair (and any stall report)
  std::printf("soak: %lld frames (%lld skipped) at %dx%d, latency median %.3f ms p95 %.3f ms max %.3f ms\n",
              static_cast<long long>(frames), static_cast<long long>(summary.frames_skipped),
              size.width, size.height, summary.latency_ms_median, summary.latency_ms_p95,
              summary.latency_ms_max);
  std::printf("soak: RSS start %.2f MiB, after warm-up (%lld frames) %.2f MiB, peak after %.2f MiB, "
              "end %.2f MiB, growth after warm-up %+.3f MiB\n",
              MiB(rss_start), static_cast<long long>(warm_up), MiB(rss_warm), MiB(rss_peak_after),
              MiB(rss_end), MiB(rss_end - rss_warm));
  if (const char* csv = std::getenv("RAVEN_SOAK_CSV")) {
    std::ofstream out(csv);
    out << "frames,rss_bytes\n";
    for (const auto& [done, rss] : samples) out << done << "," << rss << "\n";
  }
  if (RAVEN_SOAK_SANITIZED) GTEST_SKIP() << "resident memory is not judged under the sanitizers";
  // The runner keeps each frame's latency for the median (8 bytes a frame);
  // anything beyond that and 4 MiB of allocator slack is growth.
  const int64_t allowed = (int64_t{4} << 20) + 16 * frames;
  EXPECT_LE(rss_peak_after - rss_warm, allowed)
      << "resident memory grew from " << MiB(rss_warm) << " MiB to " << MiB(rss_peak_after) << " MiB";
}

}  // namespace
}  // namespace raven::testing
