// `raven simulate` as a program: flags, exit statuses, the folder layout.
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "raven/io/records.h"
#include "raven/io/rig_file.h"

namespace {

namespace fs = std::filesystem;

class ScratchDir {
 public:
  ScratchDir() {
    static int counter = 0;
    path_ = fs::temp_directory_path() /
            ("raven_sim_cli_test_" + std::to_string(::getpid()) + "_" + std::to_string(++counter));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

struct CliRun {
  int status = -1;
  std::string out, err;
};

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int Lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n + (!s.empty() && s.back() != '\n');
}

CliRun Raven(const std::string& args) {
  ScratchDir capture;
  const fs::path out = capture.path() / "out", err = capture.path() / "err";
  const std::string command = std::string(RAVEN_BINARY_DIR) + "/raven " + args + " >" +
                              out.string() + " 2>" + err.string() + " </dev/null";
  const int status = std::system(command.c_str());
  CliRun r;
  if (status != -1 && WIFEXITED(status)) r.status = WEXITSTATUS(status);
  r.out = Slurp(out);
  r.err = Slurp(err);
  return r;
}

TEST(SimulateCliTest, HelpDescribesFlagsUnitsAndScenarios) {
  const CliRun r = Raven("simulate --help");
  EXPECT_EQ(r.status, 0);
  for (const char* text : {"--scenario", "--out", "--width", "--height", "--seed", "--frames",
                           "--aa", "--k1", "--k2", "--hfov-deg", "--vfov-deg", "--baseline-m",
                           "--roll-deg", "--shift-px", "--gain", "--noise", "--blur", "--force",
                           "--quiet", "--preview", "ideal", "raven", "hd", "crosshair", "metres",
                           "pixels", "degrees", "levels"})
    EXPECT_NE(r.out.find(text), std::string::npos) << text;
}

TEST(SimulateCliTest, TinyRunWritesTheSequenceFolder) {
  ScratchDir dir;
  const fs::path seq = dir.path() / "seq";
  const CliRun r = Raven("simulate --scenario raven --frames 3 --aa 1 --out " + seq.string() +
                      " --preview " + (dir.path() / "preview.mp4").string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(Lines(r.out), 1) << r.out;
  EXPECT_NE(r.out.find("3 frames"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("frame 3/3"), std::string::npos) << r.err;
  for (const char* name : {"rig.yml", "truth.jsonl", "scenario.json", "left/000000.png",
                           "left/000001.png", "left/000002.png", "right/000000.png",
                           "right/000001.png", "right/000002.png"})
    EXPECT_TRUE(fs::is_regular_file(seq / name)) << name;
  EXPECT_FALSE(fs::exists(seq / "left/000003.png"));
  const auto truth = raven::ReadTruthFile((seq / "truth.jsonl").string());
  ASSERT_EQ(truth.size(), 3u);
  EXPECT_FALSE(truth[0].objects.empty());
  const raven::Rig rig = raven::ReadRigFile((seq / "rig.yml").string());
  EXPECT_EQ(rig.image_width, 160);
  EXPECT_EQ(rig.image_height, 120);
  EXPECT_DOUBLE_EQ(rig.hfov_deg, 57.0);  // nominal, not the true 55
  EXPECT_DOUBLE_EQ(rig.baseline_m, 0.5);
  const auto scenario = nlohmann::json::parse(Slurp(seq / "scenario.json"));
  EXPECT_DOUBLE_EQ(scenario["cameras"]["right"]["hfov_deg"].get<double>(), 55.0);
  // No temporary folder is left behind.
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, fs::exists(dir.path() / "preview.mp4") || fs::exists(dir.path() / "preview.avi") ? 2 : 1);
  EXPECT_TRUE(fs::exists(dir.path() / "preview.mp4") || fs::exists(dir.path() / "preview.avi"));
}

TEST(SimulateCliTest, ExistingFolderNeedsForce) {
  ScratchDir dir;
  const fs::path seq = dir.path() / "seq";
  fs::create_directories(seq);
  std::ofstream(seq / "keep.txt") << "x";
  CliRun r = Raven("simulate --scenario ideal --frames 2 --aa 1 --quiet --out " + seq.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(seq.string()), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(seq / "keep.txt"));
  r = Raven("simulate --scenario ideal --frames 2 --aa 1 --quiet --force --out " + seq.string());
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_FALSE(fs::exists(seq / "keep.txt"));
  EXPECT_TRUE(fs::exists(seq / "right/000001.png"));
  EXPECT_TRUE(r.err.empty()) << "--quiet: " << r.err;
}

TEST(SimulateCliTest, BadUsageExitsTwo) {
  ScratchDir dir;
  const std::string out = " --out " + (dir.path() / "seq").string();
  EXPECT_EQ(Raven("simulate --scenario moon" + out).status, 2);
  EXPECT_EQ(Raven("simulate --scenario raven --aa 0" + out).status, 2);
  EXPECT_EQ(Raven("simulate --scenario raven --gain 1,2" + out).status, 2);
  EXPECT_EQ(Raven("simulate --scenario raven").status, 2);  // --out missing
  const CliRun r = Raven("simulate --scenario crosshair --frames 3" + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir.path() / "seq"));
}

}  // namespace
