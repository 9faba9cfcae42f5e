// raven register: the registration preprocessor's estimate for one stereo
// pair (thesis 3.4), printed in the form CONTRACT "Registration" fixes:
//   {"shift_px": s, "roll_deg": a, "confidence": c}
// where the left-image row matching right-image row r at column c is
// r + shift_px + tan(roll_deg) * (c - (W-1)/2).
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "commands.h"
#include "raven/preprocess/registration.h"
#include "raven/source/image_file.h"

namespace raven::cli {
namespace {

struct RegisterFlags {
  std::string left, right;
  std::string method = "refined";
  bool verbose = false;
};

// The header is checked before decoding (a crafted size is refused, a
// truncated file named): the same path the sources read images through.
// Grey, 16-bit and 4-channel images become 8-bit BGR.
cv::Mat ReadColour(const std::string& path) { return ReadImageFileChecked(path); }

}  // namespace

Command AddRegisterCommand(CLI::App& root) {
  auto flags = std::make_shared<RegisterFlags>();
  Command c;
  CLI::App* app = root.add_subcommand(
      "register",
      "Estimate the left camera's vertical shift and roll against the right one for one pair\n"
      "(registration preprocessing, thesis 3.4): three vertical strips of each image become\n"
      "colour bands, each right band is colour cross optimised against the left one over +-1/5\n"
      "of the height, and a least-squares line through the three shifts gives the shift\n"
      "(intercept at the centre column) and the roll (its angle); then, beyond the thesis,\n"
      "points matched in two dimensions refine it (the bands are biased by the disparity).");
  c.app = app;
  app->footer(
      "Output, the last line on stdout (CONTRACT):\n"
      "  {\"shift_px\": s, \"roll_deg\": a, \"confidence\": c}\n"
      "The left-image row matching right-image row r at column c is\n"
      "  r + shift_px + tan(roll_deg) * (c - (W-1)/2)\n"
      "(positive shift: the left image's content sits lower; positive roll: its rows descend\n"
      "to the right). confidence is in [0, 1]; 0 means no usable estimate (a textureless pair:\n"
      "sky, a uniform wall), and then shift and roll are 0.\n"
      "Example: raven register --left seq/left/000010.png --right seq/right/000010.png");
  app->add_option("--left", flags->left, "Left image (PNG or JPEG)")->required();
  app->add_option("--right", flags->right, "Right image, the reference (same size)")->required();
  app->add_option("--method", flags->method,
                  "thesis (three whole strips, whole-pixel shifts: 4.2's +-1 px) | bands (tapered, "
                  "subpixel strips) | refined (bands + point refinement, default)")
      ->check(CLI::IsMember({"thesis", "bands", "refined"}));
  app->add_flag("--verbose", flags->verbose,
                "Also print each strip's shift and confidence and the point fit, one line each, "
                "before the JSON line");
  c.run = [=]() -> int {
    const RegisterFlags& f = *flags;
    const cv::Mat left = ReadColour(f.left), right = ReadColour(f.right);
    if (left.size() != right.size())
      throw std::runtime_error(f.left + " is " + std::to_string(left.cols) + "x" +
                               std::to_string(left.rows) + " but " + f.right + " is " +
                               std::to_string(right.cols) + "x" + std::to_string(right.rows));
    if (left.cols < 8 || left.rows < 8)
      throw std::runtime_error(f.left + ": images must be at least 8x8 pixels");
    RegistrationOptions o;
    if (f.method == "thesis") {
      o.sub_strips = 1;
      o.taper = false;
      o.subpixel = SubpixelFit::kNone;
      o.point_refinement = false;
    } else if (f.method == "bands") {
      o.point_refinement = false;
      o.least_squares_subpixel = true;
      o.refine_passes = 2;
    }
    const RegistrationEstimate e = EstimateRegistration(left, right, o);
    if (f.verbose) {
      for (const StripShift& s : e.strips)
        std::cout << "strip columns " << s.x0 << ".." << s.x1 - 1 << ": shift " << s.shift_px
                  << " px, confidence " << s.confidence << (s.used ? "" : " (not used)") << "\n";
      if (e.refined)
        std::cout << "points: " << e.point_fit.inliers << " of " << e.point_fit.points
                  << " on the line, scatter " << e.point_fit.residual_px << " px\n";
    }
    const nlohmann::json out = {
        {"shift_px", e.shift_px}, {"roll_deg", e.roll_deg}, {"confidence", e.confidence}};
    std::cout << out.dump() << std::endl;
    return 0;
  };
  return c;
}

}  // namespace raven::cli
