#include "raven/source/image_folder_source.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <system_error>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "raven/source/image_file.h"
#include "raven/source/image_header.h"
#include "raven/source/source_internal.h"
#include "raven/core/supplementary_gray.h"

namespace raven {
namespace {

namespace fs = std::filesystem;
using source_internal::SizeString;

bool IsImageExtension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg";
}

// The image files of one folder, keyed by name without extension. More than
// one file per key is kept so that the ambiguity can be reported.
std::map<std::string, std::vector<fs::path>> ListImages(const fs::path& dir, const char* side) {
  std::error_code ec;
  const fs::file_status status = fs::status(dir, ec);
  if (ec || !fs::exists(status))
    throw std::runtime_error(std::string(side) + " image folder '" + dir.string() +
                             "' does not exist");
  if (!fs::is_directory(status))
    throw std::runtime_error(std::string(side) + " image folder '" + dir.string() +
                             "' is not a folder");
  std::map<std::string, std::vector<fs::path>> images;
  fs::directory_iterator it(dir, ec);
  for (; !ec && it != fs::directory_iterator(); it.increment(ec)) {
    std::error_code type_ec;
    if (!it->is_regular_file(type_ec) || !IsImageExtension(it->path())) continue;
    images[it->path().stem().string()].push_back(it->path());
  }
  if (ec)
    throw std::runtime_error(std::string(side) + " image folder '" + dir.string() +
                             "' cannot be listed: " + ec.message());
  if (images.empty())
    throw std::runtime_error(std::string(side) + " image folder '" + dir.string() +
                             "' holds no .png, .jpg or .jpeg files");
  for (auto& [stem, paths] : images) std::sort(paths.begin(), paths.end());
  return images;
}

// One name of the merged list: the files found under it on each side.
struct PairEntry {
  std::string stem;
  std::vector<fs::path> left, right;
};

// One side's file while a pair is read: its bytes (buffer reused across
// Read() calls) and parsed header.
struct SideFile {
  std::vector<uint8_t> bytes;
  ImageHeader header;
};

class ImageFolderSource : public StereoSource {
 public:
  ImageFolderSource(fs::path left_dir, fs::path right_dir, const SourceOptions& options,
                    std::string description)
      : left_dir_(std::move(left_dir)), right_dir_(std::move(right_dir)), options_(options) {
    auto left = ListImages(left_dir_, "left");
    auto right = ListImages(right_dir_, "right");
    // Merge the two sorted name lists.
    auto l = left.begin();
    auto r = right.begin();
    while (l != left.end() || r != right.end()) {
      PairEntry entry;
      if (r == right.end() || (l != left.end() && l->first < r->first)) {
        entry.stem = l->first;
        entry.left = std::move(l->second);
        ++l;
      } else if (l == left.end() || r->first < l->first) {
        entry.stem = r->first;
        entry.right = std::move(r->second);
        ++r;
      } else {
        entry.stem = l->first;
        entry.left = std::move(l->second);
        entry.right = std::move(r->second);
        ++l;
        ++r;
      }
      entries_.push_back(std::move(entry));
    }
    description_ = description.empty()
                       ? "image folders " + left_dir_.string() + " + " + right_dir_.string()
                       : std::move(description);
    description_ += " (" + std::to_string(entries_.size()) + " names)";
  }

  ReadResult Read(StereoFrame& frame) override {
    if (next_ >= static_cast<int64_t>(entries_.size())) return {ReadStatus::kEnd, next_, {}};
    const int64_t index = next_++;
    frame.index = index;
    std::string reason = ReadPair(entries_[static_cast<size_t>(index)], frame);
    if (!reason.empty()) {
      ++stats_.frames_skipped;
      return {ReadStatus::kSkipped, index, std::move(reason)};
    }
    ++stats_.frames_read;
    return {ReadStatus::kOk, index, {}};
  }

  std::optional<int64_t> FrameCount() const override {
    return static_cast<int64_t>(entries_.size());
  }

  std::string Describe() const override { return description_; }

 private:
  // Fills frame from entry; returns empty, or why the pair is skipped.
  std::string ReadPair(const PairEntry& entry, StereoFrame& frame) {
    if (entry.left.empty())
      return entry.right.front().string() + ": no partner in " + left_dir_.string() +
             " (no left image named " + entry.stem + ".png/.jpg/.jpeg)";
    if (entry.right.empty())
      return entry.left.front().string() + ": no partner in " + right_dir_.string() +
             " (no right image named " + entry.stem + ".png/.jpg/.jpeg)";
    for (const auto* paths : {&entry.left, &entry.right}) {
      if (paths->size() > 1)
        return (*paths)[0].string() + " and " + (*paths)[1].string() + " share the name '" +
               entry.stem + "': ambiguous pairing";
    }
    const fs::path& left_path = entry.left.front();
    const fs::path& right_path = entry.right.front();

    // Everything that can be known without decoding first, for both sides.
    for (auto [path, side] : {std::pair{&left_path, &left_file_}, std::pair{&right_path, &right_file_}}) {
      std::string error = CheckFile(*path, *side);
      if (!error.empty()) return path->string() + ": " + error;
    }
    const cv::Size left_size(static_cast<int>(left_file_.header.width),
                             static_cast<int>(left_file_.header.height));
    const cv::Size right_size(static_cast<int>(right_file_.header.width),
                              static_cast<int>(right_file_.header.height));
    std::string size_error = source_internal::CheckPairSize(
        left_size, left_path.string(), right_size, right_path.string(), options_);
    if (!size_error.empty()) return size_error;

    for (auto [path, side, image] : {std::tuple{&left_path, &left_file_, &frame.left},
                                     std::tuple{&right_path, &right_file_, &frame.right}}) {
      std::string error = Decode(*side, *image);
      if (!error.empty()) return path->string() + ": " + error;
    }
    SupplementaryGray(frame.left, frame.left_gray);
    SupplementaryGray(frame.right, frame.right_gray);
    frame.left_name = left_path.filename().string();
    frame.right_name = right_path.filename().string();
    return {};
  }

  // Reads the file and validates its header (image_file.h). Returns empty
  // or the error.
  std::string CheckFile(const fs::path& path, SideFile& file) const {
    const ImageFileLimits limits = Limits();
    std::string error = ReadImageFileBytes(path.string(), limits, file.bytes);
    if (!error.empty()) return error;
    return CheckImageBytes(file.bytes.data(), file.bytes.size(), limits, file.header);
  }

  // Decodes a checked file into image (CV_8UC3, buffer reused). Returns
  // empty or the error.
  static std::string Decode(const SideFile& file, cv::Mat& image) {
    return DecodeImageBytes(file.bytes.data(), file.bytes.size(), file.header, image);
  }

  ImageFileLimits Limits() const {
    ImageFileLimits limits;
    limits.max_image_side = options_.max_image_side;
    limits.max_image_pixels = options_.max_image_pixels;
    limits.max_file_bytes = options_.max_file_bytes;
    return limits;
  }

  fs::path left_dir_, right_dir_;
  SourceOptions options_;
  std::vector<PairEntry> entries_;
  std::string description_;
  int64_t next_ = 0;
  SideFile left_file_, right_file_;
};

}  // namespace

std::unique_ptr<StereoSource> OpenImageFolderPair(const std::string& left_dir,
                                                  const std::string& right_dir,
                                                  const SourceOptions& options,
                                                  const std::string& description) {
  source_internal::CheckOptionsOrThrow(options);
  return std::make_unique<ImageFolderSource>(left_dir, right_dir, options, description);
}

}  // namespace raven
