// The census transform (Zabih & Woodfill 1994), the matching cost of the
// dense matcher: each pixel becomes a bit string that says which of its
// neighbours in a window are darker than it, and two pixels match as well as
// their strings agree (Hamming distance). Census only depends on the order
// of intensities, so it is blind to the gain and offset differences between
// two cameras that the thesis handled with colour-band normalisation (3.2);
// it is the cost Hirschmüller found the most robust for SGM (PAMI 2008,
// "Evaluation of stereo matching costs", 2009).
//
// Two implementations: CensusTransformReference (plain, one pixel at a time,
// 64-bit codes) and CensusTransformRows (16 pixels at a time with OpenCV's
// universal intrinsics, writing byte planes for the cost kernel). Tests hold
// them bit-exact.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace raven::dense {

// Bits of a census code: every pixel of the window but the centre.
// Window sides must be odd and positive and the code must fit in 64 bits.
inline int CensusBits(int window_width, int window_height) { return window_width * window_height - 1; }

// Census codes split into byte planes: plane p holds bits 8p..8p+7 of every
// pixel's code, one row of bytes per image row. Rows carry pad_left and
// pad_right bytes so that the 16-lane kernels may load past either end of a
// row without bounds checks (the lanes that fall outside are masked).
// reversed: column x is stored at position width-1-x, so that for the right
// image increasing disparity (decreasing right column) is increasing address.
struct CensusPlanes {
  int width = 0;
  int height = 0;
  int bits = 0;
  int planes = 0;     // ceil(bits / 8)
  int pad_left = 0;   // bytes before position 0 of every row
  int pad_right = 0;  // bytes after position width-1 of every row
  int stride = 0;     // pad_left + width + pad_right
  bool reversed = false;
  std::vector<uint8_t> data;  // [plane][row][stride], zero where nothing is written

  // Position 0 of row y of plane p (column 0, or column width-1 when reversed).
  const uint8_t* Row(int plane, int y) const {
    return data.data() + (static_cast<size_t>(plane) * height + y) * stride + pad_left;
  }
  uint8_t* Row(int plane, int y) {
    return data.data() + (static_cast<size_t>(plane) * height + y) * stride + pad_left;
  }
  // The code of pixel (x, y) put back together (for tests).
  uint64_t Code(int x, int y) const;
};

// Sizes planes for an image and a code length; reallocates (zero-filled)
// only when the geometry changes, so that a warm matcher does not allocate.
void PrepareCensusPlanes(int width, int height, int bits, int pad_left, int pad_right, bool reversed,
                         CensusPlanes& planes);

// Reference census transform of a CV_8UC1 image: code(x, y) has bit i set
// when the i-th window pixel in raster order (the centre skipped) is darker
// than the centre, i.e. I(neighbour) < I(centre). Outside the image the
// nearest border pixel is used (replicated border). Codes in raster order.
// Throws std::invalid_argument on a bad image or window.
std::vector<uint64_t> CensusTransformReference(const cv::Mat& gray, int window_width, int window_height);

// The fast census, in two steps so that both can run on image strips:
// PadForCensus writes padded rows [r0, r1) of the source: the gray image with
// the replicated border of the window around it and 16 columns of slack on
// the right, every byte XOR 0x80 so that unsigned order becomes signed order
// (SSE2 only compares signed bytes). padded must already be sized
// CensusPaddedSize(); CensusTransformRows then writes rows [y0, y1) of planes
// (sized with PrepareCensusPlanes for the same bits) from it.
cv::Size CensusPaddedSize(cv::Size image, int window_width, int window_height);
void PadForCensus(const cv::Mat& gray, int window_width, int window_height, int r0, int r1, cv::Mat& padded);
void CensusTransformRows(const cv::Mat& padded, int window_width, int window_height, int y0, int y1,
                         CensusPlanes& planes);

}  // namespace raven::dense
