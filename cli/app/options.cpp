#include "app/options.h"

#include <charconv>
#include <cmath>

namespace flotsam::cli {

OptionWord splitOption(std::string_view word) {
  OptionWord o{word, {}, false};
  if (const std::size_t eq = word.find('='); eq != std::string_view::npos && word.starts_with("--"))
    o = {word.substr(0, eq), word.substr(eq + 1), true};
  return o;
}

std::optional<int> parseWholeNumber(std::string_view text, int lo, int hi) {
  int n = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), n);
  if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size() || n < lo || n > hi)
    return std::nullopt;
  return n;
}

std::optional<double> parseFiniteNumber(std::string_view text) {
  double x = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), x);
  if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size() ||
      !std::isfinite(x))
    return std::nullopt;
  return x;
}

}  // namespace flotsam::cli
