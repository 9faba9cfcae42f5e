#include "raven/io/records.h"

#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../testing/temp_dir.h"

namespace raven {
namespace {

using ::testing::HasSubstr;

TruthFrame SampleTruth(int64_t index) {
  TruthFrame f;
  f.frame = index;
  f.objects.push_back({"stop-1", "stop", {71, 40, 6, 6}, {2.5, 0.6, 41.0}, {0.75, 0.75}, 1.9});
  f.objects.push_back({"suv-1", "vehicle", {60, 50, 20, 15}, {0.2, -0.6, 45.0}, {1.9, 1.8}, 1.7});
  return f;
}

void WriteLines(const std::string& path, const std::vector<std::string>& lines) {
  std::ofstream out(path);
  for (const auto& l : lines) out << l << "\n";
}

TEST(Records, TruthRoundTripsThroughJsonLines) {
  testing::TempDir dir;
  const std::string path = dir / "truth.jsonl";
  {
    std::ofstream out(path);
    for (int i = 0; i < 3; ++i) WriteJsonLine(out, ToJson(SampleTruth(i)));
  }
  const auto frames = ReadTruthFile(path);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[2].frame, 2);
  ASSERT_EQ(frames[0].objects.size(), 2u);
  EXPECT_EQ(frames[0].objects[0].id, "stop-1");
  EXPECT_EQ(frames[0].objects[1].label, "vehicle");
  EXPECT_DOUBLE_EQ(frames[0].objects[0].position_m[2], 41.0);
  EXPECT_DOUBLE_EQ(frames[0].objects[0].bbox.w, 6.0);
}

TEST(Records, DetectionsKeepNullLabelsAndExtraKeys) {
  const nlohmann::json j = nlohmann::json::parse(
      R"({"frame": 0, "latency_ms": 0.31, "track": 3, "objects": [
          {"bbox": [70, 41, 7, 6], "disparity_px": 1.95, "position_m": [2.49, 0.61, 40.2],
           "size_m": [0.81, 0.70], "label": null, "label_score": 0.0, "score": 0.88, "extra": 1}]})");
  const DetectionFrame f = DetectionFrameFromJson(j);
  ASSERT_EQ(f.objects.size(), 1u);
  EXPECT_FALSE(f.objects[0].label.has_value());
  EXPECT_DOUBLE_EQ(f.latency_ms, 0.31);
  const nlohmann::json back = ToJson(f);
  EXPECT_TRUE(back["objects"][0]["label"].is_null());
  EXPECT_EQ(DetectionFrameFromJson(back).objects[0].bbox.x, 70);
}

struct BadLine {
  std::string name, line, expected;
  friend void PrintTo(const BadLine& b, std::ostream* os) { *os << b.name; }
};

// JSON-lines records are one line each: fold the readable multi-line literals.
std::string OneLine(std::string s) {
  std::erase(s, '\n');
  return s;
}

class MalformedTruth : public ::testing::TestWithParam<BadLine> {};

TEST_P(MalformedTruth, ErrorNamesFileLineAndField) {
  testing::TempDir dir;
  const std::string path = dir / "truth.jsonl";
  WriteLines(path, {ToJson(SampleTruth(0)).dump(), OneLine(GetParam().line)});
  try {
    ReadTruthFile(path);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + ":2: "));
    EXPECT_THAT(e.what(), HasSubstr(GetParam().expected));
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line";
  }
}

INSTANTIATE_TEST_SUITE_P(
    Lines, MalformedTruth,
    ::testing::Values(
        BadLine{"TruncatedMidLine", R"({"frame": 1, "objects": [{"id": "a", "lab)", "malformed JSON"},
        BadLine{"NotAnObject", "[1, 2, 3]", "expected an object"},
        BadLine{"MissingFrame", R"({"objects": []})", "frame: missing"},
        BadLine{"OutOfOrder", R"({"frame": 0, "objects": []})", "does not follow frame 0"},
        BadLine{"BadBox",
                R"({"frame": 1, "objects": [{"id": "a", "label": "stop", "bbox": [1, 2, 3],
                   "position_m": [0, 0, 1], "size_m": [1, 1], "disparity_px": 1}]})",
                "objects[0].bbox: expected 4 numbers"},
        BadLine{"NonNumber",
                R"({"frame": 1, "objects": [{"id": "a", "label": "stop", "bbox": [1, 2, 3, 4],
                   "position_m": [0, "x", 1], "size_m": [1, 1], "disparity_px": 1}]})",
                "objects[0].position_m[1]: expected a number"},
        BadLine{"MissingId",
                R"({"frame": 1, "objects": [{"label": "stop", "bbox": [1, 2, 3, 4],
                   "position_m": [0, 0, 1], "size_m": [1, 1], "disparity_px": 1}]})",
                "objects[0].id: missing"}),
    [](const auto& info) { return info.param.name; });

TEST(Records, EnormousLineIsRefusedBeforeParsing) {
  testing::TempDir dir;
  const std::string path = dir / "det.jsonl";
  WriteLines(path, {R"({"frame": 0, "objects": []})", std::string(5000, ' ') + "{}"});
  JsonLinesOptions options;
  options.max_line_bytes = 1000;
  try {
    ReadDetectionsFile(path, options);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(":2: line longer than 1000 bytes"));
  }
}

TEST(Records, BlankLinesAndCrlfAreTolerated) {
  testing::TempDir dir;
  const std::string path = dir / "det.jsonl";
  WriteLines(path, {R"({"frame": 0, "objects": []})" "\r", "", R"({"frame": 3, "objects": []})"});
  const auto frames = ReadDetectionsFile(path);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[1].frame, 3);
}

TEST(Records, MissingFileNamesIt) {
  EXPECT_THROW(ReadTruthFile("/no/such/truth.jsonl"), std::runtime_error);
}

}  // namespace
}  // namespace raven
