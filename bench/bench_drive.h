// What the whole-pipeline benchmarks share (pipeline_bench.cc, stopgo_bench.cc):
// a simulated drive rendered once into memory (outside every timed loop), the
// median of timed samples, and StereoBM's disparity range for a rig.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "raven/core/rig.h"
#include "raven/pipeline/raven_pipeline.h"
#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"

namespace raven::bench {

using Clock = std::chrono::steady_clock;

inline double MillisecondsBetween(Clock::time_point t0, Clock::time_point t1) {
  return std::chrono::duration<double, std::milli>(t1 - t0).count();
}

// The median (the mean of the two middle values for an even count); 0 when empty.
inline double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid)));
}

// A simulated drive in memory: the colour pairs the pipelines take, their
// grayscale images for StereoBM, and the nominal rig (what rig.yml records
// and what `raven run` builds the pipeline from).
struct Drive {
  std::string name;
  Rig rig;
  std::vector<cv::Mat> left, right;            // CV_8UC3, BGR
  std::vector<cv::Mat> left_gray, right_gray;  // CV_8UC1
  int stereobm_block_size = 9;                 // odd, pixels
  size_t size() const { return left.size(); }
};

// Renders `frames` frames of a scenario (the drive keeps its start and end
// distances); width, height > 0 override the scenario's size.
inline Drive RenderDrive(const std::string& name, const std::string& scenario, int width,
                         int height, int frames, int stereobm_block_size) {
  sim::SimulationOptions options = sim::ScenarioOptions(scenario);
  if (width > 0 && height > 0) {
    options.width = width;
    options.height = height;
  }
  options.frames = frames;
  sim::Simulator simulator(options);
  Drive d;
  d.name = name;
  d.rig = simulator.NominalRig();
  d.stereobm_block_size = stereobm_block_size;
  sim::RenderedStereoFrame frame;
  for (int f = 0; f < simulator.frame_count(); ++f) {
    simulator.Render(f, &frame);
    d.left.push_back(frame.left.clone());
    d.right.push_back(frame.right.clone());
    cv::Mat gray;
    cv::cvtColor(frame.left, gray, cv::COLOR_BGR2GRAY);
    d.left_gray.push_back(gray.clone());
    cv::cvtColor(frame.right, gray, cv::COLOR_BGR2GRAY);
    d.right_gray.push_back(gray.clone());
  }
  return d;
}

// The disparity range the scene needs, as StereoBM wants it: the largest
// disparity at the nearest range searched (f s / min_range_m, the bound the
// pipelines use), rounded up to a multiple of 16.
inline int StereoBmDisparities(const Rig& rig, double min_range_m) {
  const int needed = static_cast<int>(std::ceil(RigFocalLengthPx(rig) * rig.baseline_m / min_range_m));
  return (needed + 15) / 16 * 16;
}

}  // namespace raven::bench
