#include "raven/sim/sign_drawing.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace raven::sim {
namespace {

// MUTCD-like sign colours, BGR.
const cv::Scalar kRed(45, 35, 195);
const cv::Scalar kWhite(245, 245, 245);
const cv::Scalar kBlack(25, 25, 25);
const cv::Scalar kYellow(20, 205, 250);
const cv::Scalar kYellowGreen(20, 228, 196);  // fluorescent yellow-green (school, pedestrian)

constexpr int kShift = 4;  // fixed-point bits for sub-pixel drawing coordinates
constexpr double kSqrt3Half = 0.86602540378443864676;

// Draws on a BGR canvas and its alpha mask together, in normalised canvas
// coordinates (0..1 across the square, y down).
class Canvas {
 public:
  explicit Canvas(int size) : size_(size), bgr_(size, size, CV_8UC3, cv::Scalar(0, 0, 0)),
                              alpha_(size, size, CV_8UC1, cv::Scalar(0)) {}

  // A normalised point in fixed-point pixel coordinates; pixel centres at
  // integers, so the square's edges are at -0.5 and size - 0.5.
  cv::Point P(double u, double v) const {
    return {static_cast<int>(std::lround((u * size_ - 0.5) * (1 << kShift))),
            static_cast<int>(std::lround((v * size_ - 0.5) * (1 << kShift)))};
  }
  int Len(double l) const { return static_cast<int>(std::lround(l * size_ * (1 << kShift))); }
  int Thick(double l) const { return std::max(1, static_cast<int>(std::lround(l * size_))); }

  // The sign's outline: sets alpha and paints it.
  void Shape(const std::vector<cv::Point2d>& poly, const cv::Scalar& colour) {
    const auto pts = Fixed(poly);
    cv::fillPoly(alpha_, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(255), cv::LINE_AA,
                 kShift);
    cv::fillPoly(bgr_, std::vector<std::vector<cv::Point>>{pts}, colour, cv::LINE_AA, kShift);
  }
  void ShapeDisc(double u, double v, double r, const cv::Scalar& colour) {
    cv::circle(alpha_, P(u, v), Len(r), cv::Scalar(255), cv::FILLED, cv::LINE_AA, kShift);
    cv::circle(bgr_, P(u, v), Len(r), colour, cv::FILLED, cv::LINE_AA, kShift);
  }

  // Paint inside the shape (alpha unchanged).
  void Fill(const std::vector<cv::Point2d>& poly, const cv::Scalar& colour) {
    cv::fillPoly(bgr_, std::vector<std::vector<cv::Point>>{Fixed(poly)}, colour, cv::LINE_AA,
                 kShift);
  }
  void Outline(const std::vector<cv::Point2d>& poly, double thickness, const cv::Scalar& colour) {
    cv::polylines(bgr_, std::vector<std::vector<cv::Point>>{Fixed(poly)}, true, colour,
                  Thick(thickness), cv::LINE_AA, kShift);
  }
  void Disc(double u, double v, double r, const cv::Scalar& colour) {
    cv::circle(bgr_, P(u, v), Len(r), colour, cv::FILLED, cv::LINE_AA, kShift);
  }
  void Ring(double u, double v, double r, double thickness, const cv::Scalar& colour) {
    cv::circle(bgr_, P(u, v), Len(r), colour, Thick(thickness), cv::LINE_AA, kShift);
  }
  void Line(double u0, double v0, double u1, double v1, double thickness,
            const cv::Scalar& colour) {
    cv::line(bgr_, P(u0, v0), P(u1, v1), colour, Thick(thickness), cv::LINE_AA, kShift);
  }
  void Polyline(const std::vector<cv::Point2d>& pts, double thickness, const cv::Scalar& colour) {
    cv::polylines(bgr_, std::vector<std::vector<cv::Point>>{Fixed(pts)}, false, colour,
                  Thick(thickness), cv::LINE_AA, kShift);
  }

  // Text centred at (u, v) (centre of the cap height), scaled so that it is
  // `width` wide or `height` tall, whichever is smaller. Strokes are thick
  // (weight * height): Hershey glyphs are single-stroke and look thin.
  void Text(const std::string& text, double u, double v, double width, double height,
            const cv::Scalar& colour, double weight = 0.16,
            int font = cv::FONT_HERSHEY_SIMPLEX) {
    const double h_px = height * size_;
    const int thickness = std::max(1, static_cast<int>(std::lround(weight * h_px)));
    int baseline = 0;
    const cv::Size unit = cv::getTextSize(text, font, 1.0, thickness, &baseline);
    // getTextSize includes the stroke in the width; keep it simple and scale
    // the glyph body to fit.
    double scale = std::min(width * size_ / std::max(1, unit.width),
                            h_px / std::max(1, unit.height));
    scale = std::max(scale, 0.05);
    const cv::Size s = cv::getTextSize(text, font, scale, thickness, &baseline);
    const cv::Point org(static_cast<int>(std::lround(u * size_ - 0.5 * s.width)),
                        static_cast<int>(std::lround(v * size_ + 0.5 * s.height)));
    cv::putText(bgr_, text, org, font, scale, colour, thickness, cv::LINE_AA);
  }

  cv::Mat Finish() const {
    // Keep the colour of transparent texels neutral (black); the renderer
    // uses premultiplied alpha so they never bleed into the shape.
    cv::Mat out;
    std::vector<cv::Mat> channels;
    cv::split(bgr_, channels);
    for (auto& c : channels) c.setTo(0, alpha_ == 0);
    channels.push_back(alpha_);
    cv::merge(channels, out);
    return out;
  }

 private:
  std::vector<cv::Point> Fixed(const std::vector<cv::Point2d>& poly) const {
    std::vector<cv::Point> pts;
    pts.reserve(poly.size());
    for (const auto& p : poly) pts.push_back(P(p.x, p.y));
    return pts;
  }

  int size_;
  cv::Mat bgr_, alpha_;
};

// Shrinks a polygon towards (cu, cv) by factor f.
std::vector<cv::Point2d> Scaled(const std::vector<cv::Point2d>& poly, double f, double cu,
                                double cv_) {
  std::vector<cv::Point2d> out;
  for (const auto& p : poly) out.push_back({cu + f * (p.x - cu), cv_ + f * (p.y - cv_)});
  return out;
}

std::vector<cv::Point2d> Octagon() {
  const double t = 0.5 * std::tan(M_PI / 8.0);  // half a side, flats on the square's edges
  return {{0.5 - t, 0}, {0.5 + t, 0}, {1, 0.5 - t}, {1, 0.5 + t},
          {0.5 + t, 1}, {0.5 - t, 1}, {0, 0.5 + t}, {0, 0.5 - t}};
}

std::vector<cv::Point2d> Diamond() { return {{0.5, 0}, {1, 0.5}, {0.5, 1}, {0, 0.5}}; }

void DrawStop(Canvas& c) {
  const auto oct = Octagon();
  c.Shape(oct, kWhite);
  c.Fill(Scaled(oct, 0.90, 0.5, 0.5), kRed);
  c.Text("STOP", 0.5, 0.5, 0.74, 0.30, kWhite, 0.17);
}

void DrawYield(Canvas& c) {
  // Downward equilateral triangle, full width, centred vertically.
  const double top = 0.5 * (1.0 - kSqrt3Half);
  const std::vector<cv::Point2d> tri = {{0, top}, {1, top}, {0.5, top + kSqrt3Half}};
  const double centroid_v = top + kSqrt3Half / 3.0;
  c.Shape(tri, kWhite);
  c.Fill(Scaled(tri, 0.96, 0.5, centroid_v), kRed);
  c.Fill(Scaled(tri, 0.56, 0.5, centroid_v), kWhite);
  c.Text("YIELD", 0.5, top + 0.205, 0.34, 0.08, kRed, 0.2);
}

void DrawDoNotEnter(Canvas& c) {
  c.ShapeDisc(0.5, 0.5, 0.5, kWhite);
  c.Disc(0.5, 0.5, 0.475, kRed);
  c.Fill({{0.14, 0.42}, {0.86, 0.42}, {0.86, 0.58}, {0.14, 0.58}}, kWhite);
  c.Text("DO NOT", 0.5, 0.285, 0.5, 0.085, kWhite, 0.2);
  c.Text("ENTER", 0.5, 0.715, 0.5, 0.085, kWhite, 0.2);
}

void DrawWarningDiamond(Canvas& c, const cv::Scalar& field) {
  const auto d = Diamond();
  c.Shape(d, field);
  c.Outline(Scaled(d, 0.90, 0.5, 0.5), 0.028, kBlack);
}

void DrawMergeLeft(Canvas& c) {
  DrawWarningDiamond(c, kYellow);
  // The through lane: a straight arrow up, left of centre; the merging lane
  // sweeps in from the lower right and joins it from the right, i.e. the
  // traffic merges to the left.
  const double x = 0.43;
  c.Line(x, 0.78, x, 0.33, 0.075, kBlack);
  c.Fill({{x - 0.11, 0.36}, {x + 0.11, 0.36}, {x, 0.19}}, kBlack);
  std::vector<cv::Point2d> curve;
  for (int i = 0; i <= 24; ++i) {  // quadratic Bezier (0.66,0.80) -> (0.66,0.56) -> (x,0.44)
    const double t = i / 24.0;
    const double u = (1 - t) * (1 - t) * 0.665 + 2 * (1 - t) * t * 0.665 + t * t * (x + 0.01);
    const double v = (1 - t) * (1 - t) * 0.80 + 2 * (1 - t) * t * 0.56 + t * t * 0.45;
    curve.push_back({u, v});
  }
  c.Polyline(curve, 0.065, kBlack);
}

void DrawCrosswalk(Canvas& c) {
  DrawWarningDiamond(c, kYellowGreen);
  // Walking pedestrian.
  c.Disc(0.50, 0.235, 0.048, kBlack);
  c.Line(0.50, 0.31, 0.475, 0.52, 0.07, kBlack);    // torso
  c.Line(0.495, 0.35, 0.40, 0.45, 0.045, kBlack);   // back arm
  c.Line(0.495, 0.35, 0.60, 0.43, 0.045, kBlack);   // front arm
  c.Line(0.475, 0.52, 0.395, 0.67, 0.05, kBlack);   // back leg
  c.Line(0.475, 0.52, 0.575, 0.66, 0.05, kBlack);   // front leg
  // The crossing: two transverse lines with zebra bars between them.
  c.Line(0.29, 0.705, 0.71, 0.705, 0.022, kBlack);
  c.Line(0.35, 0.79, 0.65, 0.79, 0.022, kBlack);
  for (int i = 0; i < 4; ++i) {
    const double u = 0.38 + 0.08 * i;
    c.Line(u, 0.72, u - 0.02, 0.775, 0.03, kBlack);
  }
}

void DrawSpeedLimit(Canvas& c) {
  const std::vector<cv::Point2d> rect = {{0.1, 0}, {0.9, 0}, {0.9, 1}, {0.1, 1}};
  c.Shape(rect, kWhite);
  c.Outline({{0.13, 0.03}, {0.87, 0.03}, {0.87, 0.97}, {0.13, 0.97}}, 0.02, kBlack);
  c.Text("SPEED", 0.5, 0.17, 0.6, 0.1, kBlack, 0.17);
  c.Text("LIMIT", 0.5, 0.33, 0.6, 0.1, kBlack, 0.17);
  c.Text("25", 0.5, 0.66, 0.56, 0.36, kBlack, 0.14);
}

void DrawOneWay(Canvas& c) {
  const double top = 1.0 / 3.0, bottom = 2.0 / 3.0;
  c.Shape({{0, top}, {1, top}, {1, bottom}, {0, bottom}}, kBlack);
  // White arrow pointing right with the legend in its shaft.
  c.Fill({{0.06, 0.44}, {0.74, 0.44}, {0.74, 0.39}, {0.94, 0.5}, {0.74, 0.61}, {0.74, 0.56},
          {0.06, 0.56}},
         kWhite);
  c.Text("ONE WAY", 0.40, 0.5, 0.56, 0.075, kBlack, 0.2);
}

void DrawNoParking(Canvas& c) {
  c.Shape({{0, 0}, {1, 0}, {1, 1}, {0, 1}}, kWhite);
  c.Outline({{0.04, 0.04}, {0.96, 0.04}, {0.96, 0.96}, {0.04, 0.96}}, 0.025, kBlack);
  c.Text("P", 0.5, 0.5, 0.4, 0.48, kBlack, 0.15);
  c.Ring(0.5, 0.5, 0.38, 0.09, kRed);
  const double d = 0.38 * std::sqrt(0.5);
  c.Line(0.5 - d, 0.5 - d, 0.5 + d, 0.5 + d, 0.09, kRed);
}

void DrawFigure(Canvas& c, double u, double v, double s) {
  // A child walking: head, torso, limbs; (u, v) the top of the head, s the height.
  c.Disc(u, v + 0.09 * s, 0.09 * s, kBlack);
  c.Line(u, v + 0.22 * s, u - 0.03 * s, v + 0.58 * s, 0.13 * s, kBlack);
  c.Line(u - 0.01 * s, v + 0.28 * s, u - 0.2 * s, v + 0.45 * s, 0.07 * s, kBlack);
  c.Line(u - 0.01 * s, v + 0.28 * s, u + 0.18 * s, v + 0.42 * s, 0.07 * s, kBlack);
  c.Line(u - 0.03 * s, v + 0.58 * s, u - 0.18 * s, v + 0.95 * s, 0.08 * s, kBlack);
  c.Line(u - 0.03 * s, v + 0.58 * s, u + 0.14 * s, v + 0.95 * s, 0.08 * s, kBlack);
}

void DrawSchool(Canvas& c) {
  const std::vector<cv::Point2d> pent = {{0.5, 0}, {1, 0.42}, {1, 1}, {0, 1}, {0, 0.42}};
  c.Shape(pent, kYellowGreen);
  c.Outline(Scaled(pent, 0.9, 0.5, 0.56), 0.025, kBlack);
  DrawFigure(c, 0.38, 0.34, 0.52);
  DrawFigure(c, 0.63, 0.42, 0.42);
}

struct SignEntry {
  const char* label;
  SignSize size;
  void (*draw)(Canvas&);
};

const std::vector<SignEntry>& Catalogue() {
  static const std::vector<SignEntry> entries = {
      {"crosswalk", {0.75, 0.75 * M_SQRT2, 0.75 * M_SQRT2}, DrawCrosswalk},
      {"do-not-enter", {0.75, 0.75, 0.75}, DrawDoNotEnter},
      {"merge-left", {0.75, 0.75 * M_SQRT2, 0.75 * M_SQRT2}, DrawMergeLeft},
      {"stop", {0.75, 0.75, 0.75}, DrawStop},
      {"yield", {0.9, 0.9, 0.9 * kSqrt3Half}, DrawYield},
      {"speed-limit", {0.75, 0.6, 0.75}, DrawSpeedLimit},
      {"one-way", {0.9, 0.9, 0.3}, DrawOneWay},
      {"no-parking", {0.6, 0.6, 0.6}, DrawNoParking},
      {"school", {0.75, 0.75, 0.75}, DrawSchool},
  };
  return entries;
}

const SignEntry& Find(const std::string& label) {
  for (const auto& e : Catalogue())
    if (label == e.label) return e;
  throw std::invalid_argument("unknown sign label '" + label +
                              "' (library: crosswalk, do-not-enter, merge-left, stop, yield; "
                              "distractors: speed-limit, one-way, no-parking, school)");
}

}  // namespace

std::vector<std::string> LibrarySignLabels() {
  return {"crosswalk", "do-not-enter", "merge-left", "stop", "yield"};
}

std::vector<std::string> DistractorSignLabels() {
  return {"speed-limit", "one-way", "no-parking", "school"};
}

SignSize SignDimensions(const std::string& label) { return Find(label).size; }

cv::Mat DrawSign(const std::string& label, int size_px) {
  const SignEntry& entry = Find(label);
  if (size_px < 16 || size_px > 8192)
    throw std::invalid_argument("DrawSign: size_px must be in [16, 8192], got " +
                                std::to_string(size_px));
  Canvas canvas(size_px);
  entry.draw(canvas);
  return canvas.Finish();
}

}  // namespace raven::sim
