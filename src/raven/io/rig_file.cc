#include "raven/io/rig_file.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <stdexcept>
#include <string_view>

#include <opencv2/core/persistence.hpp>

#include "raven/io/atomic_file.h"

namespace raven {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what);
}

// OpenCV 4.6's YAML parser (persistence_yml.cpp) loops forever when a
// document's top-level collection ends anywhere but at the end of the file
// and the three characters it then skips (taken to be "..." or "---") are
// followed by a '-' that does not begin "---": "%YAML:1.0\n t: d\nx---\n",
// "---AML:0\n----th: 160\n" (both found by fuzz_rig_file). Its XML and JSON
// parsers are not needed for rig files. So before the parser sees a file we
// check that it has the one shape in which that cannot happen, the shape
// cv::FileStorage writes and every hand-written rig file has:
//   - it begins with the %YAML header (so OpenCV picks the YAML parser);
//   - it is text: no control bytes but tab, CR and LF (a NUL makes OpenCV's
//     line reader splice two lines, which moves columns);
//   - before the first key only blank, comment and directive lines and one
//     "---" (alone, or followed by a comment);
//   - the first key starts in column 0, so the top-level map ends only at
//     the end of the file or at a "..." or "---" in column 0;
//   - after the first key no line starts with "..." or "---": one document.
// Returns "" or the first offence as "line N: what".
std::string CheckRigFileShape(const std::string& text) {
  if (text.compare(0, 5, "%YAML") != 0)
    return "line 1: not a YAML rig file (it must begin with a %YAML:1.0 header, as cv::FileStorage "
           "writes it)";
  bool in_map = false, seen_marker = false;
  int number = 0;
  for (size_t begin = 0; begin < text.size();) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    ++number;
    const std::string_view whole(text.data() + begin, end - begin);
    begin = end + 1;
    const auto at = [number](const std::string& what) {
      return "line " + std::to_string(number) + ": " + what;
    };
    for (const char c : whole) {
      const auto u = static_cast<unsigned char>(c);
      if (u < 0x20 && c != '\t' && c != '\r') {
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02X", u);
        return at(std::string("control byte ") + hex + " (a rig file is text)");
      }
    }
    // The parser drops what follows a CR on its line.
    const std::string_view line = whole.substr(0, whole.find('\r'));
    const size_t first = line.find_first_not_of(' ');
    if (in_map) {
      if (line.substr(0, 3) == "..." || line.substr(0, 3) == "---")
        return at("a second YAML document (a rig file holds one)");
      continue;
    }
    if (first == std::string_view::npos || line[first] == '#' || line[first] == '%') continue;
    if (line.substr(first, 3) == "---") {
      const std::string_view rest = line.substr(first + 3);
      const size_t more = rest.find_first_not_of(' ');
      if (more != std::string_view::npos && rest[more] != '#')
        return at("malformed YAML (the document marker \"---\" must stand alone on its line)");
      if (seen_marker) return at("a second YAML document (a rig file holds one)");
      seen_marker = true;
      continue;
    }
    const char c = line[first];
    if (first != 0 || !(std::isalnum(static_cast<unsigned char>(c)) || c == '_'))
      return at("expected a key (image_width: ...) starting in column 0");
    in_map = true;
  }
  return {};
}

cv::FileStorage Open(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) Fail(path, "no such file");
  {
    // A rig file is a few KiB; refuse anything far larger before reading it.
    constexpr std::uintmax_t kMaxBytes = std::uintmax_t{1} << 20;
    const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
    if (ec) Fail(path, "cannot read: " + ec.message());
    if (bytes > kMaxBytes)
      Fail(path, "too large for a rig file (" + std::to_string(bytes) + " bytes, at most " +
                     std::to_string(kMaxBytes) + ")");
    std::ifstream in(path, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in.good() && !in.eof()) Fail(path, "cannot read");
    if (const std::string e = CheckRigFileShape(text); !e.empty()) Fail(path, e);
  }
  cv::FileStorage fs;
  bool opened = false;
  try {
    opened = fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    Fail(path, std::string("cannot parse: ") + e.err);
  } catch (const std::exception& e) {
    // OpenCV's parser also lets std::length_error out on some malformed
    // input (found by fuzz_rig_file).
    Fail(path, std::string("cannot parse: ") + e.what());
  }
  if (!opened) Fail(path, "cannot open as YAML");
  return fs;
}

int ReadInt(const cv::FileNode& root, const std::string& path, const char* key) {
  const cv::FileNode n = root[key];
  if (n.empty() || n.isNone()) Fail(path, std::string(key) + ": missing");
  if (!n.isInt()) Fail(path, std::string(key) + ": expected an integer");
  return static_cast<int>(n);
}

double ReadReal(const cv::FileNode& n, const std::string& path, const std::string& key) {
  if (!n.isInt() && !n.isReal()) Fail(path, key + ": expected a number");
  // .nan/.inf are parsed by FileStorage as reals; Rig::Check() refuses them.
  return static_cast<double>(n);
}

std::optional<double> ReadOptionalReal(const cv::FileNode& root, const std::string& path,
                                       const char* key) {
  const cv::FileNode n = root[key];
  if (n.empty() || n.isNone()) return std::nullopt;
  return ReadReal(n, path, key);
}

double ReadRequiredReal(const cv::FileNode& root, const std::string& path, const char* key) {
  auto v = ReadOptionalReal(root, path, key);
  if (!v) Fail(path, std::string(key) + ": missing");
  return *v;
}

cv::Mat ReadMatrix(const cv::FileNode& n, const std::string& path, const std::string& key) {
  cv::Mat m;
  try {
    if (n.isMap()) {
      // Bound the declared shape before OpenCV allocates it: a few bytes of
      // "cols: 99999999" would otherwise make cv::read allocate gigabytes
      // (found by fuzz_rig_file). 64 is far above any rig matrix (3x3, an
      // 8x8 polynomial, N x 6 range bands).
      constexpr int kMaxSide = 64;
      const cv::FileNode rows = n["rows"], cols = n["cols"], data = n["data"];
      if (!rows.isInt() || !cols.isInt())
        Fail(path, key + ": opencv-matrix needs integer rows and cols");
      const int r = static_cast<int>(rows), c = static_cast<int>(cols);
      if (r < 1 || c < 1 || r > kMaxSide || c > kMaxSide)
        Fail(path, key + ": rows and cols must be in [1, " + std::to_string(kMaxSide) + "], got " +
                       std::to_string(r) + "x" + std::to_string(c));
      if (!data.isSeq() || data.size() != static_cast<size_t>(r) * static_cast<size_t>(c))
        Fail(path, key + ": data must hold rows x cols = " + std::to_string(r * c) + " numbers");
      n >> m;
    } else if (n.isSeq()) {
      std::vector<double> v;
      for (const auto& item : n) v.push_back(ReadReal(item, path, key));
      m = cv::Mat(v, true).reshape(1, 1);
    } else {
      Fail(path, key + ": expected a matrix");
    }
  } catch (const cv::Exception& e) {
    Fail(path, key + ": malformed matrix (" + e.err + ")");
  }
  if (m.empty()) Fail(path, key + ": empty matrix");
  if (m.channels() != 1) Fail(path, key + ": expected a single-channel matrix");
  cv::Mat d;
  m.convertTo(d, CV_64F);
  return d;
}

std::optional<LinearAngleModel> ReadAngleModel(const cv::FileNode& root, const std::string& path,
                                               const char* key) {
  const cv::FileNode n = root[key];
  if (n.empty() || n.isNone()) return std::nullopt;
  const cv::Mat m = ReadMatrix(n, path, key);
  if (m.total() != 2) Fail(path, std::string(key) + ": expected 1x2 (slope, intercept)");
  return LinearAngleModel{m.at<double>(0), m.at<double>(1)};
}

std::optional<PolynomialAngleModel> ReadPolynomial(const cv::FileNode& root,
                                                   const std::string& path, const char* key) {
  const cv::FileNode n = root[key];
  if (n.empty() || n.isNone()) return std::nullopt;
  if (!n.isMap()) Fail(path, std::string(key) + ": expected an opencv-matrix of coefficients");
  return PolynomialAngleModel{ReadMatrix(n, path, key)};
}

std::vector<RangeBandModel> ReadRangeModels(const cv::FileNode& root, const std::string& path) {
  const char* key = "range_models";
  const cv::FileNode n = root[key];
  if (n.empty() || n.isNone()) return {};
  const cv::Mat m = ReadMatrix(n, path, key);
  if (m.cols != 6)
    Fail(path, std::string(key) + ": expected N x 6 (min_disparity_px, max_disparity_px, alpha "
                                  "slope, alpha intercept, beta slope, beta intercept), got " +
                   std::to_string(m.rows) + "x" + std::to_string(m.cols));
  std::vector<RangeBandModel> bands;
  for (int r = 0; r < m.rows; ++r) {
    const double* v = m.ptr<double>(r);
    bands.push_back(RangeBandModel{v[0], v[1], {v[2], v[3]}, {v[4], v[5]}});
  }
  return bands;
}

// M1..T from one or two FileStorage roots.
std::optional<OpenCvCalibration> ReadCalibration(const cv::FileNode& a, const std::string& path_a,
                                                 const cv::FileNode& b, const std::string& path_b) {
  static const char* kKeys[] = {"M1", "D1", "M2", "D2", "R", "T"};
  int present = 0;
  for (const char* key : kKeys) {
    if (!a[key].empty() || !b[key].empty()) ++present;
  }
  if (present == 0) return std::nullopt;
  OpenCvCalibration c;
  cv::Mat* targets[] = {&c.M1, &c.D1, &c.M2, &c.D2, &c.R, &c.T};
  for (int i = 0; i < 6; ++i) {
    const char* key = kKeys[i];
    if (!a[key].empty()) {
      *targets[i] = ReadMatrix(a[key], path_a, key);
    } else if (!b[key].empty()) {
      *targets[i] = ReadMatrix(b[key], path_b, key);
    } else {
      Fail(path_a, std::string(key) + ": missing (M1, D1, M2, D2, R, T must be given together)");
    }
  }
  return c;
}

// The top level of a rig file must be a mapping: FileNode::operator[] on a
// sequence or a scalar throws cv::Exception (found by fuzz_rig_file:
// "%YAML:1.0\n-"), which would reach the user without the file's name.
cv::FileNode RootMap(const cv::FileStorage& fs, const std::string& path) {
  const cv::FileNode root = fs.root();
  if (!root.isMap()) Fail(path, "expected a mapping of keys (image_width: ...) at the top level");
  return root;
}

Rig Validated(Rig rig, const std::string& path) {
  if (const std::string e = rig.Check(); !e.empty()) Fail(path, e);
  return rig;
}

}  // namespace

Rig ReadRigFile(const std::string& path) {
  cv::FileStorage fs = Open(path);
  const cv::FileNode root = RootMap(fs, path);
  Rig rig;
  // Any OpenCV error left while reading still names the file.
  try {
    rig.image_width = ReadInt(root, path, "image_width");
    rig.image_height = ReadInt(root, path, "image_height");
    rig.baseline_m = ReadRequiredReal(root, path, "baseline_m");
    rig.hfov_deg = ReadRequiredReal(root, path, "hfov_deg");
    rig.vfov_deg = ReadRequiredReal(root, path, "vfov_deg");
    rig.camera_height_m = ReadOptionalReal(root, path, "camera_height_m");
    rig.alpha_model = ReadAngleModel(root, path, "alpha_model");
    rig.beta_model = ReadAngleModel(root, path, "beta_model");
    rig.calibration = ReadCalibration(root, path, root, path);
    rig.alpha_poly = ReadPolynomial(root, path, "alpha_poly");
    rig.beta_poly = ReadPolynomial(root, path, "beta_poly");
    rig.range_models = ReadRangeModels(root, path);
  } catch (const cv::Exception& e) {
    Fail(path, std::string("cannot read: ") + e.err);
  }
  return Validated(std::move(rig), path);
}

Rig ReadOpenCvStereoCalib(const std::string& intrinsics_path, const std::string& extrinsics_path,
                          int image_width, int image_height) {
  cv::FileStorage intrinsics = Open(intrinsics_path);
  cv::FileStorage extrinsics = Open(extrinsics_path);
  const cv::FileNode a = RootMap(intrinsics, intrinsics_path);
  const cv::FileNode b = RootMap(extrinsics, extrinsics_path);
  Rig rig;
  rig.calibration = ReadCalibration(a, intrinsics_path, b, extrinsics_path);
  if (!rig.calibration) Fail(intrinsics_path, "M1: missing");
  for (const cv::FileNode* n : {&a, &b}) {
    if (!(*n)["image_width"].empty() && image_width <= 0)
      image_width = ReadInt(*n, n == &a ? intrinsics_path : extrinsics_path, "image_width");
    if (!(*n)["image_height"].empty() && image_height <= 0)
      image_height = ReadInt(*n, n == &a ? intrinsics_path : extrinsics_path, "image_height");
  }
  if (image_width <= 0 || image_height <= 0)
    Fail(intrinsics_path, "image_width/image_height: not in the file; give the image size");
  rig.image_width = image_width;
  rig.image_height = image_height;
  // The view-angle fields describe the right camera (camera 2, the reference).
  const cv::Mat& M2 = rig.calibration->M2;
  if (M2.rows == 3 && M2.cols == 3 && M2.at<double>(0, 0) > 0 && M2.at<double>(1, 1) > 0) {
    rig.hfov_deg = 2.0 * std::atan(0.5 * image_width / M2.at<double>(0, 0)) * kRadToDeg;
    rig.vfov_deg = 2.0 * std::atan(0.5 * image_height / M2.at<double>(1, 1)) * kRadToDeg;
  }
  rig.baseline_m = cv::norm(rig.calibration->T);
  return Validated(std::move(rig), extrinsics_path);
}

void WriteRigFile(const std::string& path, const Rig& rig) {
  if (const std::string e = rig.Check(); !e.empty())
    throw std::invalid_argument("rig: " + e);
  std::string text;
  try {
    cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY |
                                   cv::FileStorage::FORMAT_YAML);
    fs << "image_width" << rig.image_width;
    fs << "image_height" << rig.image_height;
    fs << "baseline_m" << rig.baseline_m;
    fs << "hfov_deg" << rig.hfov_deg;
    fs << "vfov_deg" << rig.vfov_deg;
    if (rig.camera_height_m) fs << "camera_height_m" << *rig.camera_height_m;
    if (rig.alpha_model)
      fs << "alpha_model"
         << cv::Mat(cv::Matx12d(rig.alpha_model->slope_deg_per_px, rig.alpha_model->intercept_deg));
    if (rig.beta_model)
      fs << "beta_model"
         << cv::Mat(cv::Matx12d(rig.beta_model->slope_deg_per_px, rig.beta_model->intercept_deg));
    if (rig.alpha_poly) fs << "alpha_poly" << rig.alpha_poly->coefficients;
    if (rig.beta_poly) fs << "beta_poly" << rig.beta_poly->coefficients;
    if (!rig.range_models.empty()) {
      cv::Mat bands(static_cast<int>(rig.range_models.size()), 6, CV_64F);
      for (int r = 0; r < bands.rows; ++r) {
        const RangeBandModel& b = rig.range_models[r];
        const double v[6] = {b.min_disparity_px, b.max_disparity_px, b.alpha.slope_deg_per_px,
                             b.alpha.intercept_deg, b.beta.slope_deg_per_px, b.beta.intercept_deg};
        for (int k = 0; k < 6; ++k) bands.at<double>(r, k) = v[k];
      }
      fs << "range_models" << bands;
    }
    if (rig.calibration) {
      const OpenCvCalibration& c = *rig.calibration;
      fs << "M1" << c.M1 << "D1" << c.D1 << "M2" << c.M2 << "D2" << c.D2;
      fs << "R" << c.R << "T" << c.T;
    }
    text = fs.releaseAndGetString();
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot format rig: " + e.err);
  }
  WriteFileAtomically(path, text);
}

}  // namespace raven
