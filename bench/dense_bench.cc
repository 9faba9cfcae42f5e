// Dense disparity (raven/dense) against OpenCV's StereoBM and StereoSGBM
// (MODE_SGBM and MODE_SGBM_3WAY) on the Middlebury Aloe pair with ground
// truth, single-threaded, same disparity range, same process (issue 9).
//
//   build/raven_bench --benchmark_filter=Dense
//
// BM_DenseAloeTable/{half,full} runs every method in interleaved rounds
// (the machine is shared: each method's best and median round, as ratios
// within one run, by wall clock and by the thread's CPU time) and prints a
// table: bad-N with missing pixels counted as bad (at half size both bad-1.0,
// the Middlebury form of bad-2.0 for halved disparities, and bad-2.0; at
// full size bad-2.0), KITTI D1, coverage, time and time relative to
// StereoBM. Ours runs three ways: defaults (hole filling on), without hole
// filling (what filling adds), and on two threads. BM_Dense640x480Scaling
// runs a 640x480 frame with 128 disparities on 1 and 2 threads in
// interleaved rounds (speed-up, frames per second, process CPU time). The
// other benchmarks time one method each with its error as counters.
//
// Data: scripts/fetch_samples.sh puts aloeL.jpg, aloeR.jpg and aloeGT.png in
// data/opencv-samples; found through $RAVEN_SAMPLES, ./data/opencv-samples or
// <binary's folder>/../data/opencv-samples.
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "raven/dense/dense_matcher.h"
#include "raven/dense/dense_metrics.h"
#include "raven/dense/dense_outputs.h"

namespace {

namespace fs = std::filesystem;
using raven::dense::DenseMatcher;
using raven::dense::DenseOptions;
using raven::dense::DenseResult;
using raven::dense::DisparityErrorStats;
using raven::dense::StereoPairWithTruth;

std::optional<fs::path> SamplesDir() {
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("RAVEN_SAMPLES")) candidates.emplace_back(env);
  candidates.emplace_back("data/opencv-samples");
  char exe[4096];
  const ssize_t n = readlink("/proc/self/exe", exe, sizeof(exe) - 1);
  if (n > 0) {
    exe[n] = 0;
    candidates.push_back(fs::path(exe).parent_path() / ".." / "data" / "opencv-samples");
  }
  for (const fs::path& c : candidates)
    if (fs::exists(c / "aloeL.jpg") && fs::exists(c / "aloeR.jpg") && fs::exists(c / "aloeGT.png")) return c;
  return std::nullopt;
}

// Aloe at full (1282x1110, 256 disparities) or half size (641x555, 128).
struct Scene {
  StereoPairWithTruth pair;
  cv::Mat gray_left, gray_right;
  int num_disparities = 0;   // OpenCV's numDisparities; ours searches 0..num - 1
  double bad_threshold = 0;  // bad-N threshold, pixels
  std::string name;
};

const Scene* LoadScene(bool half) {
  static std::optional<Scene> scenes[2];
  static bool tried[2] = {false, false};
  const int i = half ? 1 : 0;
  if (!tried[i]) {
    tried[i] = true;
    if (const auto dir = SamplesDir()) {
      Scene s;
      s.pair = raven::dense::LoadStereoPairWithTruth(*dir / "aloeL.jpg", *dir / "aloeR.jpg", *dir / "aloeGT.png", 1.0,
                                                     half ? 2 : 1);
      cv::cvtColor(s.pair.left, s.gray_left, cv::COLOR_BGR2GRAY);
      cv::cvtColor(s.pair.right, s.gray_right, cv::COLOR_BGR2GRAY);
      s.num_disparities = half ? 128 : 256;
      s.bad_threshold = half ? 1.0 : 2.0;
      s.name = half ? "Aloe half size 641x555, 128 disparities, bad-1.0" : "Aloe full size 1282x1110, 256 disparities, bad-2.0";
      scenes[i] = std::move(s);
    }
  }
  return scenes[i] ? &*scenes[i] : nullptr;
}

// OpenCV's fixed-point (x16) disparity with invalid pixels below
// minDisparity, as float with +inf unknown.
cv::Mat FromOpenCv(const cv::Mat& fixed) {
  cv::Mat out(fixed.size(), CV_32FC1);
  for (int y = 0; y < fixed.rows; ++y)
    for (int x = 0; x < fixed.cols; ++x) {
      const int16_t v = fixed.at<int16_t>(y, x);
      out.at<float>(y, x) = v < 0 ? std::numeric_limits<float>::infinity() : v / 16.0f;
    }
  return out;
}

// The parameters of OpenCV's samples/cpp/stereo_match.cpp, the typical
// starting point: BM block 9, SGBM block 3 with P1 = 8 cn b^2, P2 = 32 cn b^2.
cv::Ptr<cv::StereoBM> MakeBm(int num_disparities) {
  auto bm = cv::StereoBM::create(num_disparities, 9);
  bm->setPreFilterCap(31);
  bm->setTextureThreshold(10);
  bm->setUniquenessRatio(15);
  bm->setSpeckleWindowSize(100);
  bm->setSpeckleRange(32);
  bm->setDisp12MaxDiff(1);
  return bm;
}

cv::Ptr<cv::StereoSGBM> MakeSgbm(int num_disparities, int mode) {
  const int block = 3, cn = 3;
  return cv::StereoSGBM::create(0, num_disparities, block, 8 * cn * block * block, 32 * cn * block * block, 1, 63, 10,
                                100, 32, mode);
}

DenseOptions OurOptions(int num_disparities, int threads) {
  DenseOptions o;
  o.max_disparity = num_disparities - 1;
  o.threads = threads;
  return o;
}

struct Method {
  Method(std::string n, std::function<cv::Mat()> r, bool table_ratio = true)
      : name(std::move(n)), run(std::move(r)), single_thread(table_ratio) {}
  std::string name;
  std::function<cv::Mat()> run;  // returns the float disparity
  bool single_thread = true;     // compared with StereoBM's one-thread time
  std::vector<double> wall_ms, cpu_ms;  // per round: wall clock, this thread's CPU time
  DisparityErrorStats error, error_2px;  // at the scene's threshold, and at 2 px

  double Best() const { return *std::min_element(wall_ms.begin(), wall_ms.end()); }
  double BestCpu() const { return *std::min_element(cpu_ms.begin(), cpu_ms.end()); }
  double Median() const {
    std::vector<double> v = wall_ms;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  }
};

double Ms(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

// CPU time of the calling thread: on a shared machine the wall clock of a
// longer run is more likely to include other processes' time slices, so
// the table shows both.
double ThreadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}
// CPU time of the whole process (every worker thread).
double ProcessCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

// The matchers the table compares. Ours three ways: the defaults (hole
// filling on: every pixel gets a value), without hole filling (the pixels
// that passed the checks only: what filling adds is the difference), and
// the defaults on two threads (the scaling goal; its CPU column counts the
// calling thread only, so it is left out of the CPU ratio).
struct Ours {
  explicit Ours(int num_disparities)
      : fill(OurOptions(num_disparities, 1)), no_fill(NoFill(num_disparities)), two(OurOptions(num_disparities, 2)) {}
  static DenseOptions NoFill(int num_disparities) {
    DenseOptions o = OurOptions(num_disparities, 1);
    o.hole_fill = raven::dense::HoleFill::kNone;
    return o;
  }
  DenseMatcher fill, no_fill, two;
  DenseResult result_fill, result_no_fill, result_two;
};

std::vector<Method> MakeMethods(const Scene& s, Ours& ours) {
  auto bm = MakeBm(s.num_disparities);
  auto sgbm = MakeSgbm(s.num_disparities, cv::StereoSGBM::MODE_SGBM);
  auto three_way = MakeSgbm(s.num_disparities, cv::StereoSGBM::MODE_SGBM_3WAY);
  std::vector<Method> m;
  m.emplace_back("raven census-SGM", [&s, &ours] {
    ours.fill.Compute(s.pair.left, s.pair.right, ours.result_fill);
    return ours.result_fill.disparity_px;
  });
  m.emplace_back("OpenCV StereoBM", [&s, bm] {
    cv::Mat d;
    bm->compute(s.gray_left, s.gray_right, d);
    return FromOpenCv(d);
  });
  m.emplace_back("OpenCV SGBM", [&s, sgbm] {
    cv::Mat d;
    sgbm->compute(s.pair.left, s.pair.right, d);
    return FromOpenCv(d);
  });
  m.emplace_back("OpenCV SGBM_3WAY", [&s, three_way] {
    cv::Mat d;
    three_way->compute(s.pair.left, s.pair.right, d);
    return FromOpenCv(d);
  });
  m.emplace_back("raven, no hole fill", [&s, &ours] {
    ours.no_fill.Compute(s.pair.left, s.pair.right, ours.result_no_fill);
    return ours.result_no_fill.disparity_px;
  });
  m.emplace_back("raven, 2 threads", [&s, &ours] {
    ours.two.Compute(s.pair.left, s.pair.right, ours.result_two);
    return ours.result_two.disparity_px;
  }, /*table_ratio=*/false);
  return m;
}

void BM_DenseAloeTable(benchmark::State& state) {
  const bool half = state.range(0) == 1;
  const Scene* s = LoadScene(half);
  if (!s) {
    state.SkipWithError("Aloe data missing: run scripts/fetch_samples.sh or set RAVEN_SAMPLES");
    return;
  }
  cv::setNumThreads(1);
  Ours ours(s->num_disparities);
  std::vector<Method> methods = MakeMethods(*s, ours);
  const int rounds = static_cast<int>(state.range(1));
  for (auto _ : state) {
    for (Method& m : methods) m.run();  // warm-up: buffers, caches
    for (int r = 0; r < rounds; ++r)
      for (Method& m : methods) {
        const auto t = std::chrono::steady_clock::now();
        const double cpu = ThreadCpuMs();
        const cv::Mat d = m.run();
        m.cpu_ms.push_back(ThreadCpuMs() - cpu);
        m.wall_ms.push_back(Ms(t));
        if (r == 0) {
          m.error = raven::dense::EvaluateDisparity(d, s->pair.truth_px, s->bad_threshold);
          m.error_2px = raven::dense::EvaluateDisparity(d, s->pair.truth_px, 2.0);
        }
      }
  }
  const Method& bm = methods[1];
  const Method& ours1 = methods[0];
  const Method& ours2 = methods[5];
  std::printf("\n%s; timings: %d interleaved rounds in this process (best and median), OpenCV on one thread\n",
              s->name.c_str(), rounds);
  const bool two_thresholds = s->bad_threshold != 2.0;
  std::printf("%-20s %s%8s %7s %8s %8s %8s %7s %7s %8s %7s\n", "method", two_thresholds ? " bad-1 %" : "",
              "bad-2 %", "D1 %", "cover %", "best ms", "med ms", "x BM", "med xBM", "cpu ms", "x BM");
  for (const Method& m : methods) {
    if (two_thresholds) std::printf("%-20s %8.2f", m.name.c_str(), 100 * m.error.bad_rate());
    else std::printf("%-20s", m.name.c_str());
    std::printf(" %8.2f %7.2f %8.1f %8.1f %8.1f %7.2f %7.2f", 100 * m.error_2px.bad_rate(), 100 * m.error.d1_rate(),
                100 * m.error.coverage(), m.Best(), m.Median(), m.Best() / bm.Best(), m.Median() / bm.Median());
    if (m.single_thread) std::printf(" %8.1f %7.2f\n", m.BestCpu(), m.BestCpu() / bm.BestCpu());
    else std::printf(" %8s %7s\n", "-", "-");
  }
  std::printf("ours / StereoBM time %.2f best, %.2f median, %.2f CPU (goal <= 1.5); ours bad-%g %.2f %%, bad-2 %.2f %% "
              "(goal <= 18 %%); 1 -> 2 threads %.2fx best, %.2fx median (goal >= 1.7)\n\n",
              ours1.Best() / bm.Best(), ours1.Median() / bm.Median(), ours1.BestCpu() / bm.BestCpu(),
              s->bad_threshold, 100 * ours1.error.bad_rate(), 100 * ours1.error_2px.bad_rate(),
              ours1.Best() / ours2.Best(), ours1.Median() / ours2.Median());
  state.counters["ours_bad_pct"] = 100 * ours1.error.bad_rate();
  state.counters["ours_bad2_pct"] = 100 * ours1.error_2px.bad_rate();
  state.counters["ours_over_bm"] = ours1.Best() / bm.Best();
  state.counters["ours_over_bm_median"] = ours1.Median() / bm.Median();
  state.counters["ours_over_bm_cpu"] = ours1.BestCpu() / bm.BestCpu();
  state.counters["two_thread_speedup"] = ours1.Best() / ours2.Best();
  state.counters["ours_ms"] = ours1.Best();
  state.counters["bm_ms"] = bm.Best();
  state.counters["sgbm_ms"] = methods[2].Best();
  state.counters["bm_bad_pct"] = 100 * bm.error.bad_rate();
  state.counters["sgbm_bad_pct"] = 100 * methods[2].error.bad_rate();
}
// Args: half size (1) or full (0), rounds.
BENCHMARK(BM_DenseAloeTable)
    ->Args({1, 9})
    ->Args({0, 5})
    ->ArgNames({"half", "rounds"})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// One method per benchmark: time per frame by Google Benchmark, error as
// counters. range(0): 0 ours, 1 BM, 2 SGBM, 3 SGBM_3WAY, 4 ours without hole
// filling, 5 ours on 2 threads; range(1): half size.
void BM_DenseAloeMethod(benchmark::State& state) {
  const Scene* s = LoadScene(state.range(1) == 1);
  if (!s) {
    state.SkipWithError("Aloe data missing: run scripts/fetch_samples.sh or set RAVEN_SAMPLES");
    return;
  }
  cv::setNumThreads(1);
  Ours ours(s->num_disparities);
  std::vector<Method> methods = MakeMethods(*s, ours);
  Method& m = methods[state.range(0)];
  state.SetLabel(m.name);
  cv::Mat d = m.run();
  for (auto _ : state) d = m.run();
  const DisparityErrorStats e = raven::dense::EvaluateDisparity(d, s->pair.truth_px, s->bad_threshold);
  state.counters["bad_pct"] = 100 * e.bad_rate();
  state.counters["d1_pct"] = 100 * e.d1_rate();
  state.counters["coverage_pct"] = 100 * e.coverage();
}
BENCHMARK(BM_DenseAloeMethod)
    ->ArgsProduct({{0, 1, 2, 3, 4, 5}, {1, 0}})
    ->ArgNames({"method", "half"})
    ->Unit(benchmark::kMillisecond);

// The frame-rate goal: 640x480, 128 disparities, on 1 and 2 threads
// (range(0)). The frame is Aloe scaled to 640 wide, its middle 480 rows.
void BM_Dense640x480(benchmark::State& state) {
  const Scene* s = LoadScene(false);
  if (!s) {
    state.SkipWithError("Aloe data missing: run scripts/fetch_samples.sh or set RAVEN_SAMPLES");
    return;
  }
  cv::setNumThreads(1);
  static cv::Mat left, right;
  if (left.empty()) {
    const cv::Size scaled(640, static_cast<int>(std::lround(s->pair.left.rows * 640.0 / s->pair.left.cols)));
    cv::Mat l, r;
    cv::resize(s->pair.left, l, scaled, 0, 0, cv::INTER_AREA);
    cv::resize(s->pair.right, r, scaled, 0, 0, cv::INTER_AREA);
    const cv::Rect mid(0, (scaled.height - 480) / 2, 640, 480);
    left = l(mid).clone();
    right = r(mid).clone();
  }
  DenseMatcher ours(OurOptions(128, static_cast<int>(state.range(0))));
  DenseResult result;
  ours.Compute(left, right, result);
  for (auto _ : state) ours.Compute(left, right, result);
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Dense640x480)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

// The scaling and frame-rate goals in one run: the same 640x480 frame on a
// one-thread and a two-thread matcher in interleaved rounds (a shared
// machine's noise hits both alike), best and median frame times, frames per
// second and the speed-up, also with the colour-mapped view a live display
// shows (ColouriseDisparity, as `raven run --dense` would call it).
void BM_Dense640x480Scaling(benchmark::State& state) {
  const Scene* s = LoadScene(false);
  if (!s) {
    state.SkipWithError("Aloe data missing: run scripts/fetch_samples.sh or set RAVEN_SAMPLES");
    return;
  }
  cv::setNumThreads(1);
  const cv::Size scaled(640, static_cast<int>(std::lround(s->pair.left.rows * 640.0 / s->pair.left.cols)));
  cv::Mat l, r;
  cv::resize(s->pair.left, l, scaled, 0, 0, cv::INTER_AREA);
  cv::resize(s->pair.right, r, scaled, 0, 0, cv::INTER_AREA);
  const cv::Rect mid(0, (scaled.height - 480) / 2, 640, 480);
  const cv::Mat left = l(mid).clone(), right = r(mid).clone();
  DenseMatcher one(OurOptions(128, 1)), two(OurOptions(128, 2));
  DenseResult result_one, result_two;
  raven::dense::ColouriseOptions colour;
  colour.min_disparity_px = 0;
  colour.max_disparity_px = 127;
  cv::Mat view;
  const int rounds = static_cast<int>(state.range(0));
  std::vector<double> t1, t2, tv, c1, c2;
  for (auto _ : state) {
    one.Compute(left, right, result_one);
    two.Compute(left, right, result_two);
    for (int i = 0; i < rounds; ++i) {
      auto t = std::chrono::steady_clock::now();
      double cpu = ProcessCpuMs();
      one.Compute(left, right, result_one);
      c1.push_back(ProcessCpuMs() - cpu);
      t1.push_back(Ms(t));
      t = std::chrono::steady_clock::now();
      cpu = ProcessCpuMs();
      two.Compute(left, right, result_two);
      c2.push_back(ProcessCpuMs() - cpu);
      t2.push_back(Ms(t));
      t = std::chrono::steady_clock::now();
      two.Compute(left, right, result_two);
      raven::dense::ColouriseDisparity(result_two.disparity_px, colour, view);
      tv.push_back(Ms(t));
    }
  }
  const auto best = [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); };
  const auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  std::printf("\n640x480, 128 disparities, %d interleaved rounds in this process\n", rounds);
  std::printf("%-28s %8s %8s %9s %9s\n", "configuration", "best ms", "med ms", "best fps", "med fps");
  const auto row = [&](const char* name, const std::vector<double>& v) {
    std::printf("%-28s %8.2f %8.2f %9.1f %9.1f\n", name, best(v), median(v), 1e3 / best(v), 1e3 / median(v));
  };
  row("1 thread", t1);
  row("2 threads", t2);
  row("2 threads + colour view", tv);
  std::printf("1 -> 2 threads speed-up %.2fx best, %.2fx median (goal >= 1.7); 2 threads %.1f fps best, %.1f "
              "median (goal >= 30)\n",
              best(t1) / best(t2), median(t1) / median(t2), 1e3 / best(t2), 1e3 / median(t2));
  // On a machine whose cores are busy with other work the wall clock of
  // two threads says little; the CPU time they use says how much work the
  // split adds (spinning at strip borders included).
  std::printf("process CPU per frame, median: 1 thread %.2f ms (%.1f fps of CPU), 2 threads %.2f ms in all; "
              "the split costs %.0f %% extra work; on two idle cores: ~%.1f fps, ~%.2fx (if the strips balance)\n\n",
              median(c1), 1e3 / median(c1), median(c2), 100 * (median(c2) / median(c1) - 1), 2e3 / median(c2),
              2 * median(c1) / median(c2));
  state.counters["cpu_ms_1_thread"] = median(c1);
  state.counters["cpu_ms_2_threads"] = median(c2);
  state.counters["speedup"] = best(t1) / best(t2);
  state.counters["speedup_median"] = median(t1) / median(t2);
  state.counters["fps_2_threads"] = 1e3 / best(t2);
  state.counters["fps_2_threads_median"] = 1e3 / median(t2);
}
BENCHMARK(BM_Dense640x480Scaling)->Arg(30)->ArgName("rounds")->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
