// The library file: written atomically, read back bit for bit, and every
// corruption refused with the file and the field named.
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "raven/recognition/library_file.h"
#include "raven/recognition/object_recognizer.h"
#include "recognition_test_util.h"
#include "../testing/temp_dir.h"

namespace raven::recognition {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

const ObjectLibrary& SmallLibrary() {
  static const ObjectLibrary lib = BuildLibrary(testing::ShapeViews(4));
  return lib;
}

TEST(LibraryFile, RoundTripIsExact) {
  raven::testing::TempDir dir;
  const std::string path = dir / "shapes.ravenlib";
  WriteLibraryFile(path, SmallLibrary());
  const ObjectLibrary back = ReadLibraryFile(path);
  EXPECT_EQ(LibraryToJson(back), LibraryToJson(SmallLibrary()));
  ASSERT_EQ(back.views.size(), SmallLibrary().views.size());
  for (size_t i = 0; i < back.views.size(); ++i) {
    EXPECT_EQ(back.views[i].signature.values, SmallLibrary().views[i].signature.values) << i;
    EXPECT_EQ(back.views[i].signature.coverage, SmallLibrary().views[i].signature.coverage) << i;
    EXPECT_EQ(back.views[i].size_px, SmallLibrary().views[i].size_px);
  }
  for (size_t t = 0; t < back.labels.size(); ++t) {
    EXPECT_EQ(back.thresholds[t].single, SmallLibrary().thresholds[t].single);
    EXPECT_EQ(back.thresholds[t].per_scale, SmallLibrary().thresholds[t].per_scale);
  }
  // ... so recognition from the file is recognition from memory.
  ObjectRecognizer a(SmallLibrary()), b(back);
  Recognition ra, rb;
  for (int size : {9, 15}) {
    const cv::Mat image = testing::DrawShape("disc", size, 77);
    a.Recognize(image, cv::Rect(0, 0, size, size), ra);
    b.Recognize(image, cv::Rect(0, 0, size, size), rb);
    EXPECT_EQ(ra.label_index, rb.label_index);
    EXPECT_EQ(ra.score, rb.score);
  }
  // No temporary file is left beside it.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

TEST(LibraryFile, WritingAnInconsistentLibraryIsRefused) {
  ObjectLibrary lib = SmallLibrary();
  lib.thresholds[0].single[1] = -1.0;
  raven::testing::TempDir dir;
  EXPECT_THAT([&] { WriteLibraryFile(dir / "bad.ravenlib", lib); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("thresholds[0].single[1]")));
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.ravenlib"));
}

struct Corruption {
  std::string name;
  std::function<void(json&)> edit;
  std::string field;  // expected in the message
};

class CorruptLibraryFile : public ::testing::TestWithParam<Corruption> {};

TEST_P(CorruptLibraryFile, IsRefusedNamingTheFileAndTheField) {
  json j = LibraryToJson(SmallLibrary());
  GetParam().edit(j);
  raven::testing::TempDir dir;
  const std::string path = dir / "corrupt.ravenlib";
  std::ofstream(path) << j.dump();
  try {
    ReadLibraryFile(path);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    EXPECT_THAT(e.what(), HasSubstr(GetParam().field));
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line";
  }
}

INSTANTIATE_TEST_SUITE_P(
    Fields, CorruptLibraryFile,
    ::testing::Values(
        Corruption{"WrongFormat", [](json& j) { j["format"] = "something-else"; }, "format"},
        Corruption{"FutureVersion", [](json& j) { j["version"] = 2; }, "version: this raven reads version 1"},
        Corruption{"MissingViews", [](json& j) { j.erase("views"); }, "views: missing"},
        Corruption{"BadPlanes", [](json& j) { j["signature"]["planes"] = "rgb"; }, "signature.planes"},
        Corruption{"OtherWarpSize", [](json& j) { j["signature"]["size_px"] = 32; }, "signature.size_px"},
        Corruption{"UnsortedLabels", [](json& j) { std::swap(j["labels"][0], j["labels"][1]); },
                   "labels[1].name"},
        Corruption{"NegativeThreshold", [](json& j) { j["labels"][2]["thresholds"][3] = -0.5; },
                   "labels[2].thresholds[3]"},
        Corruption{"ShortScaleThresholds", [](json& j) { j["labels"][0]["scale_thresholds"][1].erase(0); },
                   "labels[0].scale_thresholds[1]"},
        Corruption{"UnknownViewLabel", [](json& j) { j["views"][5]["label"] = "triangle"; },
                   "views[5].label: 'triangle' is not one of the labels"},
        Corruption{"BadAspect", [](json& j) { j["views"][0]["aspect"] = "3"; }, "views[0].aspect"},
        Corruption{"ShortValues", [](json& j) { j["views"][3]["values"].erase(0); },
                   "views[3].values: expected 425 numbers for aspect 1"},
        Corruption{"ValueOutOfRange", [](json& j) { j["views"][1]["values"][7] = 1.5; }, "views[1].values[7]"},
        Corruption{"TextValue", [](json& j) { j["views"][1]["coverage"][2] = "x"; }, "views[1].coverage[2]"},
        Corruption{"BadSize", [](json& j) { j["views"][2]["size_px"] = 0; }, "views[2].size_px"},
        Corruption{"LabelWithoutViews",
                   [](json& j) {
                     json kept = json::array();
                     for (const json& v : j["views"])
                       if (v["label"] != "disc") kept.push_back(v);
                     j["views"] = kept;
                   },
                   "'disc' has no views"}),
    [](const ::testing::TestParamInfo<Corruption>& info) { return info.param.name; });

TEST(LibraryFile, NotJsonOrMissingIsRefusedNamingTheFile) {
  raven::testing::TempDir dir;
  const std::string path = dir / "garbage.ravenlib";
  std::ofstream(path) << "{\"format\": \"raven-object-library\", ";
  EXPECT_THAT([&] { ReadLibraryFile(path); },
              ::testing::ThrowsMessage<std::runtime_error>(HasSubstr(path + ": not a raven object library")));
  EXPECT_THAT([&] { ReadLibraryFile(dir / "absent.ravenlib"); },
              ::testing::ThrowsMessage<std::runtime_error>(HasSubstr("absent.ravenlib: cannot read")));
}

}  // namespace
}  // namespace raven::recognition
