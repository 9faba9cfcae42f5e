// The bad inputs of issue 10 at the library boundary: rig files, JSON lines,
// image bytes, atomic outputs and the pipeline on odd frames. The library
// throws std::runtime_error / std::invalid_argument with one line naming
// the file and the field (STYLE "Errors"); never a crash, never another
// exception type escaping, never a half-written file.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "../testing/temp_dir.h"
#include "bad_input_test_util.h"
#include "raven/io/atomic_file.h"
#include "raven/io/records.h"
#include "raven/io/rig_file.h"
#include "raven/pipeline/raven_pipeline.h"
#include "raven/source/image_file.h"

namespace raven::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::StartsWith;

// The message of the std::runtime_error fn throws ("" when it does not).
template <typename Fn>
std::string RuntimeError(Fn fn) {
  try {
    fn();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// --- rig files -------------------------------------------------------------

TEST(RigFileRobustness, GoodRigReads) {
  TempDir dir;
  WriteText(dir / "rig.yml", RigText());
  EXPECT_EQ(ReadRigFile(dir / "rig.yml").image_width, 160);
  WriteText(dir / "rig.yml", RigText(CalibrationLines()));
  EXPECT_TRUE(ReadRigFile(dir / "rig.yml").calibration.has_value());
}

TEST(RigFileRobustness, RowVectorTranslationStillChecksTheRotation) {
  // T given as 1x3 (accepted) must not skip the rotation and baseline checks.
  TempDir dir;
  auto lines = CalibrationLines("R", MatrixLine("R", 3, 3, "2., 0., 0., 0., 2., 0., 0., 0., 2."));
  lines.back() = MatrixLine("T", 1, 3, "-0.5, 0., 0.");
  WriteText(dir / "rig.yml", RigText(lines));
  EXPECT_THAT(RuntimeError([&] { ReadRigFile(dir / "rig.yml"); }),
              AllOf(StartsWith(dir / "rig.yml"), HasSubstr("R: not a rotation matrix")));
  lines = CalibrationLines();
  lines.back() = MatrixLine("T", 1, 3, "0., 0., 0.");
  WriteText(dir / "rig.yml", RigText(lines));
  EXPECT_THAT(RuntimeError([&] { ReadRigFile(dir / "rig.yml"); }), HasSubstr("T: zero baseline"));
  lines.back() = MatrixLine("T", 1, 3, "-0.5, 0., 0.");
  WriteText(dir / "rig.yml", RigText(lines));
  EXPECT_NO_THROW(ReadRigFile(dir / "rig.yml"));
}

TEST(RigFileRobustness, MatricesOfWrongTypeOrShapeNameTheKey) {
  TempDir dir;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"M1", "M1: [ 1, 2, 3 ]"},
      {"D1", MatrixLine("D1", 2, 2, "0., 0., 0., 0.")},
      {"R", "R: 7"},
      {"T", MatrixLine("T", 2, 1, "0.5, 0.")},
  };
  for (const auto& [key, replacement] : cases) {
    WriteText(dir / "rig.yml", RigText(CalibrationLines(key, replacement)));
    EXPECT_THAT(RuntimeError([&] { ReadRigFile(dir / "rig.yml"); }),
                AllOf(StartsWith(dir / "rig.yml"), HasSubstr(key)))
        << replacement;
  }
}

TEST(RigFileRobustness, BinaryGarbageAndTruncatedYamlAreRefused) {
  TempDir dir;
  std::string garbage;
  for (int i = 0; i < 4096; ++i) garbage.push_back(static_cast<char>((i * 131 + 7) % 256));
  WriteText(dir / "rig.yml", garbage);
  EXPECT_THAT(RuntimeError([&] { ReadRigFile(dir / "rig.yml"); }), StartsWith(dir / "rig.yml"));
  const std::string good = RigText(CalibrationLines());
  for (size_t cut : {size_t{20}, good.size() / 2, good.size() - 10}) {
    WriteText(dir / "rig.yml", good.substr(0, cut));
    EXPECT_THAT(RuntimeError([&] { ReadRigFile(dir / "rig.yml"); }), StartsWith(dir / "rig.yml"))
        << "cut at " << cut;
  }
}

TEST(RigFileRobustness, InvalidRigIsNeverWritten) {
  TempDir dir;
  Rig rig;
  rig.baseline_m = std::nan("");
  EXPECT_THROW(WriteRigFile(dir / "rig.yml", rig), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir / "rig.yml"));
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

// --- JSON lines --------------------------------------------------------------

class JsonLinesRobustness : public ::testing::Test {
 protected:
  std::string Truth(const std::string& text, JsonLinesOptions options = {}) {
    WriteText(path_, text);
    return RuntimeError([&] { ReadTruthFile(path_, options); });
  }
  std::string Detections(const std::string& text) {
    WriteText(path_, text);
    return RuntimeError([&] { ReadDetectionsFile(path_); });
  }
  TempDir dir_;
  std::string path_ = dir_ / "lines.jsonl";
};

TEST_F(JsonLinesRobustness, LongLineRefusedAtTheLimit) {
  JsonLinesOptions options;
  options.max_line_bytes = 100;
  const std::string line = "{\"frame\": 0, \"objects\": [" + std::string(200, ' ') + "]}\n";
  EXPECT_THAT(Truth("{\"frame\": 0, \"objects\": []}\n" + line, options),
              AllOf(StartsWith(path_ + ":2:"), HasSubstr("line longer than 100 bytes")));
}

TEST_F(JsonLinesRobustness, DeeplyNestedJsonIsRefusedWithoutStackOverflow) {
  const std::string deep = std::string(200000, '[') + std::string(200000, ']');
  EXPECT_THAT(Truth("{\"frame\": 0, \"objects\": " + deep + "}\n"), StartsWith(path_ + ":1:"));
  EXPECT_THAT(Detections(deep + "\n"), StartsWith(path_ + ":1:"));
}

TEST_F(JsonLinesRobustness, HostileValuesNameLineAndField) {
  const std::string object =
      "{\"id\": \"a\", \"label\": \"stop\", \"bbox\": [1, 2, 3, 4], \"position_m\": [0, 0, 1], "
      "\"size_m\": [1, 1], \"disparity_px\": DISP}";
  auto with = [&](const std::string& disparity) {
    std::string o = object;
    o.replace(o.find("DISP"), 4, disparity);
    return "{\"frame\": 0, \"objects\": [" + o + "]}\n";
  };
  EXPECT_EQ(Truth(with("1.5")), "");
  EXPECT_THAT(Truth(with("1e999")), StartsWith(path_ + ":1:"));
  EXPECT_THAT(Truth(with("NaN")), AllOf(StartsWith(path_ + ":1:"), HasSubstr("malformed JSON")));
  EXPECT_THAT(Truth(with("\"2\"")), HasSubstr("objects[0].disparity_px: expected a number"));
  EXPECT_THAT(Truth(with("null")), HasSubstr("objects[0].disparity_px"));
  EXPECT_THAT(Truth("{\"frame\": -1, \"objects\": []}\n"), HasSubstr("frame: negative"));
  EXPECT_THAT(Truth("{\"frame\": 1.5, \"objects\": []}\n"), HasSubstr("frame: expected an integer"));
  EXPECT_THAT(Truth("{\"frame\": 18446744073709551615, \"objects\": []}\n"), StartsWith(path_ + ":1:"));
  EXPECT_THAT(Truth("{\"frame\": 0}\n"), HasSubstr("objects: missing"));
  EXPECT_THAT(Truth("[1, 2]\n"), StartsWith(path_ + ":1:"));
  // A NUL byte ends the input for the JSON lexer: the junk after it must
  // not pass unseen.
  EXPECT_THAT(Truth(std::string("{\"frame\": 0, \"objects\": []}\x00junk\n", 33)),
              AllOf(StartsWith(path_ + ":1:"), HasSubstr("NUL byte at column 28")));
  EXPECT_THAT(Truth("{\"frame\": 0, \"objects\": [], \"x\": \"\xff\xfe\"}\n"),
              AllOf(StartsWith(path_ + ":1:"), HasSubstr("malformed JSON")));
  EXPECT_THAT(Detections("{\"frame\": 0, \"objects\": [{\"bbox\": [0, 0, -1, 1], \"disparity_px\": 1, "
                         "\"position_m\": [0, 0, 1], \"size_m\": [1, 1]}]}\n"),
              HasSubstr("objects[0].bbox: negative width or height"));
  EXPECT_THAT(Detections("{\"frame\": 0, \"objects\": [{\"bbox\": [0, 0, 1, 1], \"disparity_px\": 1, "
                         "\"position_m\": [0, 0, 1], \"size_m\": [1, 1], \"label\": 5}]}\n"),
              HasSubstr("objects[0].label: expected a string or null"));
}

TEST_F(JsonLinesRobustness, MissingFileNamesIt) {
  EXPECT_THAT(RuntimeError([&] { ReadTruthFile(dir_ / "none.jsonl"); }),
              AllOf(HasSubstr(dir_ / "none.jsonl"), HasSubstr("cannot open")));
  EXPECT_THAT(RuntimeError([&] { ReadDetectionsFile(dir_.path().string()); }),
              HasSubstr(dir_.path().string()));
}

// --- image bytes -------------------------------------------------------------

std::string Check(const std::vector<uint8_t>& bytes, ImageHeader* header_out = nullptr) {
  ImageHeader header;
  std::string e = CheckImageBytes(bytes.data(), bytes.size(), ImageFileLimits{}, header);
  if (header_out) *header_out = header;
  return e;
}

TEST(ImageBytesRobustness, CraftedHeadersAreRefusedBeforeDecoding) {
  EXPECT_THAT(Check(PngDeclaring(100000, 100000)), HasSubstr("over max_image_side"));
  EXPECT_THAT(Check(PngDeclaring(16000, 16000)), HasSubstr("over max_image_pixels"));
  EXPECT_THAT(Check(PngDeclaring(0x7FFFFFFF, 1)), HasSubstr("over max_image_side"));
  EXPECT_THAT(Check(PngDeclaring(0xFFFFFFFF, 1)), HasSubstr("invalid size"));
  EXPECT_THAT(Check(PngDeclaring(0, 5)), HasSubstr("invalid size 0x5"));
  EXPECT_THAT(Check(JpegDeclaring(65535, 65535)), HasSubstr("refused before decoding"));
  EXPECT_THAT(Check(JpegDeclaring(0, 10)), HasSubstr("frame header gives size 0x10"));
  EXPECT_THAT(Check({}), HasSubstr("empty file"));
  EXPECT_THAT(Check({0x89, 'P', 'N', 'G'}), HasSubstr("neither a PNG nor a JPEG"));
  EXPECT_THAT(Check({0xFF, 0xD8, 0xFF}), HasSubstr("JPEG"));
  ImageFileLimits tight;
  tight.max_image_side = 10;
  ImageHeader header;
  const std::vector<uint8_t> png = Encode(TexturedImage(11, 4), ".png");
  EXPECT_THAT(CheckImageBytes(png.data(), png.size(), tight, header), HasSubstr("over max_image_side 10"));
}

TEST(ImageBytesRobustness, EveryTruncationOfAPngIsRefusedOrDecodesWhole) {
  const std::vector<uint8_t> png = Encode(TexturedImage(24, 16), ".png");
  cv::Mat image;
  for (size_t n = 0; n < png.size(); ++n) {
    ImageHeader header;
    const std::string e = CheckImageBytes(png.data(), n, ImageFileLimits{}, header);
    // Up to the IEND chunk (12 bytes) the cut is seen in the header check;
    // a cut inside IEND's CRC leaves every pixel there and may decode.
    if (n + 12 <= png.size()) {
      ASSERT_FALSE(e.empty()) << "a PNG cut to " << n << " of " << png.size() << " bytes was accepted";
    } else if (e.empty() && DecodeImageBytes(png.data(), n, header, image).empty()) {
      EXPECT_EQ(image.size(), cv::Size(24, 16));
    }
  }
  ImageHeader header;
  ASSERT_EQ(CheckImageBytes(png.data(), png.size(), ImageFileLimits{}, header), "");
  EXPECT_EQ(DecodeImageBytes(png.data(), png.size(), header, image), "");
  EXPECT_EQ(image.size(), cv::Size(24, 16));
}

TEST(ImageBytesRobustness, EveryTruncationOfAJpegIsRefused) {
  const std::vector<uint8_t> jpeg = Encode(TexturedImage(24, 16), ".jpg");
  for (size_t n = 0; n + 1 < jpeg.size(); ++n) {
    ImageHeader header;
    ASSERT_FALSE(CheckImageBytes(jpeg.data(), n, ImageFileLimits{}, header).empty())
        << "a JPEG cut to " << n << " of " << jpeg.size() << " bytes was accepted";
  }
}

TEST(ImageBytesRobustness, CorruptDataInAnIntactContainerFailsCleanly) {
  std::vector<uint8_t> png = Encode(TexturedImage(64, 48), ".png");
  for (size_t i = 45; i + 16 < png.size(); i += 3) png[i] = static_cast<uint8_t>(png[i] * 7 + 1);
  ImageHeader header;
  ASSERT_EQ(CheckImageBytes(png.data(), png.size(), ImageFileLimits{}, header), "");
  cv::Mat image;
  EXPECT_THAT(DecodeImageBytes(png.data(), png.size(), header, image), HasSubstr("PNG"));
}

TEST(ImageBytesRobustness, AwkwardTypesBecomeEightBitBgr) {
  struct Case {
    int type;
    const char* ext;
  };
  for (const Case c : {Case{CV_8UC1, ".png"}, Case{CV_16UC1, ".png"}, Case{CV_16UC3, ".png"},
                       Case{CV_8UC4, ".png"}, Case{CV_16UC4, ".png"}, Case{CV_8UC1, ".jpg"}}) {
    const cv::Mat source = TexturedImage(20, 10, c.type);
    const std::vector<uint8_t> bytes = Encode(source, c.ext);
    ImageHeader header;
    ASSERT_EQ(CheckImageBytes(bytes.data(), bytes.size(), ImageFileLimits{}, header), "")
        << cv::typeToString(c.type);
    cv::Mat image;
    ASSERT_EQ(DecodeImageBytes(bytes.data(), bytes.size(), header, image), "") << cv::typeToString(c.type);
    EXPECT_EQ(image.type(), CV_8UC3);
    EXPECT_EQ(image.size(), source.size());
    if (c.type == CV_16UC3) {
      // 16-bit samples keep their high byte.
      const cv::Vec3w v = source.at<cv::Vec3w>(3, 5);
      const cv::Vec3b b = image.at<cv::Vec3b>(3, 5);
      for (int k = 0; k < 3; ++k) EXPECT_EQ(b[k], v[k] >> 8);
    }
  }
}

TEST(ImageBytesRobustness, ReadImageFileCheckedNamesTheFile) {
  TempDir dir;
  EXPECT_THAT(RuntimeError([&] { ReadImageFileChecked(dir / "none.png"); }),
              AllOf(StartsWith(dir / "none.png"), HasSubstr("no such file")));
  EXPECT_THAT(RuntimeError([&] { ReadImageFileChecked(dir.path().string()); }),
              HasSubstr("not a regular file"));
  WriteBytes(dir / "huge.png", PngDeclaring(50000, 50000));
  EXPECT_THAT(RuntimeError([&] { ReadImageFileChecked(dir / "huge.png"); }),
              AllOf(StartsWith(dir / "huge.png"), HasSubstr("refused before decoding")));
  ImageFileLimits small;
  small.max_file_bytes = 10;
  WriteBytes(dir / "ok.png", Encode(TexturedImage(8, 8), ".png"));
  EXPECT_THAT(RuntimeError([&] { ReadImageFileChecked(dir / "ok.png", small); }),
              HasSubstr("over max_file_bytes 10"));
  EXPECT_EQ(ReadImageFileChecked(dir / "ok.png").size(), cv::Size(8, 8));
}

// --- atomic outputs ------------------------------------------------------------

TEST(AtomicOutputRobustness, UncommittedFileLeavesNothingAndKeepsTheOld) {
  TempDir dir;
  WriteText(dir / "out.json", "old");
  {
    AtomicFile file(dir / "out.json");
    file.stream() << "half a rep";
    // Destroyed without Commit(): as if the writer failed mid-way.
  }
  EXPECT_EQ(ReadBytes(dir / "out.json"), std::vector<uint8_t>({'o', 'l', 'd'}));
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir.path())) (void)entry, ++files;
  EXPECT_EQ(files, 1);
}

TEST(AtomicOutputRobustness, UnwritablePlacesAreNamed) {
  TempDir dir;
  EXPECT_THAT(RuntimeError([&] { WriteFileAtomically(dir / "no/such/dir/out.json", "x"); }),
              HasSubstr(dir / "no/such/dir/out.json"));
  fs::create_directory(dir / "taken");
  EXPECT_THAT(RuntimeError([&] { WriteFileAtomically(dir / "taken", "x"); }),
              HasSubstr(dir / "taken"));
  EXPECT_TRUE(fs::is_directory(dir / "taken"));
  EXPECT_THAT(RuntimeError([&] { WriteImageAtomically(dir / "x.png", cv::Mat()); }),
              HasSubstr(dir / "x.png"));
  EXPECT_FALSE(fs::exists(dir / "x.png"));
  for (const auto& entry : fs::directory_iterator(dir.path()))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
}

// --- the pipeline on odd frames ----------------------------------------------

void ExpectSaneDetections(const PipelineFrameResult& result, cv::Size size) {
  for (const Detection& d : result.detections) {
    EXPECT_TRUE(std::isfinite(d.bbox.x) && std::isfinite(d.bbox.y) && std::isfinite(d.bbox.w) &&
                std::isfinite(d.bbox.h));
    EXPECT_GE(d.bbox.x, -0.5);
    EXPECT_GE(d.bbox.y, -0.5);
    EXPECT_LE(d.bbox.x + d.bbox.w, size.width + 0.5);
    EXPECT_LE(d.bbox.y + d.bbox.h, size.height + 0.5);
    for (double v : d.position_m) EXPECT_TRUE(std::isfinite(v));
    for (double v : d.size_m) EXPECT_TRUE(std::isfinite(v));
    EXPECT_TRUE(std::isfinite(d.disparity_px));
  }
}

TEST(PipelineRobustness, OddFramesNeverCrash) {
  for (const cv::Size size : {cv::Size(16, 16), cv::Size(17, 13), cv::Size(31, 200), cv::Size(160, 120)}) {
    Rig rig;
    rig.image_width = size.width;
    rig.image_height = size.height;
    std::unique_ptr<RavenPipeline> pipeline;
    try {
      pipeline = std::make_unique<RavenPipeline>(rig);
    } catch (const std::invalid_argument& e) {
      // Refusing a size clearly is fine; the thesis's own size must work.
      EXPECT_NE(size, cv::Size(160, 120)) << e.what();
      continue;
    }
    std::vector<std::pair<cv::Mat, cv::Mat>> pairs;
    pairs.emplace_back(cv::Mat(size, CV_8UC3, cv::Scalar::all(0)), cv::Mat(size, CV_8UC3, cv::Scalar::all(0)));
    pairs.emplace_back(cv::Mat(size, CV_8UC3, cv::Scalar::all(255)), cv::Mat(size, CV_8UC3, cv::Scalar::all(255)));
    pairs.emplace_back(TexturedImage(size.width, size.height, CV_8UC3, 4),
                       TexturedImage(size.width, size.height, CV_8UC3, 5));
    cv::Mat stripes(size, CV_8UC3);
    for (int c = 0; c < size.width; ++c) stripes.col(c).setTo(cv::Scalar::all(c % 2 ? 255 : 0));
    pairs.emplace_back(stripes, stripes.clone());
    const cv::Mat noise = TexturedImage(size.width, size.height, CV_8UC3, 6);
    pairs.emplace_back(noise, noise.clone());  // zero disparity everywhere: infinitely far
    PipelineFrameResult result;
    for (const auto& [left, right] : pairs) {
      ASSERT_NO_THROW(pipeline->Process(left, right, result)) << size;
      ExpectSaneDetections(result, size);
    }
  }
}

TEST(PipelineRobustness, WrongFramesAreRefusedClearly) {
  RavenPipeline pipeline(Rig{});
  PipelineFrameResult result;
  const cv::Mat good(120, 160, CV_8UC3, cv::Scalar::all(9));
  EXPECT_THROW(pipeline.Process(cv::Mat(60, 80, CV_8UC3), good, result), std::invalid_argument);
  EXPECT_THROW(pipeline.Process(good, cv::Mat(120, 160, CV_8UC1), result), std::invalid_argument);
  EXPECT_THROW(pipeline.Process(cv::Mat(), good, result), std::invalid_argument);
  EXPECT_NO_THROW(pipeline.Process(good, good, result));
}

TEST(PipelineRobustness, DegenerateRigsAreRefusedClearly) {
  Rig rig;
  rig.image_width = 1;
  EXPECT_THROW(RavenPipeline{rig}, std::invalid_argument);
  rig = Rig{};
  rig.baseline_m = -1;
  EXPECT_THROW(RavenPipeline{rig}, std::invalid_argument);
  rig = Rig{};
  rig.hfov_deg = 180;
  EXPECT_THROW(RavenPipeline{rig}, std::invalid_argument);
}

}  // namespace
}  // namespace raven::testing
