#include "raven/recognition/sign_views.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "raven/sim/noise.h"
#include "raven/sim/sign_drawing.h"

namespace raven::recognition {
namespace {

std::string Num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", v);
  return buffer;
}

bool KnownSign(const std::string& label) {
  for (const auto& list : {sim::LibrarySignLabels(), sim::DistractorSignLabels()})
    for (const std::string& l : list)
      if (l == label) return true;
  return false;
}

// A procedural background of the kinds a roadside sign stands against:
// sky, foliage, a wall or building, soil. Fractal value noise (sim/noise.h)
// in a random colour pair, features a few pixels across.
cv::Mat Background(int width, int height, std::mt19937_64& rng) {
  struct Palette {
    cv::Vec3d a, b;  // BGR end points of the texture's colour ramp
  };
  const Palette palettes[] = {
      {{235, 205, 170}, {205, 190, 175}},  // sky: pale blue to grey-white
      {{40, 95, 50}, {20, 45, 30}},        // foliage: green to dark green
      {{150, 150, 155}, {90, 95, 100}},    // wall / building: greys
      {{80, 120, 150}, {45, 70, 95}},      // soil, dry grass: browns
  };
  const Palette& p = palettes[rng() % 4];
  const double brightness = sim::UniformRange(rng, 0.6, 1.3);
  const double cell = sim::UniformRange(rng, 2.0, 8.0);
  const uint32_t seed = static_cast<uint32_t>(rng());
  const double ox = sim::UniformRange(rng, 0, 1000), oy = sim::UniformRange(rng, 0, 1000);
  cv::Mat bg(height, width, CV_32FC3);
  for (int y = 0; y < height; ++y) {
    cv::Vec3f* row = bg.ptr<cv::Vec3f>(y);
    for (int x = 0; x < width; ++x) {
      const double t = sim::Fbm2(ox + x / cell, oy + y / cell, 3, seed, 1.0 / cell);
      for (int c = 0; c < 3; ++c)
        row[x][c] = static_cast<float>(std::min(255.0, brightness * (p.a[c] + (p.b[c] - p.a[c]) * t)));
    }
  }
  return bg;
}

}  // namespace

std::optional<SignCamera> SignCameraByName(std::string_view name) {
  if (name == "raven") return SignCamera{};
  if (name == "hd") {
    // sim/scenario.cc "hd": 1280x720, true 60x36 deg (square pixels).
    SignCamera c;
    c.width_px = 1280;
    c.height_px = 720;
    c.hfov_deg = 60.0;
    c.vfov_deg = 36.0;
    return c;
  }
  return std::nullopt;
}

double SignCamera::fx_px() const { return 0.5 * width_px / std::tan(0.5 * hfov_deg * M_PI / 180.0); }
double SignCamera::fy_px() const { return 0.5 * height_px / std::tan(0.5 * vfov_deg * M_PI / 180.0); }

std::string SignCamera::Check() const {
  if (width_px < 16 || height_px < 16 || width_px > 8192 || height_px > 8192)
    return "width_px, height_px: must be in [16, 8192]";
  if (!(hfov_deg > 1.0 && hfov_deg < 170.0)) return "hfov_deg: must be in (1, 170), got " + Num(hfov_deg);
  if (!(vfov_deg > 1.0 && vfov_deg < 170.0)) return "vfov_deg: must be in (1, 170), got " + Num(vfov_deg);
  return {};
}

std::string SignViewParams::Check() const {
  if (!KnownSign(label)) return "label: unknown sign '" + label + "'";
  if (!(distance_m >= 0.5 && distance_m <= 500.0)) return "distance_m: must be in [0.5, 500], got " + Num(distance_m);
  if (!(std::abs(rotation_deg) <= 90.0)) return "rotation_deg: must be in [-90, 90], got " + Num(rotation_deg);
  if (!(illumination > 0.0 && illumination <= 4.0)) return "illumination: must be in (0, 4], got " + Num(illumination);
  if (!(noise_sigma >= 0.0 && noise_sigma <= 64.0)) return "noise_sigma: must be in [0, 64], got " + Num(noise_sigma);
  if (!(blur_sigma_px >= 0.0 && blur_sigma_px <= 10.0))
    return "blur_sigma_px: must be in [0, 10], got " + Num(blur_sigma_px);
  if (!(offset_x_px >= 0.0 && offset_x_px < 1.0 && offset_y_px >= 0.0 && offset_y_px < 1.0))
    return "offset_x_px, offset_y_px: must be in [0, 1)";
  if (!(box_jitter_px >= 0.0 && box_jitter_px <= 8.0))
    return "box_jitter_px: must be in [0, 8], got " + Num(box_jitter_px);
  return {};
}

SignView RenderSignView(const SignViewParams& params, const SignCamera& camera) {
  if (const std::string e = params.Check(); !e.empty()) throw std::invalid_argument("sign view: " + e);
  if (const std::string e = camera.Check(); !e.empty()) throw std::invalid_argument("sign camera: " + e);
  std::mt19937_64 rng(sim::DeriveSeed(params.seed, 0x5167));
  const sim::SignSize size = sim::SignDimensions(params.label);
  const double side_m = std::max(size.width_m, size.height_m);  // the drawing's square
  const double fx = camera.fx_px(), fy = camera.fy_px();
  const double side_x = side_m * fx / params.distance_m, side_y = side_m * fy / params.distance_m;

  // Patch: the rotated square's extent plus a margin of background.
  const double theta = params.rotation_deg * M_PI / 180.0;
  const double ext = std::abs(std::cos(theta)) + std::abs(std::sin(theta));
  const int margin = std::max(3, static_cast<int>(std::ceil(0.3 * std::max(side_x, side_y))));
  const int pw = static_cast<int>(std::ceil(side_x * ext)) + 2 * margin;
  const int ph = static_cast<int>(std::ceil(side_y * ext)) + 2 * margin;
  const double cx = 0.5 * pw + params.offset_x_px, cy = 0.5 * ph + params.offset_y_px;

  // Supersampling: at least ~96 samples across the sign, at most 24 per pixel.
  const int ss = std::clamp(static_cast<int>(std::ceil(96.0 / std::min(side_x, side_y))), 4, 24);
  const int texture_px = std::clamp(static_cast<int>(std::lround(std::max(side_x, side_y) * ss)), 64, 2048);
  const cv::Mat texture = sim::DrawSign(params.label, texture_px);  // premultiplied BGRA

  // Texture index (u, v) -> supersampled patch index: texel centre u + 0.5 is
  // at p = ((u + 0.5) / N - 0.5) side_m metres right of the sign's centre
  // (q likewise, down); rotated anticlockwise as seen (y down); projected
  // with fx, fy; sample index = ss * position - 0.5.
  const double n = texture_px;
  const double c = std::cos(theta), s = std::sin(theta);
  const double kx = fx / params.distance_m * side_m / n * ss, ky = fy / params.distance_m * side_m / n * ss;
  // x_img(ss) = ss*cx - 0.5 + kx * ( c * (u + 0.5 - n/2) + s * (v + 0.5 - n/2))
  // y_img(ss) = ss*cy - 0.5 + ky * (-s * (u + 0.5 - n/2) + c * (v + 0.5 - n/2))
  const double h = 0.5 - 0.5 * n;
  cv::Matx23d m(kx * c, kx * s, ss * cx - 0.5 + kx * (c * h + s * h),
                -ky * s, ky * c, ss * cy - 0.5 + ky * (-s * h + c * h));
  cv::Mat sign_ss;
  cv::warpAffine(texture, sign_ss, m, cv::Size(pw * ss, ph * ss), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                 cv::Scalar(0, 0, 0, 0));

  // Background at patch resolution, enlarged to the supersampled grid.
  cv::Mat bg = Background(pw, ph, rng), bg_ss;
  cv::resize(bg, bg_ss, cv::Size(pw * ss, ph * ss), 0, 0, cv::INTER_LINEAR);

  // Composite (premultiplied): out = g * sign + (1 - alpha) * bg.
  cv::Mat composite(ph * ss, pw * ss, CV_32FC3), alpha_ss(ph * ss, pw * ss, CV_32FC1);
  int min_x = pw * ss, max_x = -1, min_y = ph * ss, max_y = -1;
  for (int y = 0; y < ph * ss; ++y) {
    const cv::Vec4b* sp = sign_ss.ptr<cv::Vec4b>(y);
    const cv::Vec3f* bp = bg_ss.ptr<cv::Vec3f>(y);
    cv::Vec3f* op = composite.ptr<cv::Vec3f>(y);
    float* ap = alpha_ss.ptr<float>(y);
    for (int x = 0; x < pw * ss; ++x) {
      const float a = sp[x][3] * (1.0f / 255.0f);
      ap[x] = a;
      for (int k = 0; k < 3; ++k)
        op[x][k] = static_cast<float>(params.illumination) * sp[x][k] + (1.0f - a) * bp[x][k];
      if (sp[x][3] >= 128) {
        min_x = std::min(min_x, x);
        max_x = std::max(max_x, x);
        min_y = std::min(min_y, y);
        max_y = std::max(max_y, y);
      }
    }
  }
  if (max_x < 0) throw std::logic_error("sign view: the sign left the patch");
  cv::Mat patch, alpha;
  cv::resize(composite, patch, cv::Size(pw, ph), 0, 0, cv::INTER_AREA);
  cv::resize(alpha_ss, alpha, cv::Size(pw, ph), 0, 0, cv::INTER_AREA);
  if (params.blur_sigma_px > 0.0)
    cv::GaussianBlur(patch, patch, cv::Size(0, 0), params.blur_sigma_px, params.blur_sigma_px,
                     cv::BORDER_REPLICATE);
  if (params.noise_sigma > 0.0) {
    sim::GaussianSource gauss(sim::DeriveSeed(params.seed, 0x4015e));
    for (int y = 0; y < ph; ++y) {
      cv::Vec3f* row = patch.ptr<cv::Vec3f>(y);
      for (int x = 0; x < pw; ++x)
        for (int k = 0; k < 3; ++k) row[x][k] += static_cast<float>(params.noise_sigma * gauss.Next());
    }
  }
  SignView view;
  view.params = params;
  patch.convertTo(view.image, CV_8UC3);  // rounds and saturates
  alpha.convertTo(view.alpha, CV_8UC1, 255.0);

  // The box: the half-coverage extent in patch pixels, rounded.
  const auto round_px = [&](int sample_edge) { return static_cast<int>(std::lround(sample_edge / static_cast<double>(ss))); };
  int x0 = round_px(min_x), x1 = round_px(max_x + 1), y0 = round_px(min_y), y1 = round_px(max_y + 1);
  if (x1 <= x0) x1 = x0 + 1;
  if (y1 <= y0) y1 = y0 + 1;
  if (params.box_jitter_px > 0.0) {
    const int j = static_cast<int>(std::floor(params.box_jitter_px));
    const auto jitter = [&] { return j == 0 ? 0 : static_cast<int>(rng() % (2 * j + 1)) - j; };
    x0 += jitter();
    x1 += jitter();
    y0 += jitter();
    y1 += jitter();
    x0 = std::clamp(x0, 0, pw - 1);
    y0 = std::clamp(y0, 0, ph - 1);
    x1 = std::clamp(x1, x0 + 1, pw);
    y1 = std::clamp(y1, y0 + 1, ph);
  }
  view.box = cv::Rect(x0, y0, x1 - x0, y1 - y0) & cv::Rect(0, 0, pw, ph);
  return view;
}

std::string SignViewSetOptions::Check() const {
  for (const std::string& l : labels)
    if (!KnownSign(l)) return "labels: unknown sign '" + l + "'";
  if (views_per_label < 2 || views_per_label > 100000)
    return "views_per_label: must be in [2, 100000], got " + std::to_string(views_per_label);
  if (!(min_distance_m >= 0.5 && max_distance_m >= min_distance_m && max_distance_m <= 500.0))
    return "min_distance_m, max_distance_m: need 0.5 <= min <= max <= 500";
  if (!(max_rotation_deg >= 0.0 && max_rotation_deg <= 90.0)) return "max_rotation_deg: must be in [0, 90]";
  if (!(min_illumination > 0.0 && max_illumination >= min_illumination && max_illumination <= 4.0))
    return "min_illumination, max_illumination: need 0 < min <= max <= 4";
  if (!(noise_sigma >= 0.0 && noise_sigma <= 64.0)) return "noise_sigma: must be in [0, 64]";
  if (!(min_blur_sigma_px >= 0.0 && max_blur_sigma_px >= min_blur_sigma_px && max_blur_sigma_px <= 10.0))
    return "min_blur_sigma_px, max_blur_sigma_px: need 0 <= min <= max <= 10";
  if (!(box_jitter_px >= 0.0 && box_jitter_px <= 8.0)) return "box_jitter_px: must be in [0, 8]";
  return {};
}

std::vector<SignView> RenderSignViewSet(const SignViewSetOptions& options, const SignCamera& camera) {
  if (const std::string e = options.Check(); !e.empty()) throw std::invalid_argument("sign view set: " + e);
  const std::vector<std::string> labels = options.labels.empty() ? sim::LibrarySignLabels() : options.labels;
  std::vector<SignView> views;
  views.reserve(labels.size() * options.views_per_label);
  for (size_t l = 0; l < labels.size(); ++l) {
    std::mt19937_64 rng(sim::DeriveSeed(options.seed, 0x71e5, l));
    for (int i = 0; i < options.views_per_label; ++i) {
      SignViewParams p;
      p.label = labels[l];
      p.distance_m = std::exp(sim::UniformRange(rng, std::log(options.min_distance_m), std::log(options.max_distance_m)));
      p.rotation_deg = sim::UniformRange(rng, -options.max_rotation_deg, options.max_rotation_deg);
      p.illumination = sim::UniformRange(rng, options.min_illumination, options.max_illumination);
      p.noise_sigma = options.noise_sigma;
      p.blur_sigma_px = sim::UniformRange(rng, options.min_blur_sigma_px, options.max_blur_sigma_px);
      p.offset_x_px = sim::Uniform01(rng);
      p.offset_y_px = sim::Uniform01(rng);
      p.box_jitter_px = options.box_jitter_px;
      p.seed = rng();
      views.push_back(RenderSignView(p, camera));
    }
  }
  return views;
}

cv::Mat LibraryImage(const SignView& view) {
  cv::Mat bgra;
  const cv::Mat planes[] = {view.image(view.box), view.alpha(view.box)};
  cv::merge(planes, 2, bgra);
  return bgra;
}

std::string ViewFileName(const SignView& view, int index) {
  char buffer[96];
  std::snprintf(buffer, sizeof buffer, "v%03d_d%05.1fm_r%+05.1f_i%.2f.png", index, view.params.distance_m,
                view.params.rotation_deg, view.params.illumination);
  return buffer;
}

std::vector<LabelledImage> AsLabelledImages(const std::vector<SignView>& views) {
  std::vector<LabelledImage> out;
  out.reserve(views.size());
  int index = 0;
  std::string last;
  for (const SignView& v : views) {
    if (v.params.label != last) {
      index = 0;
      last = v.params.label;
    }
    LabelledImage li;
    li.label = v.params.label;
    li.image = LibraryImage(v);
    li.source = v.params.label + "/" + ViewFileName(v, index++);
    out.push_back(std::move(li));
  }
  return out;
}

}  // namespace raven::recognition
