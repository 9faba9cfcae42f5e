// raven recognize --library LIB IMAGE...: labels each image (the whole image
// is the object) with multiscale nominal-frequency recognition (thesis 3.8)
// and prints one JSON line per image (CONTRACT "Object library and
// recognition"): {"image": PATH, "label": "stop" | null, "score": s}.
#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "commands.h"
#include "raven/recognition/library_file.h"
#include "raven/recognition/object_recognizer.h"
#include "raven/source/image_file.h"

namespace raven::cli {
namespace {

namespace rec = raven::recognition;

struct RecognizeFlags {
  std::string library;
  std::vector<std::string> images;
  std::string mode;  // empty: the library's default
  double threshold_scale = 1.0;
};

int RunRecognize(const RecognizeFlags& f) {
  rec::RecognizerOptions options;
  if (!f.mode.empty()) options.mode = rec::ParseThresholdMode(f.mode);
  options.threshold_scale = f.threshold_scale;
  rec::ObjectRecognizer recognizer(rec::ReadLibraryFile(f.library), options);
  rec::Recognition r;
  for (const std::string& path : f.images) {
    // 8-bit BGR whatever the file holds (alpha dropped); the declared size is
    // checked before decoding (image_file.h).
    const cv::Mat image = ReadImageFileChecked(path);
    recognizer.Recognize(image, cv::Rect(0, 0, image.cols, image.rows), r);
    nlohmann::json line;
    line["image"] = path;
    line["label"] = r.label_index < 0 ? nlohmann::json(nullptr) : nlohmann::json(std::string(r.label));
    line["score"] = std::round(r.score * 1e6) / 1e6;
    std::cout << line.dump() << "\n" << std::flush;
  }
  return 0;
}

}  // namespace

Command AddRecognizeCommand(CLI::App& root) {
  auto f = std::make_shared<RecognizeFlags>();
  Command c;
  CLI::App* app = root.add_subcommand(
      "recognize",
      "Label objects with a library (multiscale nominal-frequency recognition, thesis 3.8). Each\n"
      "IMAGE is one object (crop it to the object's box). Prints one JSON line per image:\n"
      "  {\"image\": PATH, \"label\": \"stop\" | null, \"score\": s}\n"
      "label is null when no template matches within its thresholds; score in [0, 1] is 1 minus\n"
      "the matched view's mean distance/threshold over the levels (0 when nothing matched).\n"
      "The default library of the five thesis signs is build/signs.ravenlib.");
  c.app = app;
  app->add_option("--library", f->library, "Library file LIB ('raven library build')")
      ->required()
      ->check(CLI::ExistingFile);
  app->add_option("--mode", f->mode,
                  "Thresholds: per-scale (per sign and sub-image size, thesis 5.2) or single (one per "
                  "sign, 4.6); default: the library's")
      ->check(CLI::IsMember({"per-scale", "single"}));
  app->add_option("--threshold-scale", f->threshold_scale,
                  "Multiply every threshold by this: > 1 accepts more (fewer misses, more false "
                  "alarms); default 1")
      ->check(CLI::Range(0.01, 100.0));
  app->add_option("images", f->images, "Object images (PNG, JPEG, ...)")->required()->check(CLI::ExistingFile);
  c.run = [f]() { return RunRecognize(*f); };
  return c;
}

}  // namespace raven::cli
