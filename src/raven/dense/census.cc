#include "raven/dense/census.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

#include <opencv2/core/hal/intrin.hpp>

#include "raven/dense/simd_util.h"

namespace raven::dense {
namespace {

void CheckWindow(int window_width, int window_height) {
  if (window_width < 1 || window_height < 1 || window_width % 2 == 0 || window_height % 2 == 0)
    throw std::invalid_argument("census window must have odd positive sides, got " +
                                std::to_string(window_width) + "x" + std::to_string(window_height));
  const int bits = CensusBits(window_width, window_height);
  if (bits < 1 || bits > 64)
    throw std::invalid_argument("census window " + std::to_string(window_width) + "x" +
                                std::to_string(window_height) + " needs " + std::to_string(bits) +
                                " bits; must be 1..64");
}

// (dx, dy) of bit i: raster order over the window, centre skipped.
void WindowOffsets(int window_width, int window_height, std::vector<cv::Point>& offsets) {
  offsets.clear();
  const int rw = window_width / 2, rh = window_height / 2;
  for (int dy = -rh; dy <= rh; ++dy)
    for (int dx = -rw; dx <= rw; ++dx)
      if (dx != 0 || dy != 0) offsets.emplace_back(dx, dy);
}

}  // namespace

uint64_t CensusPlanes::Code(int x, int y) const {
  const int pos = reversed ? width - 1 - x : x;
  uint64_t code = 0;
  for (int p = 0; p < planes; ++p) code |= static_cast<uint64_t>(Row(p, y)[pos]) << (8 * p);
  return code;
}

void PrepareCensusPlanes(int width, int height, int bits, int pad_left, int pad_right, bool reversed,
                         CensusPlanes& planes) {
  if (width < 1 || height < 1 || bits < 1 || bits > 64 || pad_left < 16 || pad_right < 16)
    throw std::invalid_argument("PrepareCensusPlanes: bad geometry " + std::to_string(width) + "x" +
                                std::to_string(height) + ", " + std::to_string(bits) + " bits, pads " +
                                std::to_string(pad_left) + "/" + std::to_string(pad_right));
  const int n_planes = (bits + 7) / 8;
  const int stride = pad_left + width + pad_right;
  const bool same = planes.width == width && planes.height == height && planes.planes == n_planes &&
                    planes.pad_left == pad_left && planes.pad_right == pad_right;
  planes.bits = bits;
  planes.reversed = reversed;
  if (same) return;
  planes.width = width;
  planes.height = height;
  planes.planes = n_planes;
  planes.pad_left = pad_left;
  planes.pad_right = pad_right;
  planes.stride = stride;
  planes.data.assign(static_cast<size_t>(n_planes) * height * stride, 0);
}

std::vector<uint64_t> CensusTransformReference(const cv::Mat& gray, int window_width, int window_height) {
  if (gray.type() != CV_8UC1 || gray.empty())
    throw std::invalid_argument("CensusTransformReference: image must be a non-empty CV_8UC1");
  CheckWindow(window_width, window_height);
  std::vector<cv::Point> offsets;
  WindowOffsets(window_width, window_height, offsets);
  std::vector<uint64_t> codes(gray.total(), 0);
  for (int y = 0; y < gray.rows; ++y) {
    for (int x = 0; x < gray.cols; ++x) {
      const uint8_t centre = gray.at<uint8_t>(y, x);
      uint64_t code = 0;
      for (size_t i = 0; i < offsets.size(); ++i) {
        const int nx = std::clamp(x + offsets[i].x, 0, gray.cols - 1);
        const int ny = std::clamp(y + offsets[i].y, 0, gray.rows - 1);
        if (gray.at<uint8_t>(ny, nx) < centre) code |= uint64_t{1} << i;
      }
      codes[static_cast<size_t>(y) * gray.cols + x] = code;
    }
  }
  return codes;
}

cv::Size CensusPaddedSize(cv::Size image, int window_width, int window_height) {
  return {image.width + window_width - 1 + 16, image.height + window_height - 1};
}

void PadForCensus(const cv::Mat& gray, int window_width, int window_height, int r0, int r1, cv::Mat& padded) {
  const int rw = window_width / 2, rh = window_height / 2;
  const int w = gray.cols;
  for (int r = r0; r < r1; ++r) {
    const uint8_t* src = gray.ptr<uint8_t>(std::clamp(r - rh, 0, gray.rows - 1));
    uint8_t* dst = padded.ptr<uint8_t>(r);
    const uint8_t first = src[0] ^ 0x80, last = src[w - 1] ^ 0x80;
    for (int i = 0; i < rw; ++i) dst[i] = first;
    uint8_t* mid = dst + rw;
    int x = 0;
#if RAVEN_DENSE_SIMD
    const cv::v_uint8x16 flip = cv::v_setall_u8(0x80);
    for (; x + 16 <= w; x += 16) cv::v_store(mid + x, cv::v_load(src + x) ^ flip);
#endif
    for (; x < w; ++x) mid[x] = src[x] ^ 0x80;
    for (int i = rw + w; i < padded.cols; ++i) dst[i] = last;
  }
}

void CensusTransformRows(const cv::Mat& padded, int window_width, int window_height, int y0, int y1,
                         CensusPlanes& planes) {
  const int rw = window_width / 2, rh = window_height / 2;
  const int w = planes.width;
  const int bits = planes.bits;
  // Byte offset of each bit's neighbour from the centre in padded (at most
  // 64 bits, so a fixed array keeps this allocation-free).
  const ptrdiff_t step = static_cast<ptrdiff_t>(padded.step[0]);
  ptrdiff_t offset_of[64];
  {
    int i = 0;
    for (int dy = -rh; dy <= rh; ++dy)
      for (int dx = -rw; dx <= rw; ++dx)
        if (dx != 0 || dy != 0) offset_of[i++] = dy * step + dx;
  }
  for (int y = y0; y < y1; ++y) {
    const int8_t* centre_row = padded.ptr<int8_t>(y + rh) + rw;
    for (int p = 0; p < planes.planes; ++p) {
      uint8_t* out = planes.Row(p, y);
      const int bit_end = std::min(bits, 8 * p + 8);
      int x = 0;
#if RAVEN_DENSE_SIMD
      for (; x < w; x += 16) {
        const cv::v_int8x16 centre = cv::v_load(centre_row + x);
        cv::v_int8x16 acc = cv::v_setzero_s8();
        // Highest bit first: each step doubles acc and adds the new bit, so
        // bit 8p + j lands at position j of the byte (as in the reference).
        for (int i = bit_end - 1; i >= 8 * p; --i) {
          const cv::v_int8x16 n = cv::v_load(centre_row + x + offset_of[i]);
          // (n < centre) is all ones (-1) where true: acc * 2 - (-1) = acc * 2 + 1.
          acc = cv::v_sub_wrap(cv::v_add_wrap(acc, acc), cv::v_reinterpret_as_s8(n < centre));
        }
        const cv::v_uint8x16 bytes = cv::v_reinterpret_as_u8(acc);
        // The last chunk may run past column w-1: the extra bytes land in the
        // row padding (>= 16 bytes either side), which no valid lane reads.
        if (planes.reversed)
          cv::v_store(out + (w - 16 - x), ReverseBytes(bytes));
        else
          cv::v_store(out + x, bytes);
      }
#else
      for (; x < w; ++x) {
        const int8_t centre = centre_row[x];
        unsigned acc = 0;
        for (int i = bit_end - 1; i >= 8 * p; --i)
          acc = (acc << 1) | (centre_row[x + offset_of[i]] < centre ? 1u : 0u);
        out[planes.reversed ? w - 1 - x : x] = static_cast<uint8_t>(acc);
      }
#endif
    }
  }
}

}  // namespace raven::dense
