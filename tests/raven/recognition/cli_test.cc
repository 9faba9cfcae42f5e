// `raven library` and `raven recognize` end to end (CONTRACT "Object library
// and recognition"): the binary run through the shell, as users run it.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../testing/run_command.h"
#include "../testing/temp_dir.h"

namespace raven::recognition {
namespace {

namespace fs = std::filesystem;
using raven::testing::CountLines;
using raven::testing::RunRaven;
using raven::testing::TempDir;
using ::testing::HasSubstr;

const std::vector<std::string> kSigns = {"crosswalk", "do-not-enter", "merge-left", "stop", "yield"};

std::vector<std::string> Lines(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) out.push_back(line);
  return out;
}

TEST(LibraryCli, ViewsBuildRecognizeRoundTrip) {
  TempDir dir;
  const std::string views = dir / "views", lib = dir / "small.ravenlib";
  auto r = RunRaven("library views --out " + views + " --views-per-label 3 --quiet");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(r.out, "");
  std::string images;
  int count = 0;
  for (const std::string& sign : kSigns) {
    ASSERT_TRUE(fs::is_directory(fs::path(views) / sign)) << sign;
    for (const auto& e : fs::directory_iterator(fs::path(views) / sign)) {
      // (Two appends: GCC 12 warns falsely (-Wrestrict) on "lit" + string&&.)
      images += ' ';
      images += e.path().string();
      ++count;
    }
  }
  EXPECT_EQ(count, 15);

  r = RunRaven("library build --images " + views + " --out " + lib);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("5 labels, 15 views"));
  ASSERT_TRUE(fs::exists(lib));

  // Each view is in the library: it must come back with its own label.
  r = RunRaven("recognize --library " + lib + images);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const std::vector<std::string> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 15u);
  for (const std::string& line : lines) {
    const nlohmann::json j = nlohmann::json::parse(line);
    ASSERT_TRUE(j.contains("image") && j.contains("label") && j.contains("score")) << line;
    EXPECT_EQ(j.size(), 3u) << line;
    const std::string image = j["image"];
    const std::string folder = fs::path(image).parent_path().filename().string();
    ASSERT_TRUE(j["label"].is_string()) << line;
    EXPECT_EQ(j["label"], folder) << line;
    EXPECT_GE(j["score"].get<double>(), 0.0);
    EXPECT_LE(j["score"].get<double>(), 1.0);
  }
}

TEST(LibraryCli, DefaultLibraryLabelsSignsAndRejectsAnUnknownOne) {
  TempDir dir;
  const std::string report = dir / "report";
  const std::string lib = RAVEN_BINARY_DIR "/signs.ravenlib";
  auto r = RunRaven("library eval --library " + lib + " --out " + report +
                    " --images-per-sign 1 --no-baseline --save-images --quiet");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_TRUE(fs::exists(fs::path(report) / "metrics.json"));
  EXPECT_TRUE(fs::exists(fs::path(report) / "table.md"));
  const nlohmann::json metrics = nlohmann::json::parse(raven::testing::ReadWhole(fs::path(report) / "metrics.json"));
  EXPECT_EQ(metrics["library_labels"].size(), 5u);
  // A 10 m stop sign and a 10 m one-way sign (not in the library; its 3:1
  // box has no template at all).
  const fs::path stop_dir = fs::path(report) / "images" / "010m" / "stop";
  const fs::path oneway_dir = fs::path(report) / "images" / "010m" / "one-way";
  ASSERT_TRUE(fs::is_directory(stop_dir));
  const std::string stop = fs::directory_iterator(stop_dir)->path().string();
  const std::string oneway = fs::directory_iterator(oneway_dir)->path().string();
  r = RunRaven("recognize --library " + lib + " " + stop + " " + oneway);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const std::vector<std::string> lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 2u);
  const nlohmann::json a = nlohmann::json::parse(lines[0]), b = nlohmann::json::parse(lines[1]);
  EXPECT_EQ(a["image"], stop);
  EXPECT_EQ(a["label"], "stop");
  EXPECT_GT(a["score"].get<double>(), 0.0);
  EXPECT_TRUE(b["label"].is_null()) << lines[1];
  EXPECT_EQ(b["score"].get<double>(), 0.0);
}

// The evaluation's report: both methods in the same run and, with gnuplot,
// one threshold-characteristic PNG per library sign (Figures 4.32-4.36).
TEST(LibraryCli, EvalReportsTheBaselineAndDrawsThresholdCurves) {
  TempDir dir;
  const std::string report = dir / "report";
  auto r = RunRaven("library eval --out " + report + " --views-per-label 12 --images-per-sign 1 --quiet");
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const nlohmann::json metrics = nlohmann::json::parse(raven::testing::ReadWhole(fs::path(report) / "metrics.json"));
  std::vector<std::string> methods;
  for (const auto& m : metrics["methods"]) {
    methods.push_back(m["name"]);
    EXPECT_EQ(m["cells"].size(), 27u) << m["name"];  // 9 signs x 3 distances
    EXPECT_GT(m["us_per_object"].get<double>(), 0.0) << m["name"];
  }
  EXPECT_THAT(methods, ::testing::IsSupersetOf({"nf-per-scale", "nf-single", "ncc"}));
  std::vector<std::string> curve_methods;
  for (const auto& c : metrics["curves"]) curve_methods.push_back(c["method"]);
  EXPECT_EQ(std::count(curve_methods.begin(), curve_methods.end(), "ncc"), 5);
  if (!fs::exists("/usr/bin/gnuplot") && !fs::exists("/usr/local/bin/gnuplot"))
    GTEST_SKIP() << "gnuplot is not installed: no threshold plots to check";
  for (const std::string& sign : kSigns) {
    const fs::path png = fs::path(report) / ("thresholds_" + sign + ".png");
    ASSERT_TRUE(fs::exists(png)) << png;
    const std::string bytes = raven::testing::ReadWhole(png);
    ASSERT_GT(bytes.size(), 1000u) << png;
    EXPECT_EQ(bytes.substr(1, 3), "PNG") << png;
  }
  // No temporary folder is left behind.
  for (const auto& e : fs::directory_iterator(report))
    EXPECT_NE(e.path().filename().string().front(), '.') << e.path();
}

TEST(LibraryCli, ErrorsAreOneLineAndTheRightExitStatus) {
  TempDir dir;
  // Usage errors: exit 2.
  auto r = RunRaven("recognize --library " + dir / "absent.ravenlib" + " " + dir / "x.png");
  EXPECT_EQ(r.exit_status, 2);
  r = RunRaven("library build --images " + dir.path().string() + " --out " + dir / "l" + " --margin 3");
  EXPECT_EQ(r.exit_status, 2);
  r = RunRaven("library");
  EXPECT_EQ(r.exit_status, 2);
  // Failures: exit 1 with one line naming the file.
  const std::string garbage = dir / "garbage.ravenlib";
  std::ofstream(garbage) << "[1, 2, 3]";
  const std::string image = dir / "object.png";
  std::ofstream(image) << "not an image";
  r = RunRaven("recognize --library " + garbage + " " + image);
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr(garbage));
  r = RunRaven("library build --images " + dir.path().string() + " --out " + dir / "l.ravenlib");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("no label folders"));
  // A valid (small) library and an unreadable image.
  const std::string views = dir / "views", lib = dir / "tiny.ravenlib";
  ASSERT_EQ(RunRaven("library views --out " + views + " --views-per-label 2 --quiet").exit_status, 0);
  ASSERT_EQ(RunRaven("library build --images " + views + " --out " + lib + " --quiet").exit_status, 0);
  r = RunRaven("recognize --library " + lib + " " + image);
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  // One line naming the file (source/image_file.h says why it was refused).
  EXPECT_THAT(r.err, HasSubstr(image + ": "));
}

TEST(LibraryCli, HelpDescribesEveryFlag) {
  auto r = RunRaven("library build --help");
  EXPECT_EQ(r.exit_status, 0);
  for (const char* flag : {"--images", "--out", "--planes", "--mode", "--margin", "--no-chromaticity"})
    EXPECT_THAT(r.out, HasSubstr(flag));
  r = RunRaven("recognize --help");
  EXPECT_EQ(r.exit_status, 0);
  for (const char* text : {"--library", "--mode", "--threshold-scale", "null", "score"})
    EXPECT_THAT(r.out, HasSubstr(text));
  r = RunRaven("library eval --help");
  EXPECT_EQ(r.exit_status, 0);
  for (const char* text : {"--out", "--library", "--images-per-sign", "--seed", "10,", "gnuplot"})
    EXPECT_THAT(r.out, HasSubstr(text));
}

// `raven run --library LIB` (CONTRACT "Running"): the same detections as
// without a library, each with a label that is null or a library label and
// a label_score in [0, 1] (0 when null); a missing library is a usage error.
TEST(RunWithLibrary, LabelsTheSameDetections) {
  TempDir dir;
  const std::string seq = dir / "seq", plain = dir / "plain.jsonl", labelled = dir / "labelled.jsonl";
  const std::string lib = RAVEN_BINARY_DIR "/signs.ravenlib";
  ASSERT_EQ(RunRaven("simulate --scenario raven --frames 4 --quiet --out " + seq).exit_status, 0);
  auto r = RunRaven("run --sequence " + seq + " --quiet --out " + plain);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  r = RunRaven("run --sequence " + seq + " --quiet --library " + lib + " --out " + labelled);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const std::vector<std::string> a = Lines(raven::testing::ReadWhole(plain));
  const std::vector<std::string> b = Lines(raven::testing::ReadWhole(labelled));
  ASSERT_EQ(a.size(), 4u);
  ASSERT_EQ(b.size(), a.size());
  int objects = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const nlohmann::json ja = nlohmann::json::parse(a[i]), jb = nlohmann::json::parse(b[i]);
    ASSERT_EQ(ja["objects"].size(), jb["objects"].size()) << "frame " << i;
    for (size_t k = 0; k < ja["objects"].size(); ++k) {
      const nlohmann::json& oa = ja["objects"][k];
      const nlohmann::json& ob = jb["objects"][k];
      ++objects;
      EXPECT_EQ(oa["bbox"], ob["bbox"]);
      EXPECT_EQ(oa["position_m"], ob["position_m"]);
      EXPECT_TRUE(oa["label"].is_null());
      const double score = ob["label_score"].get<double>();
      if (ob["label"].is_null()) {
        EXPECT_EQ(score, 0.0);
      } else {
        ASSERT_TRUE(ob["label"].is_string()) << ob;
        EXPECT_THAT(kSigns, ::testing::Contains(ob["label"].get<std::string>()));
        EXPECT_GT(score, 0.0);
        EXPECT_LE(score, 1.0);
      }
    }
  }
  EXPECT_GT(objects, 0);
  r = RunRaven("run --sequence " + seq + " --quiet --library " + dir / "absent.ravenlib");
  EXPECT_EQ(r.exit_status, 2);
  std::ofstream(dir / "bad.ravenlib") << "{}";
  r = RunRaven("run --sequence " + seq + " --quiet --library " + dir / "bad.ravenlib");
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("bad.ravenlib"));
  r = RunRaven("run --help");
  EXPECT_THAT(r.out, HasSubstr("--library"));
}

}  // namespace
}  // namespace raven::recognition
