#pragma once
// Private to flotsam::scene: typed reads from a JSON tree that collect every
// problem as a message naming the key path, the rule, the unit and the value.
//
// The tree is nlohmann::ordered_json so that unknown keys are reported in the
// order the user wrote them, not alphabetically.

#include <nlohmann/json.hpp>

#include <Eigen/Core>

#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace flotsam::cli {

using Json = nlohmann::ordered_json;

/// Most characters of a user's text (a key path, a file name) echoed in one
/// message; past it the text is cut with "...", so that a 10 MB key makes
/// a line of a few hundred characters.
inline constexpr std::size_t kMaxEchoed = 200;
/// `text` cut to kMaxEchoed characters followed by "..." when longer.
[[nodiscard]] std::string echoedText(std::string_view text);
/// Why `path`, which does not resolve to a file, cannot be read: "no such
/// file", a symbolic link loop, or a symbolic link to a missing file.
[[nodiscard]] std::string missingFileProblem(const std::filesystem::path& path);

/// Collects `error: <file>: <path>: <problem>` lines (or, with `kind`
/// "warning", `warning: ...` lines).
class Diagnostics {
 public:
  /// `file` is echoed cut to kMaxEchoed characters (echoedText).
  explicit Diagnostics(std::string file, std::string kind = "error")
      : m_file(echoedText(file)), m_kind(std::move(kind)) {}

  /// Adds a problem at `path` (`a.b[1].c`; empty for the whole file). Past
  /// kMaxLines problems only counts them: take() then ends with one line
  /// saying how many more there were.
  void error(std::string_view path, std::string_view problem);
  /// Lines kept; a hostile file can hold millions of problems.
  static constexpr std::size_t kMaxLines = 1000;
  /// Whether further problems are only counted.
  [[nodiscard]] bool full() const { return m_lines.size() >= kMaxLines; }
  /// Paths that came from --set; problems under them say so.
  void markOverridden(std::string path) { m_overridden.push_back(std::move(path)); }
  [[nodiscard]] const std::vector<std::string>& overridden() const { return m_overridden; }

  [[nodiscard]] bool empty() const { return m_lines.empty(); }
  [[nodiscard]] std::size_t count() const { return m_lines.size() + m_suppressed; }
  [[nodiscard]] std::vector<std::string> take();
  [[nodiscard]] const std::string& file() const { return m_file; }

 private:
  std::string m_file;
  std::string m_kind;
  std::vector<std::string> m_lines;
  std::size_t m_suppressed = 0;
  std::vector<std::string> m_overridden;
};

/// `parent.key`, or `key` at the top.
[[nodiscard]] std::string childPath(std::string_view parent, std::string_view key);
/// `parent[index]`.
[[nodiscard]] std::string indexPath(std::string_view parent, std::size_t index);

/// A user string for a message: quoted, control characters escaped, long ones cut.
[[nodiscard]] std::string quoteText(std::string_view text);
/// What a JSON value is, for "expected X, got Y": `string "abc"`, `-3`, `null`, `an object`.
[[nodiscard]] std::string describe(const Json& value);
/// A number for a message, shortest round-trip form.
[[nodiscard]] std::string numberText(double value);

/// Reports every key of `object` (an object) that is not in `known`, with a
/// suggestion when a known key is close or the key belongs to another
/// section. Keys starting with '_' are comments and always allowed.
void checkKnownKeys(const Json& object, std::string_view path,
                    std::span<const std::string_view> known, Diagnostics& diag);

/// The closest of `candidates` to `word` when close enough to be a likely
/// typo (edit distance ≤ max(1, |word|/3), ignoring case); empty otherwise.
[[nodiscard]] std::string closestMatch(std::string_view word,
                                       std::span<const std::string_view> candidates);

/// Typed reads of `object[key]` (`object` must be an object). Each returns
/// nullopt and reports a problem when the value is there but of the wrong
/// type or not finite; a missing key returns nullopt silently, unless
/// `required`, in which case "missing (required)" is reported.
class ObjectReader {
 public:
  ObjectReader(const Json& object, std::string path, Diagnostics& diag)
      : m_object(object), m_path(std::move(path)), m_diag(diag) {}

  /// The value at `key`, or nullptr.
  [[nodiscard]] const Json* find(std::string_view key) const;
  /// Whether `key` is present (null counts as present).
  [[nodiscard]] bool has(std::string_view key) const { return find(key) != nullptr; }
  /// Path of a child key, for messages.
  [[nodiscard]] std::string pathOf(std::string_view key) const { return childPath(m_path, key); }
  [[nodiscard]] const std::string& path() const { return m_path; }
  [[nodiscard]] Diagnostics& diag() const { return m_diag; }

  /// A finite number.
  [[nodiscard]] std::optional<double> number(std::string_view key, bool required = false) const;
  /// A finite number > 0 (`unit` is printed after the bound, may be empty).
  [[nodiscard]] std::optional<double> positive(std::string_view key, std::string_view unit,
                                               bool required = false) const;
  /// A finite number ≥ 0.
  [[nodiscard]] std::optional<double> nonNegative(std::string_view key,
                                                  std::string_view unit) const;
  /// A whole number in [lo, hi].
  [[nodiscard]] std::optional<int> integer(std::string_view key, int lo, int hi) const;
  /// A boolean.
  [[nodiscard]] std::optional<bool> boolean(std::string_view key) const;
  /// A string.
  [[nodiscard]] std::optional<std::string> string(std::string_view key,
                                                  bool required = false) const;
  /// An array of exactly three finite numbers.
  [[nodiscard]] std::optional<Eigen::Vector3d> vec3(std::string_view key,
                                                    bool required = false) const;
  /// An object (returned for a nested reader), reporting a type mismatch.
  [[nodiscard]] const Json* object(std::string_view key, bool required = false) const;
  /// An array, reporting a type mismatch.
  [[nodiscard]] const Json* array(std::string_view key, bool required = false) const;

 private:
  /// The value at `key` when it is of `kind` (described as `what` in the
  /// error otherwise); nullptr when absent (an error if `required`).
  [[nodiscard]] const Json* ofKind(std::string_view key, bool required, Json::value_t kind,
                                   const char* what) const;

 public:
  /// Reports "missing (required)" for `key`.
  void missing(std::string_view key) const;

 private:
  const Json& m_object;
  std::string m_path;
  Diagnostics& m_diag;
};

/// Reads the required `name` of item `index` of the list at `listPath` that
/// `r` reads: not empty, a CSV field (no commas, quotes or control
/// characters: `field` says which, e.g. "it is a bodies.csv field"), and
/// unique in the list (`seen`: the names so far and where). The name as
/// given, also when refused (the problem is reported); nullopt when it is
/// missing or not a string.
[[nodiscard]] std::optional<std::string> readListName(const ObjectReader& r,
                                                      std::string_view listPath, std::size_t index,
                                                      std::string_view field,
                                                      std::map<std::string, std::size_t>& seen,
                                                      Diagnostics& diag);

/// Deepest nesting of arrays and objects a scene (or a --set value) may
/// have. A scene needs 5 levels (bodies[0].shape.half_extents); the bound
/// keeps every recursive walk of the tree (copies, comparisons) far from
/// the stack's limit.
inline constexpr std::size_t kMaxJsonDepth = 64;

/// Where a JSON text first nests deeper than kMaxJsonDepth.
struct TooDeep {
  /// Key path of the value holding the deep nesting, up to its last object
  /// key (`simulation.x`; empty: the top level).
  std::string path;
  std::size_t line = 1, column = 1;  ///< of the bracket that goes too deep, 1-based
};

/// Scans `text` for nesting deeper than kMaxJsonDepth, in one pass and
/// constant memory (brackets inside strings do not count), before any
/// parser builds a tree of it. Does not otherwise check the syntax.
[[nodiscard]] std::optional<TooDeep> findTooDeep(std::string_view text);

/// A finite number from `value`, reporting a problem at `path` otherwise.
[[nodiscard]] std::optional<double> readNumber(const Json& value, std::string_view path,
                                               Diagnostics& diag);
/// Three finite numbers from `value`, reporting problems at `path` otherwise.
[[nodiscard]] std::optional<Eigen::Vector3d> readVec3(const Json& value, std::string_view path,
                                                      Diagnostics& diag);

}  // namespace flotsam::cli
