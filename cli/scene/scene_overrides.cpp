#include "scene/scene_overrides.h"

#include <charconv>

namespace flotsam::cli {

namespace {

// A path segment as an array index, or nullopt when it is not a plain
// non-negative decimal number.
std::optional<std::size_t> parseIndex(std::string_view segment) {
  std::size_t index = 0;
  const auto r = std::from_chars(segment.data(), segment.data() + segment.size(), index);
  if (segment.empty() || r.ec != std::errc() || r.ptr != segment.data() + segment.size())
    return std::nullopt;
  return index;
}

std::string kindOf(const Json& node) {
  switch (node.type()) {
    case Json::value_t::string:
      return "a string";
    case Json::value_t::boolean:
      return "a boolean";
    case Json::value_t::null:
      return "null";
    case Json::value_t::array:
      return "an array";
    case Json::value_t::object:
      return "an object";
    default:
      return "a number";
  }
}

// Applies one override; an empty string on success, else the problem.
std::string applyOne(Json& root, std::string_view key, const Json& value, std::string& keyPath) {
  std::vector<std::string_view> segments;
  for (std::size_t start = 0;;) {
    const std::size_t dot = key.find('.', start);
    segments.push_back(key.substr(start, dot == std::string_view::npos ? dot : dot - start));
    if (dot == std::string_view::npos) break;
    start = dot + 1;
  }
  for (std::string_view s : segments)
    if (s.empty()) return "empty key in the path " + quoteText(key);

  if (!root.is_object()) return "the scene's top level is not an object";
  Json* node = &root;
  keyPath.clear();
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const std::string_view seg = segments[i];
    const bool last = i + 1 == segments.size();
    const std::string where = keyPath.empty() ? "the top level" : keyPath;
    if (node->is_object()) {
      keyPath = childPath(keyPath, seg);
      Json& child = (*node)[std::string(seg)];  // creates a missing key (as null)
      if (last) {
        child = value;
      } else {
        if (child.is_null()) child = Json::object();
        node = &child;
      }
    } else if (node->is_array()) {
      const auto index = parseIndex(seg);
      if (!index) return where + " is an array: expected an index, got " + quoteText(seg);
      if (*index >= node->size())
        return "index " + std::string(seg) + " is out of range: " + where + " has " +
               std::to_string(node->size()) + (node->size() == 1 ? " entry" : " entries");
      keyPath = indexPath(keyPath, *index);
      if (last)
        (*node)[*index] = value;
      else
        node = &(*node)[*index];
    } else {
      return where + " is " + kindOf(*node) + ", not an object or array";
    }
  }
  return {};
}

// The override as typed, for a message: control characters shown as '?', cut
// when very long.
std::string printable(std::string_view text) {
  constexpr std::size_t kMaxShown = 200;
  std::string out;
  for (char c : text.substr(0, kMaxShown))
    out += (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) ? '?' : c;
  if (text.size() > kMaxShown) out += "...";
  return out;
}

}  // namespace

void applyOverrides(Json& root, std::span<const std::string> overrides,
                    std::vector<std::string>& errors, Diagnostics& diag) {
  for (const std::string& text : overrides) {
    const auto fail = [&](const std::string& problem) {
      errors.push_back("error: --set " + printable(text) + ": " + problem);
    };
    const std::size_t eq = text.find('=');
    if (eq == std::string::npos) {
      fail("expected KEY=VALUE (no '=')");
      continue;
    }
    const std::string_view key = std::string_view(text).substr(0, eq);
    const std::string valueText = text.substr(eq + 1);
    if (key.empty()) {
      fail("expected KEY=VALUE (the key is empty)");
      continue;
    }
    if (const auto deep = findTooDeep(valueText)) {
      std::string where(key);
      if (!deep->path.empty()) where += (deep->path[0] == '[' ? "" : ".") + deep->path;
      fail(where + ": nested deeper than " + std::to_string(kMaxJsonDepth) + " arrays or objects");
      continue;
    }
    Json value = Json::parse(valueText, nullptr, /*allow_exceptions=*/false);
    if (value.is_discarded()) value = valueText;  // not JSON: a bare string
    std::string keyPath;
    const std::string problem = applyOne(root, key, value, keyPath);
    if (!problem.empty()) {
      fail(problem);
      continue;
    }
    diag.markOverridden(keyPath);
  }
}

}  // namespace flotsam::cli
