// Outputs written whole or not at all: write to a temporary file beside the
// target, then rename(2) over it (atomic on POSIX within one file system).
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

#include <opencv2/core.hpp>

namespace raven {

class AtomicFile {
 public:
  // Opens PATH.tmp.<pid> beside path. Throws std::runtime_error naming the
  // path when it cannot be created.
  explicit AtomicFile(std::filesystem::path path, std::ios::openmode mode = std::ios::out);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  // Removes the temporary file when Commit() was never called.
  ~AtomicFile();

  std::ofstream& stream() { return out_; }
  const std::filesystem::path& temp_path() const { return temp_path_; }

  // Flushes, closes and renames onto the target. Throws on a write error.
  void Commit();

 private:
  std::filesystem::path path_;
  std::filesystem::path temp_path_;
  std::ofstream out_;
  bool committed_ = false;
};

// Writes a whole string to path atomically.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& contents);

// cv::imwrite through a temporary file of the same extension, then renamed.
// Throws std::runtime_error naming the path on failure.
void WriteImageAtomically(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace raven
