#include "output/number_format.h"

#include <charconv>

namespace flotsam::cli {

namespace {

template <class T>
void appendShortest(std::string& out, T value) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  out.append(buf, r.ptr);
}

}  // namespace

void appendNumber(std::string& out, double value) { appendShortest(out, value); }
void appendNumber(std::string& out, float value) { appendShortest(out, value); }
void appendInteger(std::string& out, unsigned long long value) { appendShortest(out, value); }

std::string formatNumber(double value) {
  std::string out;
  appendNumber(out, value);
  return out;
}

}  // namespace flotsam::cli
