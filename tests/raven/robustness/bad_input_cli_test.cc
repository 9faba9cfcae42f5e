// The bad-input suite of issue 10, end to end through the raven binary
// (CONTRACT "Build and binary": exit 0 success, 2 bad usage, 1 any other
// failure with one line on stderr naming the file, frame or field; never a
// crash, an abort or a hang). Each case damages one thing of a good
// simulated sequence and checks the exit status, the one line and that no
// output was half-written. A single bad frame in a run is a warning naming
// the frame and the file, the frame skipped and counted in the summary.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "../testing/run_command.h"
#include "../testing/temp_dir.h"
#include "bad_input_test_util.h"
#include "raven/io/records.h"

namespace raven::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Every command runs under timeout(1): a hang fails the test (status 124)
// instead of blocking the suite.
CommandResult Raven(const std::string& args) {
  TempDir capture;
  const std::string out = capture / "stdout", err = capture / "stderr";
  const std::string command = "timeout -k 5 120 " + RavenBinary() + " " + args + " >" + out +
                              " 2>" + err + " </dev/null";
  const int status = std::system(command.c_str());
  CommandResult r;
  if (status != -1 && WIFEXITED(status)) r.exit_status = WEXITSTATUS(status);
  r.out = ReadWhole(out);
  r.err = ReadWhole(err);
  return r;
}

std::string Q(const std::string& s) { return "'" + s + "'"; }

std::vector<std::string> Lines(const std::string& s) {
  std::vector<std::string> lines;
  std::string line;
  for (char c : s) {
    if (c == '\n') {
      if (!line.empty()) lines.push_back(line);
      line.clear();
    } else {
      line.push_back(c);
    }
  }
  if (!line.empty()) lines.push_back(line);
  return lines;
}

// Exit status `status` and exactly one line on stderr holding every piece.
void ExpectOneLineError(const CommandResult& r, int status, const std::vector<std::string>& pieces) {
  EXPECT_EQ(r.exit_status, status) << "stderr: " << r.err;
  const std::vector<std::string> lines = Lines(r.err);
  ASSERT_EQ(lines.size(), 1u) << "stderr: " << r.err;
  for (const std::string& piece : pieces) EXPECT_THAT(lines[0], HasSubstr(piece));
}

// No temporary file (AtomicFile's ".NAME.tmpPID") left in dir.
void ExpectNoTemporaries(const fs::path& dir) {
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    EXPECT_EQ(it->path().filename().string().find(".tmp"), std::string::npos)
        << "left behind: " << it->path();
}

// A good 3-frame sequence and its detections, simulated once per build of
// the raven binary (ctest runs every test in its own process, so a
// per-suite fixture would simulate for every test): cached under
// RAVEN_BINARY_DIR/robustness-cache/<binary mtime>/, made in a private
// folder and renamed into place so that parallel tests never see half of
// it. Each test works on its own copy.
std::string CachedInputs() {
  const auto stamp = fs::last_write_time(RavenBinary()).time_since_epoch().count();
  const fs::path cache = fs::path(RAVEN_BINARY_DIR) / "robustness-cache" / std::to_string(stamp);
  if (fs::exists(cache / "done")) return cache.string();
  const fs::path work = cache.string() + ".tmp" + std::to_string(::getpid());
  std::error_code ec;
  fs::remove_all(work, ec);
  fs::create_directories(work);
  CommandResult r = Raven("simulate --scenario raven --frames 3 --quiet --out " + Q(work / "seq"));
  EXPECT_EQ(r.exit_status, 0) << r.err;
  if (r.exit_status != 0) return work.string();  // no "done": the test fails
  r = Raven("run --quiet --sequence " + Q(work / "seq") + " --out " + Q(work / "det.jsonl"));
  EXPECT_EQ(r.exit_status, 0) << r.err;
  if (r.exit_status != 0) return work.string();
  WriteText(work / "done", "");
  fs::create_directories(cache.parent_path());
  fs::rename(work, cache, ec);  // another test may have won the race: use its copy
  fs::remove_all(work, ec);
  return cache.string();
}

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    inputs_ = CachedInputs();
    ASSERT_TRUE(fs::exists(fs::path(inputs_) / "done"));
    seq_ = dir_ / "seq";
    fs::copy(fs::path(inputs_) / "seq", seq_, fs::copy_options::recursive);
  }

  std::string Frame(const char* side, int index, const char* ext = ".png") const {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d%s", index, ext);
    return (fs::path(seq_) / side / name).string();
  }

  // raven run over the sequence; detections into seq/det.jsonl.
  CommandResult Run(const std::string& extra = "--quiet") const {
    return Raven("run --sequence " + Q(seq_) + " --out " + Q(seq_ + "/det.jsonl") + " " + extra);
  }

  // Frame 1 of 3 is bad: the run goes on, warns naming frame 1 and the file
  // with `reason`, counts it in the summary and writes frames 0 and 2.
  void ExpectFrameOneSkipped(const std::string& file, const std::string& reason) {
    const CommandResult r = Run("");
    EXPECT_EQ(r.exit_status, 0) << r.err;
    bool warned = false;
    for (const std::string& line : Lines(r.err)) {
      if (line.find("warning") == std::string::npos) continue;
      EXPECT_THAT(line, HasSubstr("frame 1 skipped"));
      EXPECT_THAT(line, HasSubstr(file));
      EXPECT_THAT(line, HasSubstr(reason));
      warned = true;
    }
    EXPECT_TRUE(warned) << r.err;
    EXPECT_THAT(r.err, HasSubstr("2 frames processed, 1 skipped"));
    std::vector<DetectionFrame> frames;
    ASSERT_NO_THROW(frames = ReadDetectionsFile(seq_ + "/det.jsonl"));
    ASSERT_EQ(frames.size(), 2u);
    EXPECT_EQ(frames[0].frame, 0);
    EXPECT_EQ(frames[1].frame, 2);
  }

  TempDir dir_;
  std::string inputs_, seq_;
};

// --- images -------------------------------------------------------------

TEST_F(BadInput, GoodSequenceRuns) {
  const CommandResult r = Run();
  EXPECT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(CountLines(ReadWhole(seq_ + "/det.jsonl")), 3);
}

TEST_F(BadInput, TruncatedPngIsSkipped) {
  std::vector<uint8_t> bytes = ReadBytes(Frame("right", 1));
  bytes.resize(bytes.size() / 2);
  WriteBytes(Frame("right", 1), bytes);
  ExpectFrameOneSkipped(Frame("right", 1), "truncated PNG");
}

TEST_F(BadInput, CorruptPngDataIsSkipped) {
  // The container is intact (IHDR, IEND) but the compressed pixels are not.
  std::vector<uint8_t> bytes = ReadBytes(Frame("left", 1));
  for (size_t i = 60; i + 20 < bytes.size(); i += 7) bytes[i] ^= 0x5A;
  WriteBytes(Frame("left", 1), bytes);
  ExpectFrameOneSkipped(Frame("left", 1), "PNG");
}

TEST_F(BadInput, GarbageFileIsSkipped) {
  WriteText(Frame("left", 1), "this is not an image at all");
  ExpectFrameOneSkipped(Frame("left", 1), "neither a PNG nor a JPEG");
}

TEST_F(BadInput, EmptyFileIsSkipped) {
  WriteText(Frame("right", 1), "");
  ExpectFrameOneSkipped(Frame("right", 1), "empty file");
}

TEST_F(BadInput, TruncatedJpegIsSkipped) {
  fs::remove(Frame("right", 1));
  std::vector<uint8_t> jpeg = Encode(TexturedImage(160, 120), ".jpg");
  jpeg.resize(jpeg.size() * 2 / 3);
  WriteBytes(Frame("right", 1, ".jpg"), jpeg);
  ExpectFrameOneSkipped(Frame("right", 1, ".jpg"), "truncated JPEG");
}

TEST_F(BadInput, HugeDeclaredPngIsRefusedBeforeDecoding) {
  WriteBytes(Frame("left", 1), PngDeclaring(100000, 100000));
  ExpectFrameOneSkipped(Frame("left", 1), "refused before decoding");
}

TEST_F(BadInput, HugeDeclaredPixelCountIsRefusedBeforeDecoding) {
  // Each side within max_image_side, the product over max_image_pixels.
  WriteBytes(Frame("right", 1), PngDeclaring(16000, 16000));
  ExpectFrameOneSkipped(Frame("right", 1), "over max_image_pixels");
}

TEST_F(BadInput, HugeDeclaredJpegIsRefusedBeforeDecoding) {
  fs::remove(Frame("left", 1));
  WriteBytes(Frame("left", 1, ".jpg"), JpegDeclaring(65535, 65535));
  ExpectFrameOneSkipped(Frame("left", 1, ".jpg"), "refused before decoding");
}

TEST_F(BadInput, ZeroSizeDeclaredPngIsSkipped) {
  WriteBytes(Frame("left", 1), PngDeclaring(0, 120));
  ExpectFrameOneSkipped(Frame("left", 1), "invalid size 0x120");
}

TEST_F(BadInput, OnePixelImageIsSkipped) {
  WriteBytes(Frame("left", 1), Encode(TexturedImage(1, 1), ".png"));
  WriteBytes(Frame("right", 1), Encode(TexturedImage(1, 1), ".png"));
  ExpectFrameOneSkipped(Frame("left", 1), "the rig expects 160x120");
}

TEST_F(BadInput, LeftRightSizeMismatchIsSkipped) {
  WriteBytes(Frame("left", 1), Encode(TexturedImage(80, 60), ".png"));
  ExpectFrameOneSkipped(Frame("left", 1), "is 80x60 but");
}

TEST_F(BadInput, MissingPartnerIsSkipped) {
  fs::remove(Frame("right", 1));
  ExpectFrameOneSkipped(Frame("left", 1), "no partner");
}

TEST_F(BadInput, GrayscaleSixteenBitAndAlphaImagesAreConverted) {
  // Converted to 8-bit BGR (documented in image_folder_source.h), not
  // refused: all three frames are processed.
  WriteBytes(Frame("left", 0), Encode(TexturedImage(160, 120, CV_8UC1), ".png"));
  WriteBytes(Frame("right", 0), Encode(TexturedImage(160, 120, CV_8UC1, 2), ".png"));
  WriteBytes(Frame("left", 1), Encode(TexturedImage(160, 120, CV_16UC3), ".png"));
  WriteBytes(Frame("right", 1), Encode(TexturedImage(160, 120, CV_16UC1, 3), ".png"));
  WriteBytes(Frame("left", 2), Encode(TexturedImage(160, 120, CV_8UC4), ".png"));
  const CommandResult r = Run();
  EXPECT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(CountLines(ReadWhole(seq_ + "/det.jsonl")), 3);
}

TEST_F(BadInput, EveryFrameBadFailsWithStatusOne) {
  for (int i = 0; i < 3; ++i) WriteText(Frame("left", i), "garbage");
  const CommandResult r = Run("");
  EXPECT_EQ(r.exit_status, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("0 frames processed, 3 skipped"));
}

TEST_F(BadInput, MissingImageFolderFails) {
  fs::remove_all(seq_ + "/left");
  ExpectOneLineError(Run(), 1, {seq_ + "/left", "does not exist"});
}

TEST_F(BadInput, EmptyImageFolderFails) {
  for (int i = 0; i < 3; ++i) fs::remove(Frame("right", i));
  ExpectOneLineError(Run(), 1, {seq_ + "/right", "holds no"});
}

TEST_F(BadInput, UnreadableImageIsSkipped) {
  if (::geteuid() == 0) GTEST_SKIP() << "running as root: file permissions do not stop reads";
  ::chmod(Frame("right", 1).c_str(), 0);
  ExpectFrameOneSkipped(Frame("right", 1), "cannot be opened");
}

// --- rig files ----------------------------------------------------------

struct RigCase {
  const char* name;
  std::string text;
  std::string field;  // what the one line must name besides the file
};

class BadRig : public BadInput, public ::testing::WithParamInterface<RigCase> {};

TEST_P(BadRig, FailsNamingFileAndField) {
  WriteText(seq_ + "/rig.yml", GetParam().text);
  const CommandResult r = Run();
  ExpectOneLineError(r, 1, {seq_ + "/rig.yml", GetParam().field});
  EXPECT_FALSE(fs::exists(seq_ + "/det.jsonl")) << "output written for a run that could not start";
}

std::vector<RigCase> RigCases() {
  return {
      {"MissingBaseline", RigText({}, {"baseline_m"}), "baseline_m: missing"},
      {"MissingWidth", RigText({}, {"image_width"}), "image_width: missing"},
      {"BaselineString", RigText({"baseline_m: abc"}), "baseline_m"},
      {"BaselineNaN", RigText({"baseline_m: .nan"}), "baseline_m"},
      {"BaselineInf", RigText({"baseline_m: .inf"}), "baseline_m"},
      {"NegativeBaseline", RigText({"baseline_m: -0.5"}), "baseline_m: must be a finite number > 0"},
      {"ZeroBaseline", RigText({"baseline_m: 0"}), "baseline_m"},
      {"HfovIs180", RigText({"hfov_deg: 180"}), "hfov_deg: must be in (0, 180)"},
      {"VfovOver180", RigText({"vfov_deg: 200"}), "vfov_deg"},
      {"HfovNegInf", RigText({"hfov_deg: -.inf"}), "hfov_deg"},
      {"WidthNotInteger", RigText({"image_width: 160.5"}), "image_width: expected an integer"},
      {"WidthZero", RigText({"image_width: 0"}), "image_width"},
      {"WidthHuge", RigText({"image_width: 1000000"}), "image_width"},
      {"CameraHeightNaN", RigText({"camera_height_m: .nan"}), "camera_height_m"},
      {"AlphaModelWrongShape", RigText({MatrixLine("alpha_model", 1, 3, "1., 2., 3.")}),
       "alpha_model"},
      {"AlphaModelZeroSlope", RigText({MatrixLine("alpha_model", 1, 2, "0., 2.")}), "alpha_model"},
      {"SingularRotation",
       RigText(CalibrationLines("R", MatrixLine("R", 3, 3, "0., 0., 0., 0., 0., 0., 0., 0., 0."))),
       "R: not a rotation matrix"},
      {"SingularRotationWithRowT",
       RigText([] {
         auto lines = CalibrationLines("R", MatrixLine("R", 3, 3, "1., 0., 0., 1., 0., 0., 0., 0., 1."));
         lines.back() = MatrixLine("T", 1, 3, "-0.5, 0., 0.");
         return lines;
       }()),
       "R: not a rotation matrix"},
      {"SingularCameraMatrix",
       RigText(CalibrationLines("M2", MatrixLine("M2", 3, 3, "0., 0., 79.5, 0., 0., 59.5, 0., 0., 1."))),
       "M2: focal lengths must be > 0"},
      {"CameraMatrixNaN",
       RigText(CalibrationLines("M1", MatrixLine("M1", 3, 3, ".nan, 0., 79.5, 0., 147., 59.5, 0., 0., 1."))),
       "M1"},
      {"ZeroTranslation", RigText(CalibrationLines("T", MatrixLine("T", 3, 1, "0., 0., 0."))),
       "T: zero baseline"},
      {"IncompleteCalibration",
       RigText({MatrixLine("M1", 3, 3, "147., 0., 79.5, 0., 147., 59.5, 0., 0., 1.")}), "D1: missing"},
      {"TopLevelSequence", "%YAML:1.0\n- 1\n- 2\n", "line 2: expected a key"},  // fuzz finding
      {"TopLevelScalar", "%YAML:1.0\n--- 42\n", "rig.yml"},
      {"NotYaml", "\x01\x02garbage{{{[[[ : : :\n", "rig.yml"},
      {"Empty", "", "rig.yml"},
  };
}

INSTANTIATE_TEST_SUITE_P(Cases, BadRig, ::testing::ValuesIn(RigCases()),
                         [](const auto& info) { return std::string(info.param.name); });

TEST_F(BadInput, MissingRigFileFails) {
  fs::remove(seq_ + "/rig.yml");
  ExpectOneLineError(Run(), 1, {seq_ + "/rig.yml"});
}

TEST_F(BadInput, RigFileIsAFolderFails) {
  fs::remove(seq_ + "/rig.yml");
  fs::create_directory(seq_ + "/rig.yml");
  ExpectOneLineError(Run(), 1, {seq_ + "/rig.yml"});
}

TEST_F(BadInput, RigSizeDifferentFromImagesSkipsEveryFrame) {
  WriteText(seq_ + "/rig.yml", RigText({"image_width: 320", "image_height: 240"}));
  const CommandResult r = Run("");
  EXPECT_EQ(r.exit_status, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("the rig expects 320x240"));
  EXPECT_THAT(r.err, HasSubstr("0 frames processed, 3 skipped"));
}

// --- truth and detections (raven eval) -----------------------------------

class BadLines : public BadInput {
 protected:
  void SetUp() override {
    BadInput::SetUp();
    fs::copy_file(fs::path(inputs_) / "det.jsonl", seq_ + "/det.jsonl");
    truth_ = seq_ + "/truth.jsonl";
    det_ = seq_ + "/det.jsonl";
    report_ = seq_ + "/report";
  }
  CommandResult Eval() const {
    return Raven("eval --quiet --no-plots --truth " + Q(truth_) + " --detections " + Q(det_) +
                 " --out " + Q(report_));
  }
  // The file's lines.
  std::vector<std::string> Read(const std::string& path) const { return Lines(ReadWhole(path)); }
  void Write(const std::string& path, const std::vector<std::string>& lines) const {
    std::string text;
    for (const std::string& l : lines) text += l + "\n";
    WriteText(path, text);
  }
  std::string truth_, det_, report_;
};

TEST_F(BadLines, GoodFilesEvaluate) {
  const CommandResult r = Eval();
  EXPECT_EQ(r.exit_status, 0) << r.err;
  EXPECT_TRUE(fs::exists(report_ + "/metrics.json"));
  ExpectNoTemporaries(report_);
}

TEST_F(BadLines, MalformedTruthLineNamesFileAndLine) {
  auto lines = Read(truth_);
  lines[1] = "{\"frame\": 1, \"objects\": [ oops ]}";
  Write(truth_, lines);
  ExpectOneLineError(Eval(), 1, {truth_ + ":2:", "malformed JSON"});
  EXPECT_FALSE(fs::exists(report_ + "/metrics.json"));
}

TEST_F(BadLines, TruthTruncatedMidLineNamesLastLine) {
  std::string text = ReadWhole(truth_);
  text.resize(text.size() - 25);  // cut inside the third line
  WriteText(truth_, text);
  ExpectOneLineError(Eval(), 1, {truth_ + ":3:", "malformed JSON"});
}

TEST_F(BadLines, TruthOutOfOrderNamesFrame) {
  auto lines = Read(truth_);
  std::swap(lines[1], lines[2]);
  Write(truth_, lines);
  ExpectOneLineError(Eval(), 1, {truth_ + ":3:", "frame: 1 does not follow frame 2"});
}

TEST_F(BadLines, TruthWrongFieldTypeNamesField) {
  Write(truth_, {"{\"frame\": 0, \"objects\": [{\"id\": \"a\", \"label\": \"stop\", \"bbox\": [1, 2, 3], "
                 "\"position_m\": [0, 0, 1], \"size_m\": [1, 1], \"disparity_px\": 1}]}"});
  ExpectOneLineError(Eval(), 1, {truth_ + ":1:", "objects[0].bbox: expected 4 numbers"});
}

TEST_F(BadLines, TruthEnormousLineIsRefused) {
  // One line over JsonLinesOptions::max_line_bytes (64 MiB): refused while
  // being read, before it is parsed.
  {
    std::ofstream out(truth_, std::ios::binary | std::ios::trunc);
    out << "{\"frame\": 0, \"objects\": [";
    const std::string chunk(1 << 20, ' ');
    for (int i = 0; i < 65; ++i) out << chunk;
    out << "]}\n";
  }
  ExpectOneLineError(Eval(), 1, {truth_ + ":1:", "line longer than"});
}

TEST_F(BadLines, MalformedDetectionsNameFileAndLine) {
  auto lines = Read(det_);
  lines[2] = "{\"frame\": 2, \"latency_ms\": \"fast\", \"objects\": []}";
  Write(det_, lines);
  ExpectOneLineError(Eval(), 1, {det_ + ":3:", "latency_ms: expected a number"});
}

TEST_F(BadLines, DetectionsTruncatedMidLine) {
  std::string text = ReadWhole(det_);
  text.resize(text.size() - 3);
  WriteText(det_, text);
  ExpectOneLineError(Eval(), 1, {det_ + ":3:", "malformed JSON"});
}

TEST_F(BadLines, DetectionsDuplicateFrame) {
  auto lines = Read(det_);
  lines[2] = lines[1];
  Write(det_, lines);
  ExpectOneLineError(Eval(), 1, {det_ + ":3:", "does not follow"});
}

TEST_F(BadLines, FailedEvalLeavesThePreviousReportWhole) {
  ASSERT_EQ(Eval().exit_status, 0);
  const std::string before = ReadWhole(report_ + "/metrics.json");
  auto lines = Read(det_);
  lines[0] = "{";
  Write(det_, lines);
  EXPECT_EQ(Eval().exit_status, 1);
  EXPECT_EQ(ReadWhole(report_ + "/metrics.json"), before);
  ExpectNoTemporaries(report_);
}

TEST_F(BadLines, MissingTruthFileIsAUsageError) {
  fs::remove(truth_);
  ExpectOneLineError(Eval(), 2, {"truth.jsonl"});
}

TEST_F(BadLines, ReportFolderIsAFileFails) {
  WriteText(report_, "occupied");
  const CommandResult r = Eval();
  EXPECT_EQ(r.exit_status, 1) << r.err;
  EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;
  EXPECT_THAT(r.err, HasSubstr(report_));
  EXPECT_EQ(ReadWhole(report_), "occupied");
}

// --- raven register on single images -------------------------------------

TEST_F(BadInput, RegisterMissingImageNamesFile) {
  ExpectOneLineError(Raven("register --left " + Q(seq_ + "/nope.png") + " --right " + Q(Frame("right", 0))),
                     1, {seq_ + "/nope.png", "no such file"});
}

TEST_F(BadInput, RegisterTruncatedImageNamesFile) {
  std::vector<uint8_t> bytes = ReadBytes(Frame("left", 0));
  bytes.resize(100);
  WriteBytes(Frame("left", 0), bytes);
  ExpectOneLineError(Raven("register --left " + Q(Frame("left", 0)) + " --right " + Q(Frame("right", 0))),
                     1, {Frame("left", 0), "truncated PNG"});
}

TEST_F(BadInput, RegisterHugeDeclaredImageIsRefusedBeforeDecoding) {
  WriteBytes(Frame("left", 0), PngDeclaring(60000, 60000));
  ExpectOneLineError(Raven("register --left " + Q(Frame("left", 0)) + " --right " + Q(Frame("right", 0))),
                     1, {Frame("left", 0), "refused before decoding"});
}

TEST_F(BadInput, RegisterSizeMismatchFails) {
  WriteBytes(Frame("left", 0), Encode(TexturedImage(80, 60), ".png"));
  const CommandResult r =
      Raven("register --left " + Q(Frame("left", 0)) + " --right " + Q(Frame("right", 0)));
  EXPECT_EQ(r.exit_status, 1) << r.err;
  EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;
}

// --- usage ----------------------------------------------------------------

struct UsageCase {
  const char* name;
  std::string args;  // SEQ stands for the sequence folder
  std::string piece;
};

class BadUsage : public BadInput, public ::testing::WithParamInterface<UsageCase> {};

TEST_P(BadUsage, ExitsTwoWithOneLine) {
  std::string args = GetParam().args;
  for (size_t at; (at = args.find("SEQ")) != std::string::npos;) args.replace(at, 3, Q(seq_));
  ExpectOneLineError(Raven(args), 2, {GetParam().piece});
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadUsage,
    ::testing::Values(
        UsageCase{"NoSubcommand", "", "subcommand"},
        UsageCase{"UnknownSubcommand", "frobnicate --x 1", "unknown subcommand 'frobnicate'"},
        UsageCase{"UnknownFlag", "run --sequence SEQ --no-such-flag", "--no-such-flag"},
        UsageCase{"MaxFramesZero", "run --sequence SEQ --max-frames 0", "--max-frames"},
        UsageCase{"MinRangeNegative", "run --sequence SEQ --min-range-m -1", "--min-range-m"},
        UsageCase{"MaxErrorNotANumber", "run --sequence SEQ --max-error abc", "--max-error"},
        UsageCase{"PipelineUnknown", "run --sequence SEQ --pipeline magic", "--pipeline"},
        UsageCase{"SequenceMissing", "run --sequence SEQ/none", "--sequence"},
        UsageCase{"NoInput", "run", "--sequence"},
        UsageCase{"LeftWithoutRig", "run --left SEQ/left --right SEQ/right", "--rig"},
        UsageCase{"SimulateWidthTooSmall", "simulate --out SEQ/x --width 5", "--width"},
        UsageCase{"SimulateFramesHuge", "simulate --out SEQ/x --frames 100000000", "--frames"},
        UsageCase{"SimulateScenarioUnknown", "simulate --out SEQ/x --scenario moon", "--scenario"},
        UsageCase{"EvalWindowNegative",
                  "eval --truth SEQ/truth.jsonl --detections SEQ/truth.jsonl --out SEQ/r --window -3",
                  "--window"},
        UsageCase{"RegisterNoRight", "register --left SEQ/left/000000.png", "--right"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST_F(BadInput, SimulateIntoANonEmptyFolderFailsWithoutTouchingIt) {
  const std::string before = ReadWhole(seq_ + "/rig.yml");
  const CommandResult r = Raven("simulate --quiet --frames 1 --out " + Q(seq_));
  EXPECT_EQ(r.exit_status, 1) << r.err;
  EXPECT_EQ(Lines(r.err).size(), 1u) << r.err;
  EXPECT_THAT(r.err, HasSubstr(seq_));
  EXPECT_EQ(ReadWhole(seq_ + "/rig.yml"), before);
  ExpectNoTemporaries(seq_);
}

}  // namespace
}  // namespace raven::testing
