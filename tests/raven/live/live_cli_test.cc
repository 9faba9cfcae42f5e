// `raven run` live operation end to end, through the built binary:
// SIGINT/SIGTERM finish the frame and close files (exit 130/143), SIGKILL
// loses at most the frame in flight, --record writes a sequence that replays
// to the same detections, and --show under xvfb-run draws the overlay where
// the truth says the targets are. Nothing opens a window without --show.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../testing/run_command.h"
#include "../testing/temp_dir.h"
#include "raven/io/records.h"
#include "raven/live/calibration_view.h"

namespace raven {
namespace {

namespace fs = std::filesystem;
using raven::testing::CommandResult;
using raven::testing::RavenBinary;
using raven::testing::ReadWhole;
using raven::testing::RunRaven;
using raven::testing::TempDir;

bool HaveBinary() { return fs::exists(RavenBinary()); }

bool HaveXvfb() { return std::system("command -v xvfb-run >/dev/null 2>&1") == 0; }

// The prefix of a command that opens a window: a virtual X server, and (for
// the sanitizer build) the leak suppressions of the GUI libraries.
std::string Xvfb() {
  return "LSAN_OPTIONS=suppressions=" + std::string(RAVEN_SOURCE_DIR) +
         "/tests/raven/live/lsan_gui.supp xvfb-run -a -s '-screen 0 1280x1024x24' " + RavenBinary();
}

// The simulated drive every test here uses: rendered once (10 s) into the
// build tree and kept, since CTest runs each test in its own process. Written
// to a temporary name and renamed, so a half-rendered folder is never used.
const std::string& Sequence() {
  static std::string path;
  if (path.empty()) {
    const fs::path dir = fs::path(RAVEN_BINARY_DIR) / "test-data" / "live-raven-drive-60";
    if (!fs::exists(dir / "truth.jsonl")) {
      fs::create_directories(dir.parent_path());
      const std::string temp = dir.string() + ".partial-" + std::to_string(getpid());
      const CommandResult r = RunRaven("simulate --scenario raven --frames 60 --out " + temp);
      if (r.exit_status != 0) {
        ADD_FAILURE() << "raven simulate failed: " << r.err;
        return path;
      }
      std::error_code ec;
      fs::rename(temp, dir, ec);  // another process may have won the race: fine
      if (ec) fs::remove_all(temp, ec);
    }
    path = dir.string();
  }
  return path;
}

// Starts raven with args (no shell), stdout/stderr to files.
pid_t Spawn(const std::vector<std::string>& args, const std::string& out, const std::string& err) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int o = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(o, 1);
    dup2(e, 2);
    std::vector<std::string> all = {RavenBinary()};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

int CompleteLines(const std::string& path) {
  const std::string s = ReadWhole(path);
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

// Waits until the file has at least n complete lines (or 20 s).
bool WaitForLines(const std::string& path, int n) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (std::chrono::steady_clock::now() < deadline) {
    if (CompleteLines(path) >= n) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

int WaitStatus(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

void ExpectValidConsecutiveLines(const std::string& path, size_t min_lines) {
  const std::vector<DetectionFrame> frames = ReadDetectionsFile(path);  // throws on a bad line
  ASSERT_GE(frames.size(), min_lines);
  for (size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(frames[i].frame, static_cast<int64_t>(i));
}

class LiveCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!HaveBinary()) GTEST_SKIP() << "raven binary not built: " << RavenBinary();
    ASSERT_FALSE(Sequence().empty());
  }
};

TEST_F(LiveCli, SigintFinishesTheFrameClosesFilesAndExits130) {
  for (const auto& [sig, code] : {std::pair{SIGINT, 130}, std::pair{SIGTERM, 143}}) {
    for (const char* runtime : {"single", "pipelined"}) {
      SCOPED_TRACE(std::string(runtime) + " signal " + std::to_string(sig));
      TempDir tmp;
      const std::string det = tmp / "det.jsonl", video = tmp / "out.avi";
      const pid_t pid = Spawn({"run", "--sequence", Sequence(), "--out", det, "--video", video,
                               "--rate", "40", "--runtime", runtime, "--record", tmp / "rec"},
                              tmp / "stdout", tmp / "stderr");
      ASSERT_TRUE(WaitForLines(det, 4)) << ReadWhole(tmp / "stderr");
      kill(pid, sig);
      const int status = WaitStatus(pid);
      ASSERT_TRUE(WIFEXITED(status)) << "killed by the signal instead of stopping";
      EXPECT_EQ(WEXITSTATUS(status), code) << ReadWhole(tmp / "stderr");
      ExpectValidConsecutiveLines(det, 4);
      const int lines = CompleteLines(det);
      EXPECT_LT(lines, 60) << "stopped early";
      EXPECT_NE(ReadWhole(tmp / "stderr").find("interrupted"), std::string::npos);
      // The video was finalised (renamed from its partial name) and the
      // recording holds exactly the frames written.
      EXPECT_TRUE(fs::exists(video));
      EXPECT_GT(fs::file_size(video), 0u);
      EXPECT_FALSE(fs::exists(tmp / ".out.partial.avi"));
      int recorded = 0;
      for (const auto& e : fs::directory_iterator(tmp / "rec/right")) recorded += e.path().extension() == ".png";
      EXPECT_EQ(recorded, lines);
    }
  }
}

TEST_F(LiveCli, SigkillLosesAtMostTheFrameInFlight) {
  TempDir tmp;
  const std::string det = tmp / "det.jsonl";
  const pid_t pid = Spawn({"run", "--sequence", Sequence(), "--out", det, "--rate", "40"},
                          tmp / "stdout", tmp / "stderr");
  ASSERT_TRUE(WaitForLines(det, 5));
  const int seen = CompleteLines(det);
  kill(pid, SIGKILL);
  const int status = WaitStatus(pid);
  EXPECT_TRUE(WIFSIGNALED(status));
  // Every complete line is valid; at most one partial line after them.
  const std::string text = ReadWhole(det);
  const size_t last_newline = text.rfind('\n');
  ASSERT_NE(last_newline, std::string::npos);
  EXPECT_LT(text.size() - last_newline - 1, 2000u) << "at most one partial line";
  std::ofstream(tmp / "complete.jsonl") << text.substr(0, last_newline + 1);
  ExpectValidConsecutiveLines(tmp / "complete.jsonl", static_cast<size_t>(seen));
}

TEST_F(LiveCli, RecordingReplaysToTheSameDetections) {
  TempDir tmp;
  const CommandResult a = RunRaven("run --quiet --sequence " + Sequence() + " --max-frames 6 --record " +
                                   (tmp / "rec") + " --out " + (tmp / "a.jsonl"));
  ASSERT_EQ(a.exit_status, 0) << a.err;
  const CommandResult b = RunRaven("run --quiet --sequence " + (tmp / "rec") + " --out " + (tmp / "b.jsonl"));
  ASSERT_EQ(b.exit_status, 0) << b.err;
  const auto fa = ReadDetectionsFile(tmp / "a.jsonl"), fb = ReadDetectionsFile(tmp / "b.jsonl");
  ASSERT_EQ(fa.size(), 6u);
  ASSERT_EQ(fb.size(), 6u);
  for (size_t i = 0; i < 6; ++i) {
    nlohmann::json ja = ToJson(fa[i]), jb = ToJson(fb[i]);
    ja.erase("latency_ms");
    jb.erase("latency_ms");
    EXPECT_EQ(ja, jb) << "frame " << i;
  }
  const cv::Mat original = cv::imread(Sequence() + "/left/000003.png"),
                recorded = cv::imread(tmp / "rec/left/000003.png");
  ASSERT_FALSE(recorded.empty());
  EXPECT_EQ(cv::norm(original, recorded, cv::NORM_INF), 0);
  // A second recording into the same folder is refused (exit 1, one line).
  const CommandResult again = RunRaven("run --quiet --sequence " + Sequence() +
                                       " --max-frames 1 --record " + (tmp / "rec"));
  EXPECT_EQ(again.exit_status, 1);
  EXPECT_NE(again.err.find("already holds a recording"), std::string::npos) << again.err;
}

TEST_F(LiveCli, NoWindowWithoutShow) {
  TempDir tmp;
  // No display at all: a run without --show works, one with --show refuses.
  const CommandResult plain = RunRaven("run --quiet --sequence " + Sequence() +
                                       " --max-frames 2 --runtime pipelined --out " + (tmp / "d.jsonl"));
  EXPECT_EQ(plain.exit_status, 0) << plain.err;
  const std::string unset = "env -u DISPLAY -u WAYLAND_DISPLAY ";
  const CommandResult r = raven::testing::RunRaven("run --quiet --sequence " + Sequence() + " --max-frames 2");
  EXPECT_EQ(r.exit_status, 0);
  const int status = std::system((unset + RavenBinary() + " run --quiet --sequence " + Sequence() +
                                  " --max-frames 2 --show >/dev/null 2>" + (tmp / "err"))
                                     .c_str());
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_NE(ReadWhole(tmp / "err").find("xvfb-run"), std::string::npos) << ReadWhole(tmp / "err");
}

TEST_F(LiveCli, HelpListsTheLiveFlagsAndKeys) {
  const CommandResult r = RunRaven("run --help");
  for (const char* s : {"--show", "--calibration-mode", "--record", "--runtime", "--rate",
                        "--show-snapshot", "space pause", "130",
                        // camera faults: retries, reopening and its reports, the clean end
                        "8 failed grabs in a row", "reopening (attempt K)", "cam:N back",
                        "no pair arrives for 5 s"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
  EXPECT_EQ(RunRaven("run --sequence " + Sequence() + " --runtime fast").exit_status, 2);
}

// The overlay colours of AnnotateObjects: green recognised, yellow not.
int OverlayPixels(const cv::Mat& img, const cv::Rect& region) {
  int n = 0;
  const cv::Rect r = region & cv::Rect(0, 0, img.cols, img.rows);
  for (int y = r.y; y < r.y + r.height; ++y)
    for (int x = r.x; x < r.x + r.width; ++x) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      if (p == cv::Vec3b(60, 220, 60) || p == cv::Vec3b(0, 230, 255)) ++n;
    }
  return n;
}

TEST_F(LiveCli, ShowUnderXvfbDrawsTheOverlayAtTheTruthTargets) {
  if (!HaveXvfb()) GTEST_SKIP() << "xvfb-run not installed (apt-get install xvfb xauth)";
  TempDir tmp;
  const int frames = 30;  // mid-approach: the targets are large and whole
  const std::string snap = tmp / "snap.png";
  const std::string command = Xvfb() + " run --quiet --sequence " + Sequence() + " --max-frames " +
                              std::to_string(frames) + " --show --show-snapshot " + snap +
                              " --out " + (tmp / "d.jsonl") + " >" + (tmp / "out") + " 2>" + (tmp / "err");
  const int status = std::system(command.c_str());
  ASSERT_EQ(WEXITSTATUS(status), 0) << ReadWhole(tmp / "err");
  const cv::Mat shown = cv::imread(snap);
  ASSERT_FALSE(shown.empty()) << "no snapshot written";
  const std::vector<TruthFrame> truth = ReadTruthFile(Sequence() + "/truth.jsonl");
  const TruthFrame& last = truth.at(frames - 1);
  const int scale = 4;  // 160 px -> 640 px, the HUD's image part
  int targets = 0, drawn = 0;
  for (const TruthObject& t : last.objects) {
    if (t.bbox.w < 4 || t.bbox.h < 4 || t.label == "building" || t.label == "tree") continue;
    ++targets;
    // The window's outline is drawn near the truth box: look in the scaled
    // truth box grown by 3 source pixels on each side.
    const cv::Rect region(static_cast<int>((t.bbox.x - 3) * scale), static_cast<int>((t.bbox.y - 3) * scale),
                          static_cast<int>((t.bbox.w + 6) * scale), static_cast<int>((t.bbox.h + 6) * scale));
    if (OverlayPixels(shown, region) > 20) ++drawn;
  }
  ASSERT_GT(targets, 0) << "the drive has targets in frame " << frames - 1;
  EXPECT_GE(drawn, 1) << drawn << " of " << targets << " targets have an overlay box";
  // The overlay colours come from the drawing, not from the scene: the raw
  // right image, scaled the same way, has (almost) none of them there.
  const cv::Mat raw = cv::imread(Sequence() + "/right/" + std::string(6 - std::to_string(frames - 1).size(), '0') +
                                 std::to_string(frames - 1) + ".png");
  ASSERT_FALSE(raw.empty());
  cv::Mat raw_scaled;
  cv::resize(raw, raw_scaled, cv::Size(), scale, scale, cv::INTER_NEAREST);
  EXPECT_LT(OverlayPixels(raw_scaled, cv::Rect(0, 0, raw_scaled.cols, raw_scaled.rows)), 50);
  EXPECT_GT(OverlayPixels(shown, cv::Rect(0, 0, 640, 480)), 1000);
  // The map and status strip are there: the snapshot is larger than the image.
  EXPECT_GT(shown.cols, 640);
  EXPECT_GT(shown.rows, 480);
}

TEST_F(LiveCli, CalibrationModeAndViewUnderXvfb) {
  if (!HaveXvfb()) GTEST_SKIP() << "xvfb-run not installed (apt-get install xvfb xauth)";
  TempDir tmp;
  const std::string xvfb = Xvfb();
  int status = std::system((xvfb + " run --quiet --sequence " + Sequence() +
                            " --max-frames 3 --calibration-mode --show-snapshot " + (tmp / "cal.png") +
                            " 2>" + (tmp / "err"))
                               .c_str());
  ASSERT_EQ(WEXITSTATUS(status), 0) << ReadWhole(tmp / "err");
  const cv::Mat cal = cv::imread(tmp / "cal.png");
  ASSERT_FALSE(cal.empty());
  // 160x120 at scale 3, two images 8 px apart: centres at x 239 and 727, row 179.
  EXPECT_EQ(cal.at<cv::Vec3b>(179, 239), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(cal.at<cv::Vec3b>(179, 727), cv::Vec3b(0, 0, 255));
  // raven view plays the sequence with a detections file.
  ASSERT_EQ(RunRaven("run --quiet --sequence " + Sequence() + " --max-frames 3 --out " + (tmp / "d.jsonl")).exit_status, 0);
  status = std::system((xvfb + " view --sequence " + Sequence() + " --detections " + (tmp / "d.jsonl") +
                        " --max-frames 3 --rate 0 --snapshot " + (tmp / "view.png") + " 2>" + (tmp / "err"))
                           .c_str());
  ASSERT_EQ(WEXITSTATUS(status), 0) << ReadWhole(tmp / "err");
  EXPECT_FALSE(cv::imread(tmp / "view.png").empty());
}

}  // namespace
}  // namespace raven
