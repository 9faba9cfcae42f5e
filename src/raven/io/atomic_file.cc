#include "raven/io/atomic_file.h"

#include <unistd.h>

#include <cstdio>
#include <stdexcept>
#include <system_error>

#include <opencv2/imgcodecs.hpp>

namespace raven {
namespace {

std::filesystem::path TempPathFor(const std::filesystem::path& path) {
  // Keep the extension last so that cv::imwrite still picks the codec.
  std::filesystem::path temp = path;
  std::string name = ".";
  name += path.stem().string();
  name += ".tmp";
  name += std::to_string(::getpid());
  name += path.extension().string();
  temp.replace_filename(name);
  return temp;
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path path, std::ios::openmode mode)
    : path_(std::move(path)), temp_path_(TempPathFor(path_)) {
  out_.open(temp_path_, mode | std::ios::out | std::ios::trunc);
  if (!out_) throw std::runtime_error(path_.string() + ": cannot create file");
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::error_code ignored;
    std::filesystem::remove(temp_path_, ignored);
  }
}

void AtomicFile::Commit() {
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok || out_.fail()) {
    std::error_code ignored;
    std::filesystem::remove(temp_path_, ignored);
    committed_ = true;
    throw std::runtime_error(path_.string() + ": write failed");
  }
  std::error_code ec;
  std::filesystem::rename(temp_path_, path_, ec);
  committed_ = true;
  if (ec) {
    std::filesystem::remove(temp_path_, ec);
    throw std::runtime_error(path_.string() + ": cannot rename temporary file: " + ec.message());
  }
}

void WriteFileAtomically(const std::filesystem::path& path, const std::string& contents) {
  AtomicFile file(path, std::ios::binary);
  file.stream() << contents;
  file.Commit();
}

void WriteImageAtomically(const std::filesystem::path& path, const cv::Mat& image) {
  const std::filesystem::path temp = TempPathFor(path);
  bool ok = false;
  try {
    ok = cv::imwrite(temp.string(), image);
  } catch (const cv::Exception& e) {
    std::error_code ignored;
    std::filesystem::remove(temp, ignored);
    throw std::runtime_error(path.string() + ": cannot write image: " + e.what());
  }
  std::error_code ec;
  if (!ok) {
    std::filesystem::remove(temp, ec);
    throw std::runtime_error(path.string() + ": cannot write image");
  }
  std::filesystem::rename(temp, path, ec);
  if (ec) {
    std::filesystem::remove(temp, ec);
    throw std::runtime_error(path.string() + ": cannot rename temporary file");
  }
}

}  // namespace raven
