// `raven eval` end to end: the binary run through the shell, as users and
// scripts run it (exit status, one-line errors, the files it writes).
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "eval_test_util.h"
#include "raven/eval/plots.h"

namespace raven::eval {
namespace {

using testing::AsDetections;
using testing::ReadAll;
using testing::ScratchDir;
using testing::StandardDrive;
using ::testing::HasSubstr;
using ::testing::Not;

namespace fs = std::filesystem;

const std::string kRaven = RAVEN_BINARY_DIR "/raven";

struct RunResult {
  int status = -1;
  std::string out, err;
};

// Runs `raven ARGS` with stdout and stderr captured in dir. prefix goes
// before the command (environment settings).
RunResult Raven(const ScratchDir& dir, const std::string& args, const std::string& prefix = "") {
  const fs::path out = dir.path() / "stdout.txt", err = dir.path() / "stderr.txt";
  const std::string command = prefix + " '" + kRaven + "' " + args + " >'" + out.string() + "' 2>'" +
                              err.string() + "' </dev/null";
  const int raw = std::system(command.c_str());
  RunResult r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = ReadAll(out);
  r.err = ReadAll(err);
  return r;
}

void WriteLines(const fs::path& path, const std::vector<nlohmann::json>& records) {
  std::ofstream out(path);
  for (const auto& r : records) out << r.dump() << "\n";
}

template <typename Frames>
void WriteFrames(const fs::path& path, const Frames& frames) {
  std::vector<nlohmann::json> records;
  for (const auto& f : frames) records.push_back(ToJson(f));
  WriteLines(path, records);
}

size_t CountLines(const std::string& s) { return static_cast<size_t>(std::count(s.begin(), s.end(), '\n')); }

// Shell-quoted path (built with += : GCC 12 warns falsely, -Wrestrict, on
// "literal" + std::string&&).
std::string Q(const fs::path& p) {
  std::string q = "'";
  q += p.string();
  q += "'";
  return q;
}

TEST(CmdEvalTest, HelpExitsZeroAndTeachesTheFlags) {
  ScratchDir dir("help");
  const RunResult r = Raven(dir, "eval --help");
  EXPECT_EQ(r.status, 0);
  for (const char* flag : {"--truth", "--detections", "--name", "--out", "--targets", "--window",
                           "--disparity-tolerance-px", "--containment", "--correspondence", "--no-plots",
                           "--quiet"})
    EXPECT_THAT(r.out, HasSubstr(flag));
  EXPECT_THAT(r.out, HasSubstr("default"));
}

TEST(CmdEvalTest, MissingTruthFileIsAUsageError) {
  ScratchDir dir("missing");
  WriteFrames(dir.path() / "d.jsonl", AsDetections(StandardDrive()));
  const RunResult r = Raven(dir, "eval --truth " + Q(dir.path() / "nope.jsonl") + " --detections " +
                                     Q(dir.path() / "d.jsonl") + " --out " + Q(dir.path() / "report"));
  EXPECT_TRUE(r.status == 2 || r.status == 1) << r.status;
  EXPECT_EQ(CountLines(r.err), 1u) << r.err;
  EXPECT_THAT(r.err, HasSubstr("nope.jsonl"));
  EXPECT_FALSE(fs::exists(dir.path() / "report"));
}

TEST(CmdEvalTest, MalformedJsonLineIsOneLineNamingFileAndLine) {
  ScratchDir dir("malformed");
  const std::vector<TruthFrame> truth = StandardDrive();
  WriteFrames(dir.path() / "truth.jsonl", truth);
  {
    std::vector<DetectionFrame> dets = AsDetections(truth);
    std::ofstream out(dir.path() / "det.jsonl");
    out << ToJson(dets[0]).dump() << "\n" << ToJson(dets[1]).dump() << "\n";
    out << "{\"frame\": 2, \"objects\": [ {\"bbox\": [1, 2, 3]\n";  // line 3: cut short
  }
  const RunResult r = Raven(dir, "eval --truth " + Q(dir.path() / "truth.jsonl") + " --detections " +
                                     Q(dir.path() / "det.jsonl") + " --out " + Q(dir.path() / "report"));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(CountLines(r.err), 1u) << r.err;
  EXPECT_THAT(r.err, HasSubstr("det.jsonl:3:"));

  // A bad field in the truth: the reader's message, file:line: field.
  {
    std::ofstream out(dir.path() / "truth.jsonl", std::ios::app);
    out << "{\"frame\": 40, \"objects\": [{\"id\": \"x\", \"label\": \"stop\", \"bbox\": [1, 2, 3]}]}\n";
  }
  const RunResult t = Raven(dir, "eval --truth " + Q(dir.path() / "truth.jsonl") + " --detections " +
                                     Q(dir.path() / "det.jsonl") + " --out " + Q(dir.path() / "report"));
  EXPECT_EQ(t.status, 1);
  EXPECT_EQ(CountLines(t.err), 1u) << t.err;
  EXPECT_THAT(t.err, HasSubstr("truth.jsonl:41: objects[0].bbox"));
}

TEST(CmdEvalTest, DetectionsFrameNotInTheTruthNamesTheFrame) {
  ScratchDir dir("extra_frame");
  const std::vector<TruthFrame> truth = StandardDrive();
  WriteFrames(dir.path() / "truth.jsonl", truth);
  std::vector<DetectionFrame> dets = AsDetections(truth);
  dets.push_back(DetectionFrame{77, 0, {}});
  WriteFrames(dir.path() / "det.jsonl", dets);
  const RunResult r = Raven(dir, "eval --truth " + Q(dir.path() / "truth.jsonl") + " --detections " +
                                     Q(dir.path() / "det.jsonl") + " --out " + Q(dir.path() / "report"));
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(CountLines(r.err), 1u) << r.err;
  EXPECT_THAT(r.err, HasSubstr("det.jsonl"));
  EXPECT_THAT(r.err, HasSubstr("frame 77"));
}

TEST(CmdEvalTest, BadFlagValuesAreUsageErrors) {
  ScratchDir dir("flags");
  const std::vector<TruthFrame> truth = StandardDrive();
  WriteFrames(dir.path() / "truth.jsonl", truth);
  WriteFrames(dir.path() / "d.jsonl", AsDetections(truth));
  const std::string base = "eval --truth " + Q(dir.path() / "truth.jsonl") + " --detections " +
                           Q(dir.path() / "d.jsonl") + " --out " + Q(dir.path() / "report") + " ";
  for (const char* bad : {"--containment 0", "--containment 2", "--window -1", "--disparity-tolerance-px -1",
                          "--correspondence depth", "--name a --name b",
                          "--detections /dev/null --detections /dev/null"}) {
    const RunResult r = Raven(dir, base + bad);
    EXPECT_EQ(r.status, 2) << bad << ": " << r.err;
    EXPECT_EQ(CountLines(r.err), 1u) << bad << ": " << r.err;
  }
  // A target label that never occurs: refused rather than an empty report.
  const RunResult typo = Raven(dir, base + "--targets stpo --no-plots");
  EXPECT_EQ(typo.status, 1);
  EXPECT_THAT(typo.err, HasSubstr("stpo"));
}

TEST(CmdEvalTest, SelfEvaluationWritesTheReport) {
  ScratchDir dir("self");
  const std::vector<TruthFrame> truth = StandardDrive();
  WriteFrames(dir.path() / "truth.jsonl", truth);
  WriteFrames(dir.path() / "raven.jsonl", AsDetections(truth));
  const fs::path report = dir.path() / "report" / "nested";
  const RunResult r = Raven(dir, "eval --truth " + Q(dir.path() / "truth.jsonl") + " --detections " +
                                     Q(dir.path() / "raven.jsonl") + " --out " + Q(report) + " --no-plots");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_THAT(r.out, HasSubstr("stop-1"));
  EXPECT_THAT(r.out, HasSubstr("overall"));
  EXPECT_THAT(r.out, HasSubstr("raven"));
  const nlohmann::json j = nlohmann::json::parse(ReadAll(report / "metrics.json"));
  EXPECT_EQ(j["pipelines"][0]["name"], "raven");
  EXPECT_EQ(j["pipelines"][0]["overall"]["confidence"], 1.0);
  EXPECT_EQ(j["pipelines"][0]["phantoms"]["total"], 0);
  EXPECT_EQ(j["pipelines"][0]["overall"]["errors"]["range"]["mean_abs"], 0.0);
  EXPECT_THAT(ReadAll(report / "report.html"), HasSubstr("--no-plots"));

  // --quiet prints nothing.
  const RunResult q = Raven(dir, "eval --quiet --no-plots --truth " + Q(dir.path() / "truth.jsonl") +
                                     " --detections " + Q(dir.path() / "raven.jsonl") + " --out " + Q(report));
  EXPECT_EQ(q.status, 0);
  EXPECT_EQ(q.out, "");
}

TEST(CmdEvalTest, TwoPipelinesSideBySideWithPlots) {
  ScratchDir dir("two");
  const std::vector<TruthFrame> truth = StandardDrive();
  WriteFrames(dir.path() / "truth.jsonl", truth);
  WriteFrames(dir.path() / "a.jsonl", AsDetections(truth));
  WriteFrames(dir.path() / "b.jsonl", AsDetections(truth, [](Detection& d) {
                for (double& c : d.position_m) c *= 1.05;
              }));
  const fs::path report = dir.path() / "report";
  const RunResult r = Raven(dir, "eval --truth " + Q(dir.path() / "truth.jsonl") + " --detections " +
                                     Q(dir.path() / "a.jsonl") + " --detections " + Q(dir.path() / "b.jsonl") +
                                     " --name raven --name stopgo --out " + Q(report));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("raven"));
  EXPECT_THAT(r.out, HasSubstr("stopgo"));
  EXPECT_THAT(r.out, HasSubstr("5.00"));
  const nlohmann::json j = nlohmann::json::parse(ReadAll(report / "metrics.json"));
  ASSERT_EQ(j["pipelines"].size(), 2u);
  EXPECT_EQ(j["pipelines"][1]["name"], "stopgo");
  const std::string html = ReadAll(report / "report.html");
  if (FindExecutable("gnuplot").empty()) {
    EXPECT_THAT(r.err, HasSubstr("gnuplot"));
    GTEST_SKIP() << "gnuplot is not installed: plot files not checked";
  }
  EXPECT_EQ(r.err, "");
  EXPECT_THAT(html, HasSubstr("<img src=\"confidence_vehicle-1.png\""));
  EXPECT_TRUE(testing::HasPngSignature(report / "confidence_vehicle-1.png"));
  EXPECT_TRUE(testing::HasPngSignature(report / "error_height_yield-1.png"));
}

TEST(CmdEvalTest, WithoutGnuplotWarnsOnceAndStillWritesTheReport) {
  ScratchDir dir("no_gnuplot");
  const std::vector<TruthFrame> truth = StandardDrive();
  WriteFrames(dir.path() / "truth.jsonl", truth);
  WriteFrames(dir.path() / "d.jsonl", AsDetections(truth));
  const fs::path report = dir.path() / "report";
  // An empty PATH: gnuplot cannot be found (raven itself is given by path).
  const RunResult r = Raven(dir, "eval --truth " + Q(dir.path() / "truth.jsonl") + " --detections " +
                                     Q(dir.path() / "d.jsonl") + " --out " + Q(report),
                            "PATH=" + (dir.path() / "empty-path").string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(CountLines(r.err), 1u) << r.err;
  EXPECT_THAT(r.err, HasSubstr("gnuplot"));
  EXPECT_TRUE(fs::exists(report / "metrics.json"));
  EXPECT_THAT(ReadAll(report / "report.html"), HasSubstr("gnuplot is not installed"));
  for (const auto& e : fs::directory_iterator(report)) EXPECT_NE(e.path().extension(), ".png");
}

}  // namespace
}  // namespace raven::eval
