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

// Reads the whole file into bytes. Returns empty or the error.
std::string ReadFileBytes(const fs::path& path, int64_t max_file_bytes,
                          std::vector<uint8_t>& bytes) {
  std::error_code ec;
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) return "cannot be read: " + ec.message();
  if (size > static_cast<uintmax_t>(max_file_bytes))
    return "file is " + std::to_string(size) + " bytes, over max_file_bytes " +
           std::to_string(max_file_bytes);
  bytes.resize(static_cast<size_t>(size));
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) return "cannot be opened";
  const size_t got = bytes.empty() ? 0 : std::fread(bytes.data(), 1, bytes.size(), file);
  const bool read_error = std::ferror(file) != 0;
  std::fclose(file);
  if (read_error) return "read error";
  // The file may have shrunk since file_size(): what was read is the file.
  bytes.resize(got);
  return {};
}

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

  // Reads the file and validates its header. Returns empty or the error.
  std::string CheckFile(const fs::path& path, SideFile& file) const {
    std::string error = ReadFileBytes(path, options_.max_file_bytes, file.bytes);
    if (!error.empty()) return error;
    file.header = ParseImageHeader(file.bytes.data(), file.bytes.size());
    const ImageHeader& h = file.header;
    if (!h.error.empty()) return h.error;
    const std::string format = ToString(h.format);
    if (h.width > options_.max_image_side || h.height > options_.max_image_side)
      return format + " header declares " + SizeString(h.width, h.height) +
             ", over max_image_side " + std::to_string(options_.max_image_side) +
             " (refused before decoding)";
    if (h.width * h.height > options_.max_image_pixels)
      return format + " header declares " + SizeString(h.width, h.height) + " = " +
             std::to_string(h.width * h.height) + " pixels, over max_image_pixels " +
             std::to_string(options_.max_image_pixels) + " (refused before decoding)";
    if (!h.has_end_marker)
      return h.format == ImageFormat::kPng ? "truncated PNG (no IEND chunk at the end)"
                                           : "truncated JPEG (no end-of-image marker)";
    return {};
  }

  // Decodes a checked file into image (CV_8UC3, buffer reused). Returns
  // empty or the error.
  static std::string Decode(const SideFile& file, cv::Mat& image) {
    const std::string format = ToString(file.header.format);
    const cv::Mat encoded(1, static_cast<int>(file.bytes.size()), CV_8UC1,
                          const_cast<uint8_t*>(file.bytes.data()));
    try {
      // Decoding into image reuses its buffer when the size is unchanged.
      cv::imdecode(encoded, cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION, &image);
    } catch (const cv::Exception& e) {
      return "corrupt " + format + " (decoder error: " + e.msg + ")";
    }
    if (image.empty()) return "truncated or corrupt " + format + " (decoder failed)";
    if (image.type() != CV_8UC3)
      return format + " decoded to unexpected type " + cv::typeToString(image.type());
    if (image.cols != file.header.width || image.rows != file.header.height)
      return format + " decoded to " + SizeString(image.size()) + " but its header declares " +
             SizeString(file.header.width, file.header.height);
    return {};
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
