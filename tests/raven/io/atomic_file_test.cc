#include "raven/io/atomic_file.h"

#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "../testing/temp_dir.h"

namespace raven {
namespace {

std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

size_t CountEntries(const std::filesystem::path& dir) {
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

TEST(AtomicFile, CommitReplacesTheTargetWhole) {
  testing::TempDir dir;
  const auto target = dir.path() / "metrics.json";
  WriteFileAtomically(target, "old");
  {
    AtomicFile file(target);
    file.stream() << "new contents";
    // Until the commit, readers still see the old file.
    EXPECT_EQ(Slurp(target), "old");
    file.Commit();
  }
  EXPECT_EQ(Slurp(target), "new contents");
  EXPECT_EQ(CountEntries(dir.path()), 1u);  // no temporary left behind
}

TEST(AtomicFile, AbandonedWriteLeavesNothing) {
  testing::TempDir dir;
  const auto target = dir.path() / "report.html";
  {
    AtomicFile file(target);
    file.stream() << "half a report";
  }  // e.g. an exception unwound past it
  EXPECT_FALSE(std::filesystem::exists(target));
  EXPECT_EQ(CountEntries(dir.path()), 0u);
}

TEST(AtomicFile, UnwritableFolderNamesThePath) {
  try {
    AtomicFile file("/nonexistent-folder/x.json");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-folder/x.json"), std::string::npos);
  }
}

TEST(AtomicFile, ImagesAreWrittenThroughATemporaryOfTheSameType) {
  testing::TempDir dir;
  const auto target = dir.path() / "frame.png";
  cv::Mat image(5, 7, CV_8UC3, cv::Scalar(1, 2, 3));
  WriteImageAtomically(target, image);
  const cv::Mat back = cv::imread(target.string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(cv::norm(back, image, cv::NORM_INF), 0.0);
  EXPECT_EQ(CountEntries(dir.path()), 1u);
  EXPECT_THROW(WriteImageAtomically(dir.path() / "no-such" / "x.png", image), std::runtime_error);
}

}  // namespace
}  // namespace raven
