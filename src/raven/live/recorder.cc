#include "raven/live/recorder.h"

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "raven/io/rig_file.h"

namespace raven::live {
namespace fs = std::filesystem;
namespace {

bool HasImages(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return false;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string ext = entry.path().extension().string();
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".PNG" || ext == ".JPG") return true;
  }
  return false;
}

// Temporary name in the same folder (same file system: rename is atomic);
// a dot name with another extension, so sequence readers never list it.
void WritePngAtomically(const fs::path& path, const cv::Mat& image, int compression) {
  std::string name = ".";  // appended piecewise: GCC 12 misreports "." + string (-Wrestrict)
  name += path.filename().string();
  name += ".partial";
  const fs::path temp = path.parent_path() / name;
  const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, compression};
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes, params))
    throw std::runtime_error(path.string() + ": cannot encode PNG");
  {
    FILE* f = std::fopen(temp.c_str(), "wb");
    if (!f) throw std::runtime_error(path.string() + ": cannot create file");
    const size_t n = std::fwrite(bytes.data(), 1, bytes.size(), f);
    const bool ok = n == bytes.size() && std::fflush(f) == 0;
    std::fclose(f);
    if (!ok) {
      std::error_code ignored;
      fs::remove(temp, ignored);
      throw std::runtime_error(path.string() + ": write failed (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(temp, path, ec);
  if (ec) throw std::runtime_error(path.string() + ": cannot rename into place: " + ec.message());
}

}  // namespace

std::string RecorderOptions::Check() const {
  if (dir.empty()) return "dir: must not be empty";
  if (png_compression < 0 || png_compression > 9)
    return "png_compression: must be in [0, 9], got " + std::to_string(png_compression);
  return {};
}

SequenceRecorder::SequenceRecorder(const RecorderOptions& options, const Rig& rig)
    : options_(options) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("SequenceRecorder: " + e);
  const fs::path dir(options.dir);
  if (HasImages(dir / "left") || HasImages(dir / "right"))
    throw std::runtime_error(options.dir + ": already holds a recording (left/ or right/ images); "
                             "choose a new folder");
  std::error_code ec;
  fs::create_directories(dir / "left", ec);
  if (!ec) fs::create_directories(dir / "right", ec);
  if (ec) throw std::runtime_error(options.dir + ": cannot create the sequence folder: " + ec.message());
  WriteRigFile((dir / "rig.yml").string(), rig);
}

void SequenceRecorder::Write(const cv::Mat& left, const cv::Mat& right) {
  if (left.type() != CV_8UC3 || right.type() != CV_8UC3 || left.size() != right.size() || left.empty())
    throw std::invalid_argument("SequenceRecorder::Write: a pair of CV_8UC3 images of one size");
  char name[32];
  std::snprintf(name, sizeof name, "%06lld.png", static_cast<long long>(frames_));
  const fs::path dir(options_.dir);
  WritePngAtomically(dir / "left" / name, left, options_.png_compression);
  WritePngAtomically(dir / "right" / name, right, options_.png_compression);
  ++frames_;
}

}  // namespace raven::live
