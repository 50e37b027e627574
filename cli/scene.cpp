// Reading a scene: the file, the JSON syntax (with line:column and duplicate
// keys), the --set overrides, then the validated conversion (scene_reader.cpp).

#include <flotsam/cli/scene.h>

#include "json_reader.h"
#include "scene_overrides.h"
#include "scene_limits.h"
#include "scene_reader.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <unordered_set>

namespace flotsam::cli {

namespace {

// A scene file is a few kilobytes; anything this large is not one, and
// reading it whole would only exhaust memory.
constexpr std::uintmax_t kMaxSceneFileBytes = 64u << 20;

// Most keys (comments aside) one object of a scene may hold: the largest
// has 13. nlohmann's ordered_json finds a key by a linear search, so an
// object of n keys costs n² to build; past this bound keys are dropped
// (and reported), which keeps any input near-linear.
constexpr std::size_t kMaxKeysPerObject = 1000;

// Watches nlohmann's parser as it builds the tree: reports keys written
// twice in one object (nlohmann keeps the last one silently, so a
// copy-pasted key would otherwise change a value without a word), and
// keeps out of the tree what only costs: comment keys ('_'), the second
// copy of a key, and keys past kMaxKeysPerObject. A frame holds only its
// own key or index; the path is spelled out only for a problem, so deep
// nesting costs no more than its depth.
class ParseWatcher {
 public:
  explicit ParseWatcher(Diagnostics& diag) : m_diag(diag) {}

  bool operator()(int /*depth*/, nlohmann::json::parse_event_t event, Json& parsed) {
    using E = nlohmann::json::parse_event_t;
    switch (event) {
      case E::object_start:
      case E::array_start:
        countElement();
        m_frames.push_back(Frame{event == E::object_start, 0, false, {}, {}});
        break;
      case E::object_end:
      case E::array_end:
        if (!m_frames.empty()) m_frames.pop_back();
        break;
      case E::key:
        if (!m_frames.empty() && parsed.is_string()) {
          Frame& f = m_frames.back();
          f.key = parsed.get<std::string>();
          if (!f.key.empty() && f.key[0] == '_') return false;  // a comment: not kept
          if (f.keys.size() == kMaxKeysPerObject) {
            if (!f.overfull)
              m_diag.error(parentPath(), "more than " + std::to_string(kMaxKeysPerObject) +
                                             " keys in one object (comments aside); the rest are ignored");
            f.overfull = true;
            return false;
          }
          if (!f.keys.insert(f.key).second) {
            m_diag.error(currentPath(), "duplicate key (each key may appear once)");
            return false;
          }
        }
        break;
      case E::value:
        countElement();
        break;
    }
    return true;
  }

 private:
  struct Frame {
    bool isObject = false;
    std::size_t nextIndex = 0;  ///< arrays: index of the next element
    bool overfull = false;      ///< objects: past kMaxKeysPerObject
    std::string key;            ///< objects: the key being read
    std::unordered_set<std::string> keys;
  };

  // A value (or nested object or array) starts: in an array, the next element.
  void countElement() {
    if (!m_frames.empty() && !m_frames.back().isObject) ++m_frames.back().nextIndex;
  }

  std::string pathOf(std::size_t frames) const {
    std::string path;
    for (std::size_t i = 0; i < frames; ++i) {
      const Frame& f = m_frames[i];
      path = f.isObject ? childPath(path, f.key) : indexPath(path, f.nextIndex - 1);
    }
    return path;
  }
  std::string currentPath() const { return pathOf(m_frames.size()); }
  std::string parentPath() const { return pathOf(m_frames.size() - 1); }

  Diagnostics& m_diag;
  std::vector<Frame> m_frames;
};

// nlohmann's message without its "[json.exception...] parse error at line
// L, column C: " prefix (we print our own position), and with bytes that are
// not printable ASCII (it quotes what it last read) shown as '?'.
std::string parseProblem(const std::string& what) {
  std::string text = what;
  const std::size_t column = text.find("column ");
  if (column != std::string::npos) {
    const std::size_t colon = text.find(": ", column);
    if (colon != std::string::npos) text = text.substr(colon + 2);
  } else if (const std::size_t bracket = text.find("] "); bracket != std::string::npos) {
    text = text.substr(bracket + 2);
  }
  for (char& c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u >= 0x7f) c = '?';
  }
  return text;
}

// Line and column (1-based) of byte `byte` (1-based, as parse_error::byte).
std::pair<std::size_t, std::size_t> lineColumn(std::string_view text, std::size_t byte) {
  const std::size_t end = std::min(byte > 0 ? byte - 1 : 0, text.size());
  std::size_t line = 1, lineStart = 0;
  for (std::size_t i = 0; i < end; ++i)
    if (text[i] == '\n') {
      ++line;
      lineStart = i + 1;
    }
  return {line, end - lineStart + 1};
}

}  // namespace

const char* shapeTypeName(ShapeType type) {
  switch (type) {
    case ShapeType::Box: return "box";
    case ShapeType::Sphere: return "sphere";
    case ShapeType::Capsule: return "capsule";
    case ShapeType::Cylinder: return "cylinder";
    case ShapeType::Convex: return "convex";
    case ShapeType::Mesh: return "mesh";
  }
  return "box";
}

std::size_t blockLatticeCount(const FluidBlock& block, double particleRadius) {
  if (!(particleRadius > 0)) return 0;
  const double spacing = 2 * particleRadius;
  if (!std::isfinite(spacing)) return 0;
  const double tolerance = 1e-6 * spacing;
  double total = 1;
  for (int axis = 0; axis < 3; ++axis) {
    // Points at min + r + k·2r for k ≥ 0 while ≤ max − r (+ tolerance).
    const double room = (block.max[axis] - particleRadius) - (block.min[axis] + particleRadius);
    if (!(room >= -tolerance)) return 0;
    total *= std::floor((room + tolerance) / spacing) + 1;
  }
  if (!(total < double(std::numeric_limits<std::size_t>::max()))) return std::numeric_limits<std::size_t>::max();
  return static_cast<std::size_t>(total);
}

SceneResult parseSceneText(std::string_view text, std::string_view displayName,
                           std::span<const std::string> overrides,
                           const SceneReadOptions& options) {
  SceneResult result;
  Diagnostics diag{std::string(displayName)};
  Json root;
  if (const auto deep = findTooDeep(text)) {
    diag.error(deep->path, "nested deeper than " + std::to_string(kMaxJsonDepth) +
                               " arrays or objects (at line " + std::to_string(deep->line) +
                               ", column " + std::to_string(deep->column) + ")");
    result.errors = diag.take();
    return result;
  }
  try {
    ParseWatcher watcher(diag);
    root = Json::parse(text.begin(), text.end(), std::ref(watcher));
  } catch (const nlohmann::json::parse_error& e) {
    const auto [line, column] = lineColumn(text, e.byte);
    diag.error("line " + std::to_string(line) + ", column " + std::to_string(column),
               "malformed JSON: " + parseProblem(e.what()));
    result.errors = diag.take();
    return result;
  } catch (const nlohmann::json::exception& e) {
    // A number too large for a double (1e999) comes as out_of_range.406,
    // "number overflow parsing '1e999'", without a position: find the number.
    const std::string problem = parseProblem(e.what());
    std::string where;
    if (const std::size_t q = problem.find('\''), q2 = problem.rfind('\'');
        q != std::string::npos && q2 > q + 1) {
      const std::size_t at = text.find(problem.substr(q + 1, q2 - q - 1));
      if (at != std::string_view::npos) {
        const auto [line, column] = lineColumn(text, at + 1);
        where = "line " + std::to_string(line) + ", column " + std::to_string(column);
      }
    }
    diag.error(where, "malformed JSON: " + problem);
    result.errors = diag.take();
    return result;
  }

  std::vector<std::string> overrideErrors;
  applyOverrides(root, overrides, overrideErrors, diag);

  Scene scene;
  const std::filesystem::path shown(displayName);
  scene.name = shown.stem().string();
  if (scene.name.empty() || scene.name == "." || scene.name == "..") scene.name = "scene";
  scene.sourceName = std::string(displayName);
  scene.baseDir = shown.parent_path();
  scene.overrides.assign(overrides.begin(), overrides.end());
  readScene(root, options, diag, scene);

  result.errors = std::move(overrideErrors);
  for (std::string& line : diag.take()) result.errors.push_back(std::move(line));
  if (result.errors.empty()) {
    scene.warnings = sceneWarnings(scene, diag.overridden());
    result.scene = std::move(scene);
  }
  return result;
}

SceneResult loadScene(const std::filesystem::path& path, std::span<const std::string> overrides,
                      const SceneReadOptions& options) {
  const std::string shown = path.string();
  const auto fail = [&](const std::string& problem) {
    SceneResult r;
    r.errors.push_back("error: " + shown + ": cannot read the scene: " + problem);
    return r;
  };
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) return fail("no such file");
  if (std::filesystem::is_directory(status)) return fail("it is a folder, not a file");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxSceneFileBytes) return fail("the file is larger than 64 MiB");

  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(errno != 0 ? std::strerror(errno) : "cannot open the file");
  // Read in chunks with a cap: a pipe or device has no size to check first.
  std::string text;
  char chunk[1 << 16];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxSceneFileBytes) return fail("the file is larger than 64 MiB");
  }
  if (in.bad()) return fail("read error");
  return parseSceneText(text, shown, overrides, options);
}

}  // namespace flotsam::cli
