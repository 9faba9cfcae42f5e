// The fuzzers' seed corpora and every past finding, replayed through the
// same target functions with the ordinary compiler (and under ASan + UBSan
// in the sanitizer build): a finding of scripts/fuzz.sh, once fixed, is
// copied into fuzz/regressions/<target>/ and stays fixed.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "targets.h"

namespace raven::fuzz {
namespace {

namespace fs = std::filesystem;

struct Target {
  const char* name;  // the folder under fuzz/corpus and fuzz/regressions
  std::string (*run)(const uint8_t*, size_t);
};

class FuzzReplay : public ::testing::TestWithParam<Target> {};

TEST_P(FuzzReplay, CorpusAndRegressionsHoldTheInvariants) {
  const fs::path root = fs::path(RAVEN_SOURCE_DIR) / "fuzz";
  int files = 0;
  for (const char* kind : {"corpus", "regressions"}) {
    const fs::path dir = root / kind / GetParam().name;
    if (!fs::is_directory(dir)) continue;
    std::vector<fs::path> paths;
    for (const auto& entry : fs::directory_iterator(dir))
      if (entry.is_regular_file()) paths.push_back(entry.path());
    std::sort(paths.begin(), paths.end());
    for (const fs::path& path : paths) {
      std::ifstream in(path, std::ios::binary);
      const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                       std::istreambuf_iterator<char>());
      std::string violation;
      try {
        violation = GetParam().run(bytes.data(), bytes.size());
      } catch (const std::exception& e) {
        violation = std::string("exception escaped: ") + e.what();
      }
      EXPECT_EQ(violation, "") << path;
      ++files;
    }
  }
  EXPECT_GT(files, 0) << "no seed corpus under " << root / "corpus" / GetParam().name;
}

INSTANTIATE_TEST_SUITE_P(Targets, FuzzReplay,
                         ::testing::Values(Target{"rig_file", FuzzRigFile},
                                           Target{"truth_lines", FuzzTruthLines},
                                           Target{"detection_lines", FuzzDetectionLines},
                                           Target{"image_source", FuzzImageSource},
                                           Target{"pipeline", FuzzPipeline}),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace raven::fuzz
