#pragma once
// Private to flotsam::scene: numbers for CSV and XML files, in the shortest
// form that reads back as the same value (std::to_chars), so the files are
// exact, locale-independent and identical from run to run.

#include <string>

namespace flotsam::cli {

/// Appends the shortest round-trip text of `value` ("0.1", "1e-07", "nan").
void appendNumber(std::string& out, double value);
/// Same for a float: shortest as a float, so 0.1f prints "0.1".
void appendNumber(std::string& out, float value);
/// Appends an unsigned integer.
void appendInteger(std::string& out, unsigned long long value);
/// The shortest round-trip text of `value`.
[[nodiscard]] std::string formatNumber(double value);

}  // namespace flotsam::cli
