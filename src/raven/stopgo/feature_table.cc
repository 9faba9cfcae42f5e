#include "raven/stopgo/feature_table.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace raven::stopgo {

void FeatureTable::Build(const FeatureSet& features) {
  const cv::Mat& classes = features.classes;
  if (classes.type() != CV_8UC1)
    throw std::invalid_argument("FeatureTable: the class map must be CV_8UC1");
  if (classes.rows > 32767 || classes.cols > 32767)
    throw std::invalid_argument("FeatureTable: image " + std::to_string(classes.cols) + "x" +
                                std::to_string(classes.rows) + " exceeds 32767 pixels on a side");
  rows_ = classes.rows;
  cols_ = classes.cols;
  skipped_ = 0;
  const size_t cells = static_cast<size_t>(rows_) * kClassSlots;
  // resize() to the same size keeps the buffers: no allocation once warm.
  offsets_.assign(cells + 1, 0);
  cursor_.resize(cells);

  // Pass 1: count per (row, slot), checking the order on the way (the
  // scatter's column order relies on it).
  int previous_row = -1, previous_col = -1;
  for (const cv::Point& p : features.points) {
    if (p.y < 0 || p.y >= rows_ || p.x < 0 || p.x >= cols_)
      throw std::invalid_argument("FeatureTable: point (" + std::to_string(p.x) + ", " +
                                  std::to_string(p.y) + ") outside the " + std::to_string(cols_) +
                                  "x" + std::to_string(rows_) + " class map");
    if (p.y < previous_row || (p.y == previous_row && p.x <= previous_col))
      throw std::invalid_argument("FeatureTable: points are not in row-major order at (" +
                                  std::to_string(p.x) + ", " + std::to_string(p.y) + ")");
    previous_row = p.y;
    previous_col = p.x;
    const int slot = ValidClassSlot(classes.ptr<uint8_t>(p.y)[p.x]);
    if (slot == kNoSlot) {
      ++skipped_;
      continue;
    }
    ++offsets_[static_cast<size_t>(p.y) * kClassSlots + slot + 1];
  }
  // Prefix sum: offsets_[i] = first record of cell i.
  for (size_t i = 1; i <= cells; ++i) offsets_[i] += offsets_[i - 1];
  std::copy(offsets_.begin(), offsets_.end() - 1, cursor_.begin());
  pixels_.resize(static_cast<size_t>(offsets_[cells]));

  // Pass 2: scatter. Points arrive row-major, so each list fills in column order.
  for (const cv::Point& p : features.points) {
    const ContrastClass c = classes.ptr<uint8_t>(p.y)[p.x];
    const int slot = ValidClassSlot(c);
    if (slot == kNoSlot) continue;
    FeaturePixel& px = pixels_[static_cast<size_t>(cursor_[static_cast<size_t>(p.y) * kClassSlots + slot]++)];
    px.column = static_cast<int16_t>(p.x);
    px.row = static_cast<int16_t>(p.y);
    px.contrast_class = c;
  }
}

}  // namespace raven::stopgo
