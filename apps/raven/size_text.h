// "WxH" sizes on the command line (--board 9x6, --census-window 9x7): one
// parser for every flag that takes one.
#pragma once

#include <cctype>
#include <optional>
#include <string>
#include <utility>

namespace raven::cli {

// "WxH" (or "WXH"): two runs of at most max_digits decimal digits around one
// x, nothing else. Empty when the text is not of that form.
inline std::optional<std::pair<int, int>> ParseWxH(const std::string& text, size_t max_digits = 5) {
  const size_t x = text.find_first_of("xX");
  if (x == std::string::npos) return std::nullopt;
  auto number = [&](size_t begin, size_t end) -> std::optional<int> {
    if (end <= begin || end - begin > max_digits) return std::nullopt;
    int v = 0;
    for (size_t i = begin; i < end; ++i) {
      if (!std::isdigit(static_cast<unsigned char>(text[i]))) return std::nullopt;
      v = 10 * v + (text[i] - '0');
    }
    return v;
  };
  const std::optional<int> w = number(0, x), h = number(x + 1, text.size());
  if (!w || !h) return std::nullopt;
  return std::pair<int, int>{*w, *h};
}

}  // namespace raven::cli
