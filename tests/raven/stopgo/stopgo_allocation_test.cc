// "Allocate once per resolution, not per frame" (STYLE.md): once warm,
// building the feature tables (Figure A.2), correspondence, validation,
// clustering and the whole StopGoPipeline::Process do not touch the heap.
// Counts operator new (std::vector and everything else; cv::Mat buffers
// too: OpenCV's default allocator creates each buffer's header with new).
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "../testing/counting_new.h"

#include "raven/sim/simulate.h"
#include "raven/stopgo/stopgo_pipeline.h"

using raven::testing::g_allocations;
using raven::testing::g_counting;

namespace raven::stopgo {
namespace {

class StopGoAllocation : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sim::SimulationOptions options = sim::ScenarioOptions("ideal");
    options.aa = 1;
    sim::Simulator simulator(options);
    rig_ = new Rig(simulator.NominalRig());
    frames_ = new std::vector<sim::RenderedStereoFrame>();
    for (int f : {20, 40, 55}) {
      sim::RenderedStereoFrame frame;
      simulator.Render(f, &frame);
      frames_->push_back(frame);
    }
  }
  static void TearDownTestSuite() {
    delete frames_;
    delete rig_;
  }
  static Rig* rig_;
  static std::vector<sim::RenderedStereoFrame>* frames_;
};
Rig* StopGoAllocation::rig_ = nullptr;
std::vector<sim::RenderedStereoFrame>* StopGoAllocation::frames_ = nullptr;

TEST_F(StopGoAllocation, CounterSeesAllocations) {
  g_allocations = 0;
  g_counting = true;
  cv::Mat probe(8, 8, CV_8UC3);
  std::vector<int> v(10);
  g_counting = false;
  EXPECT_GE(g_allocations.load(), 2);
}

TEST_F(StopGoAllocation, AWarmFrameDoesNotAllocate) {
  for (ContrastScheme scheme : {ContrastScheme::kFullContrast, ContrastScheme::kColourContrast}) {
    for (bool tolerance : {false, true}) {
      StopGoPipelineOptions options;
      options.features.scheme = scheme;
      options.correspondence.class_tolerance = tolerance;
      StopGoPipeline pipeline(*rig_, options);
      PipelineFrameResult result;
      // Warm up on every frame: the buffers reach the largest size.
      g_allocations = 0;
      g_counting = true;
      for (const sim::RenderedStereoFrame& f : *frames_) pipeline.Process(f.left, f.right, result);
      g_counting = false;
      EXPECT_GT(g_allocations.load(), 0) << "the warm-up pass allocates the buffers";
      for (int pass = 0; pass < 2; ++pass) {
        for (const sim::RenderedStereoFrame& f : *frames_) {
          g_allocations = 0;
          g_counting = true;
          pipeline.Process(f.left, f.right, result);
          g_counting = false;
          EXPECT_EQ(g_allocations.load(), 0) << ContrastSchemeName(scheme) << " tolerance " << tolerance;
          EXPECT_GT(result.counts.corresponded, 0);
        }
      }
    }
  }
}

TEST_F(StopGoAllocation, FeatureTableBuildDoesNotAllocateOnceWarm) {
  ContrastOptions options;
  options.scheme = ContrastScheme::kFullContrast;
  FeatureSet a, b;
  ContrastWorkspace ws;
  ExtractContrastFeatures((*frames_)[0].right, options, a, ws);
  ExtractContrastFeatures((*frames_)[2].right, options, b, ws);
  FeatureTable table;
  table.Build(a);
  table.Build(b);
  g_allocations = 0;
  g_counting = true;
  table.Build(a);
  table.Build(b);
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GT(table.size(), 0);
}

}  // namespace
}  // namespace raven::stopgo
