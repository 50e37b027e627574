#include "scene/json_reader.h"

#include "scene/scene_keys.h"

#include <flotsam/real.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>

namespace flotsam::cli {

std::vector<std::string> Diagnostics::take() {
  if (m_suppressed > 0)
    m_lines.push_back(m_kind + ": " + m_file + ": ... and " + std::to_string(m_suppressed) +
                      " more " + (m_kind == "error" ? "problems" : "warnings") + " not shown");
  m_suppressed = 0;
  return std::move(m_lines);
}

std::string echoedText(std::string_view text) {
  if (text.size() <= kMaxEchoed) return std::string(text);
  std::size_t cut = kMaxEchoed;
  // Not inside a UTF-8 sequence: back up over continuation bytes.
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xc0) == 0x80) --cut;
  return std::string(text.substr(0, cut)) + "...";
}

std::string missingFileProblem(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  (void)fs::status(path, ec);
  if (ec == std::errc::too_many_symbolic_link_levels)
    return "it is a symbolic link loop (too many levels of symbolic links)";
  const auto own = fs::symlink_status(path, ec);
  if (!ec && fs::is_symlink(own)) return "it is a symbolic link to a missing file";
  return "no such file";
}

void Diagnostics::error(std::string_view path, std::string_view problem) {
  if (full()) {
    ++m_suppressed;
    return;
  }
  std::string line = m_kind + ": " + m_file + ": ";
  if (!path.empty()) {
    line += echoedText(path);
    line += ": ";
  }
  line += problem;
  for (const std::string& o : m_overridden) {
    const bool under = path.size() >= o.size() && path.substr(0, o.size()) == o &&
                       (path.size() == o.size() || path[o.size()] == '.' || path[o.size()] == '[');
    if (under) {
      line += " (from --set)";
      break;
    }
  }
  m_lines.push_back(std::move(line));
}

std::string childPath(std::string_view parent, std::string_view key) {
  std::string p(parent);
  if (!p.empty()) p += '.';
  // A key may hold any character (JSON's \n, or raw bytes before a parse):
  // control characters are written as \xHH, so that every diagnostic
  // stays one line.
  for (const char c : key) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      constexpr char kHex[] = "0123456789abcdef";
      p += "\\x";
      p += kHex[u >> 4];
      p += kHex[u & 15];
    } else {
      p += c;
    }
  }
  return p;
}

std::string indexPath(std::string_view parent, std::size_t index) {
  return std::string(parent) + "[" + std::to_string(index) + "]";
}

std::string quoteText(std::string_view text) {
  constexpr std::size_t kMaxShown = 60;
  std::string out = "\"";
  std::size_t shown = 0;
  for (char ch : text) {
    if (shown == kMaxShown) {
      out += "...";
      break;
    }
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += ch;
    }
    ++shown;
  }
  out += '"';
  return out;
}

std::string numberText(double value) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, r.ptr);
}

namespace {
// A limit of Real for a message: "3.4e+38", not all 17 digits.
std::string shortReal(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2g", v);
  return buf;
}
}  // namespace

std::string describe(const Json& value) {
  switch (value.type()) {
    case Json::value_t::string:
      return "string " + quoteText(value.get_ref<const std::string&>());
    case Json::value_t::boolean:
      return value.get<bool>() ? "true" : "false";
    case Json::value_t::null:
      return "null";
    case Json::value_t::object:
      return "an object";
    case Json::value_t::array:
      return "an array of " + std::to_string(value.size());
    case Json::value_t::number_integer:
      return std::to_string(value.get<std::int64_t>());
    case Json::value_t::number_unsigned:
      return std::to_string(value.get<std::uint64_t>());
    case Json::value_t::number_float:
      return numberText(value.get<double>());
    default:
      return "an unsupported value";
  }
}

namespace {

char lower(char c) { return (c >= 'A' && c <= 'Z') ? char(c - 'A' + 'a') : c; }

// Optimal string alignment distance (Levenshtein with adjacent swaps), case
// ignored: "partcile_radius" is one swap from "particle_radius".
std::size_t editDistance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::size_t> prev2(m + 1), prev(m + 1), cur(m + 1);
  for (std::size_t j = 0; j <= m; ++j) prev[j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) &&
          lower(a[i - 2]) == lower(b[j - 1]))
        cur[j] = std::min(cur[j], prev2[j - 2] + 1);
    }
    std::swap(prev2, prev);
    std::swap(prev, cur);
  }
  return prev[m];
}

}  // namespace

std::string closestMatch(std::string_view word, std::span<const std::string_view> candidates) {
  constexpr std::size_t kMaxWordForSearch = 200;  // longer keys are not typos of ours
  if (word.size() > kMaxWordForSearch) return {};
  const std::size_t limit = std::max<std::size_t>(1, word.size() / 3);
  std::string best;
  std::size_t bestDistance = limit + 1;
  for (std::string_view c : candidates) {
    const std::size_t d = editDistance(word, c);
    if (d < bestDistance) {
      bestDistance = d;
      best = c;
    }
  }
  return best;
}

void checkKnownKeys(const Json& object, std::string_view path,
                    std::span<const std::string_view> known, Diagnostics& diag) {
  for (const auto& [key, value] : object.items()) {
    if (!key.empty() && key[0] == '_') continue;  // comments
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    std::string problem = "unknown key";
    if (diag.full()) {  // only counted: no suggestion to look for
      diag.error(childPath(path, key), problem);
      continue;
    }
    const std::string near = closestMatch(key, known);
    const std::string_view home = keys::sectionOf(key);
    const std::string_view here = path.empty() ? std::string_view("the top level") : path;
    if (!near.empty()) {
      problem += " (did you mean " + quoteText(near) + "?)";
    } else if (!home.empty() && home != here) {
      problem += " (it belongs in " + std::string(home) + ")";
    }
    diag.error(childPath(path, key), problem);
  }
}

std::optional<TooDeep> findTooDeep(std::string_view text) {
  // One frame per open bracket, kept only up to the limit (the scan stops
  // there): whether it is an object, its current key, an array's index.
  struct Frame {
    bool isObject = false;
    std::size_t index = 0;
    std::string key;
  };
  constexpr std::size_t kMaxKeyShown = 200;
  std::vector<Frame> frames;
  bool inString = false, escaped = false, expectKey = false, readingKey = false;
  std::string key;
  std::size_t line = 1, lineStart = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (inString) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        inString = false;
        if (readingKey && !frames.empty()) frames.back().key = key;
        readingKey = false;
        continue;
      }
      if (readingKey && key.size() < kMaxKeyShown) key += c;
      if (c == '\n') {
        ++line;
        lineStart = i + 1;
      }
      continue;
    }
    switch (c) {
      case '"':
        inString = true;
        readingKey = expectKey;
        expectKey = false;
        key.clear();
        break;
      case '{':
      case '[':
        if (frames.size() == kMaxJsonDepth) {
          TooDeep deep;
          std::size_t lastObject = 0;
          for (std::size_t f = 0; f < frames.size(); ++f)
            if (frames[f].isObject) lastObject = f + 1;
          for (std::size_t f = 0; f < lastObject; ++f)
            deep.path = frames[f].isObject ? childPath(deep.path, frames[f].key)
                                           : indexPath(deep.path, frames[f].index);
          constexpr std::size_t kMaxPathShown = 200;
          if (deep.path.size() > kMaxPathShown)
            deep.path = deep.path.substr(0, kMaxPathShown) + "...";
          deep.line = line;
          deep.column = i - lineStart + 1;
          return deep;
        }
        frames.push_back(Frame{c == '{', 0, {}});
        expectKey = c == '{';
        break;
      case '}':
      case ']':
        if (!frames.empty()) frames.pop_back();
        expectKey = false;
        break;
      case ',':
        if (!frames.empty()) {
          if (frames.back().isObject)
            expectKey = true;
          else
            ++frames.back().index;
        }
        break;
      case '\n':
        ++line;
        lineStart = i + 1;
        break;
      default:
        break;
    }
  }
  return std::nullopt;
}

const Json* ObjectReader::find(std::string_view key) const {
  const auto it = m_object.find(key);
  return it == m_object.end() ? nullptr : &*it;
}

void ObjectReader::missing(std::string_view key) const {
  m_diag.error(pathOf(key), "missing (required)");
}

std::optional<double> readNumber(const Json& value, std::string_view path, Diagnostics& diag) {
  if (!value.is_number()) {
    diag.error(path, "expected a number, got " + describe(value));
    return std::nullopt;
  }
  const double v = value.get<double>();
  if (!std::isfinite(v)) {
    diag.error(path, "must be a finite number, got " + numberText(v));
    return std::nullopt;
  }
  // The core holds every value as flotsam::Real: what overflows there is
  // infinite by the time it is used.
  if (!std::isfinite(static_cast<Real>(v))) {
    diag.error(path, std::string("must fit the core's ") + kPrecisionName +
                         " precision (magnitude at most " +
                         shortReal(double(std::numeric_limits<Real>::max())) + "), got " +
                         numberText(v));
    return std::nullopt;
  }
  return v;
}

std::optional<Eigen::Vector3d> readVec3(const Json& value, std::string_view path,
                                        Diagnostics& diag) {
  if (!value.is_array() || value.size() != 3) {
    diag.error(path, "expected an array of 3 numbers, got " + describe(value));
    return std::nullopt;
  }
  Eigen::Vector3d out;
  bool ok = true;
  for (std::size_t i = 0; i < 3; ++i) {
    const auto v = readNumber(value[i], indexPath(path, i), diag);
    if (v) out[Eigen::Index(i)] = *v;
    ok = ok && v.has_value();
  }
  if (!ok) return std::nullopt;
  return out;
}

std::optional<double> ObjectReader::number(std::string_view key, bool required) const {
  const Json* v = find(key);
  if (!v) {
    if (required) missing(key);
    return std::nullopt;
  }
  return readNumber(*v, pathOf(key), m_diag);
}

std::optional<double> ObjectReader::positive(std::string_view key, std::string_view unit,
                                             bool required) const {
  const auto v = number(key, required);
  if (v && !(*v > 0)) {
    std::string problem = "must be > 0";
    if (!unit.empty()) {
      problem += ' ';
      problem += unit;
    }
    m_diag.error(pathOf(key), problem + ", got " + numberText(*v));
    return std::nullopt;
  }
  if (v && static_cast<Real>(*v) < std::numeric_limits<Real>::min()) {
    m_diag.error(pathOf(key), std::string("is too small for the core's ") + kPrecisionName +
                                  " precision (at least " +
                                  shortReal(double(std::numeric_limits<Real>::min())) + "), got " +
                                  numberText(*v));
    return std::nullopt;
  }
  return v;
}

std::optional<double> ObjectReader::nonNegative(std::string_view key, std::string_view unit) const {
  const auto v = number(key);
  if (v && !(*v >= 0)) {
    std::string problem = "must be >= 0";
    if (!unit.empty()) {
      problem += ' ';
      problem += unit;
    }
    m_diag.error(pathOf(key), problem + ", got " + numberText(*v));
    return std::nullopt;
  }
  return v;
}

std::optional<int> ObjectReader::integer(std::string_view key, int lo, int hi) const {
  const auto v = number(key);
  if (!v) return std::nullopt;
  if (*v != std::floor(*v)) {
    m_diag.error(pathOf(key), "must be a whole number, got " + numberText(*v));
    return std::nullopt;
  }
  if (*v < lo || *v > hi) {
    std::string rule =
        *v < lo ? "must be >= " + std::to_string(lo) : "must be <= " + std::to_string(hi);
    m_diag.error(pathOf(key), rule + ", got " + numberText(*v));
    return std::nullopt;
  }
  return static_cast<int>(*v);
}

std::optional<bool> ObjectReader::boolean(std::string_view key) const {
  const Json* v = find(key);
  if (!v) return std::nullopt;
  if (!v->is_boolean()) {
    m_diag.error(pathOf(key), "expected true or false, got " + describe(*v));
    return std::nullopt;
  }
  return v->get<bool>();
}

std::optional<std::string> ObjectReader::string(std::string_view key, bool required) const {
  const Json* v = find(key);
  if (!v) {
    if (required) missing(key);
    return std::nullopt;
  }
  if (!v->is_string()) {
    m_diag.error(pathOf(key), "expected a string, got " + describe(*v));
    return std::nullopt;
  }
  return v->get<std::string>();
}

std::optional<std::string> readListName(const ObjectReader& r, std::string_view listPath,
                                        std::size_t index, std::string_view field,
                                        std::map<std::string, std::size_t>& seen,
                                        Diagnostics& diag) {
  const auto name = r.string("name", /*required=*/true);
  if (!name) return std::nullopt;
  // A name goes into a CSV file unquoted, so it may not hold the CSV's own
  // separators; and one with control characters would garble the terminal.
  const bool csvSafe = std::none_of(name->begin(), name->end(), [](char c) {
    return c == ',' || c == '"' || static_cast<unsigned char>(c) < 0x20 || c == 0x7f;
  });
  if (name->empty()) {
    diag.error(r.pathOf("name"), "must not be empty");
  } else if (!csvSafe) {
    diag.error(r.pathOf("name"), "must not hold commas, quotes or control characters (" +
                                     std::string(field) + "), got " + quoteText(*name));
  } else if (const auto [it, fresh] = seen.emplace(*name, index); !fresh) {
    diag.error(r.pathOf("name"), "duplicate name " + quoteText(*name) + " (also " +
                                     indexPath(listPath, it->second) + ".name)");
  }
  return name;
}

std::optional<Eigen::Vector3d> ObjectReader::vec3(std::string_view key, bool required) const {
  const Json* v = find(key);
  if (!v) {
    if (required) missing(key);
    return std::nullopt;
  }
  return readVec3(*v, pathOf(key), m_diag);
}

const Json* ObjectReader::object(std::string_view key, bool required) const {
  return ofKind(key, required, Json::value_t::object, "an object");
}

const Json* ObjectReader::array(std::string_view key, bool required) const {
  return ofKind(key, required, Json::value_t::array, "an array");
}

const Json* ObjectReader::ofKind(std::string_view key, bool required, Json::value_t kind,
                                 const char* what) const {
  const Json* v = find(key);
  if (!v) {
    if (required) missing(key);
    return nullptr;
  }
  if (v->type() != kind) {
    m_diag.error(pathOf(key), std::string("expected ") + what + ", got " + describe(*v));
    return nullptr;
  }
  return v;
}

}  // namespace flotsam::cli
