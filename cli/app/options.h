#pragma once
// Private to the flotsam program: the pieces both of its command lines
// (`run`/`check` in command_line.cpp, `sweep` in sweep/sweep.cpp) parse
// options with: `--name=value` splitting and numbers.

#include <optional>
#include <string_view>

namespace flotsam::cli {

/// --threads and --jobs at most: more is a typo, not a machine.
inline constexpr int kMaxThreads = 4096;

/// A word of the command line as an option: `--name=value` is split at its
/// first '=' (`hasValue`); any other word is all name.
struct OptionWord {
  std::string_view name;
  std::string_view value;  ///< after the '=', when hasValue
  bool hasValue = false;
};

/// Splits `word` as OptionWord says.
[[nodiscard]] OptionWord splitOption(std::string_view word);

/// A whole number from `lo` to `hi`, the whole of `text`; nullopt otherwise.
[[nodiscard]] std::optional<int> parseWholeNumber(std::string_view text, int lo, int hi);

/// A finite number, the whole of `text`; nullopt otherwise. "nan" and "inf"
/// parse as numbers, and NaN passes every range check (each comparison is
/// false): no option takes them.
[[nodiscard]] std::optional<double> parseFiniteNumber(std::string_view text);

}  // namespace flotsam::cli
