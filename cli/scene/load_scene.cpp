// Reading a scene: the file, the JSON syntax (with line:column and duplicate
// keys), the --set overrides, then the validated conversion (scene_reader.cpp).

#include <flotsam/cli/scene.h>
#include <flotsam/snapshot.h>

#include "scene/json_reader.h"
#include "scene/scene_limits.h"
#include "scene/scene_overrides.h"
#include "scene/scene_reader.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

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

// How long a scene that is a FIFO may take to deliver its first byte: a
// FIFO nothing writes to is refused after this instead of blocking for ever.
constexpr int kFifoWaitSeconds = 3;

// Most keys (comments aside) one object of a scene may hold: the largest
// has 13. nlohmann's ordered_json finds a key by a linear search, so an
// object of n keys costs n² to build; past this bound keys are dropped
// (and reported), which keeps any input near-linear.
constexpr std::size_t kMaxKeysPerObject = 1000;

// Builds the tree from nlohmann's SAX events, in time linear in the text
// (nlohmann's own DOM builder with a parse callback scans an array's
// elements again after each object in it: quadratic; the measurement is in
// bench/results/2core-x86_64/NOTES.md). On the way it reports keys written
// twice in one object (nlohmann would keep the last one silently, so a
// copy-pasted key would otherwise change a value without a word), and
// keeps out of the tree what only costs: comment keys ('_'), the second
// copy of a key, and keys past kMaxKeysPerObject, with their values. A
// frame holds only its own key or index; the path is spelled out only for
// a problem, so deep nesting costs no more than its depth.
class SceneSax {
 public:
  SceneSax(Json& root, Diagnostics& diag) : m_root(root), m_diag(diag) {}

  bool null() { return add(Json(nullptr)); }
  bool boolean(bool v) { return add(Json(v)); }
  bool number_integer(Json::number_integer_t v) { return add(Json(v)); }
  bool number_unsigned(Json::number_unsigned_t v) { return add(Json(v)); }
  bool number_float(Json::number_float_t v, const Json::string_t&) { return add(Json(v)); }
  bool string(Json::string_t& v) { return add(Json(std::move(v))); }
  bool binary(Json::binary_t& v) { return add(Json::binary(std::move(v))); }
  bool start_object(std::size_t) { return open(Json::object()); }
  bool start_array(std::size_t) { return open(Json::array()); }
  bool end_object() { return close(); }
  bool end_array() { return close(); }

  bool key(Json::string_t& k) {
    if (m_skipDepth > 0) return true;
    Frame& f = m_frames.back();
    f.key = k;
    m_skipNext = true;                           // unless the key is kept
    if (!k.empty() && k[0] == '_') return true;  // a comment
    if (f.keys.size() == kMaxKeysPerObject) {
      if (!f.overfull)
        m_diag.error(pathOf(m_frames.size() - 1),
                     "more than " + std::to_string(kMaxKeysPerObject) +
                         " keys in one object (comments aside); the rest are ignored");
      f.overfull = true;
      return true;
    }
    if (!f.keys.insert(k).second) {
      m_diag.error(pathOf(m_frames.size()), "duplicate key (each key may appear once)");
      return true;
    }
    m_skipNext = false;
    return true;
  }

  template <class Exception>
  bool parse_error(std::size_t, const std::string&, const Exception& e) {
    throw e;
  }

 private:
  struct Frame {
    Json* node = nullptr;
    std::size_t nextIndex = 0;  ///< arrays: index of the next element
    bool overfull = false;      ///< objects: past kMaxKeysPerObject
    std::string key;            ///< objects: the key being read
    std::unordered_set<std::string> keys;
  };

  // Where the next value goes (nullptr: it is skipped).
  Json* slot(Json&& value) {
    if (m_frames.empty()) {
      m_root = std::move(value);
      return &m_root;
    }
    Frame& f = m_frames.back();
    if (f.node->is_array()) {
      ++f.nextIndex;
      auto& array = f.node->get_ref<Json::array_t&>();
      array.push_back(std::move(value));
      return &array.back();
    }
    // The key is new (checked in key()): appended without ordered_map's
    // linear search for it.
    auto& object = f.node->get_ref<Json::object_t&>();
    using Base = Json::object_t::Container;
    Base& items = object;
    items.emplace_back(f.key, std::move(value));
    return &items.back().second;
  }

  bool skipping(bool opens) {
    if (m_skipDepth > 0) {
      if (opens) ++m_skipDepth;
      return true;
    }
    if (m_skipNext) {
      m_skipNext = false;
      if (opens) m_skipDepth = 1;
      return true;
    }
    return false;
  }

  bool add(Json&& value) {
    if (!skipping(false)) slot(std::move(value));
    return true;
  }
  bool open(Json&& container) {
    if (skipping(true)) return true;
    m_frames.push_back(Frame{slot(std::move(container)), 0, false, {}, {}});
    return true;
  }
  bool close() {
    if (m_skipDepth > 0) {
      --m_skipDepth;
      return true;
    }
    if (!m_frames.empty()) m_frames.pop_back();
    return true;
  }

  // The path through the first `frames` frames (their current key or index).
  std::string pathOf(std::size_t frames) const {
    std::string path;
    for (std::size_t i = 0; i < frames; ++i) {
      const Frame& f = m_frames[i];
      path = f.node->is_object() ? childPath(path, f.key) : indexPath(path, f.nextIndex - 1);
    }
    return path;
  }

  Json& m_root;
  Diagnostics& m_diag;
  std::vector<Frame> m_frames;
  bool m_skipNext = false;
  std::size_t m_skipDepth = 0;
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
    case ShapeType::Box:
      return "box";
    case ShapeType::Sphere:
      return "sphere";
    case ShapeType::Capsule:
      return "capsule";
    case ShapeType::Cylinder:
      return "cylinder";
    case ShapeType::Convex:
      return "convex";
    case ShapeType::Mesh:
      return "mesh";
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
  if (!(total < double(std::numeric_limits<std::size_t>::max())))
    return std::numeric_limits<std::size_t>::max();
  return static_cast<std::size_t>(total);
}

EmitterDef emitterDef(const EmitterSettings& e, double duration) {
  EmitterDef def;
  def.center = e.center.cast<Real>();
  def.normal = e.normal.cast<Real>();
  def.shape = e.rectangle ? EmitterShape::Rectangle : EmitterShape::Disc;
  def.radius = Real(e.radius);
  def.width = Real(e.width);
  def.height = Real(e.height);
  def.speed = Real(e.speed);
  def.start = e.start;
  def.stop = e.stop ? *e.stop : duration;
  return def;
}

std::size_t emitterLayerCount(const EmitterSettings& e, double particleRadius) {
  if (!(particleRadius > 0)) return 0;
  EmitterDef def;
  def.shape = e.rectangle ? EmitterShape::Rectangle : EmitterShape::Disc;
  def.radius = Real(e.radius);
  def.width = Real(e.width);
  def.height = Real(e.height);
  return emitterLayerSize(def, particleRadius);
}

double emitterRate(const EmitterSettings& e, double particleRadius) {
  return double(emitterLayerCount(e, particleRadius)) * e.speed / (2 * particleRadius);
}

double emitterMaxParticles(const EmitterSettings& e, double particleRadius, double duration) {
  const double stop = std::min(duration, e.stop ? *e.stop : duration);
  if (stop < e.start) return 0;
  // Layers due at start + k·2r/speed ≤ stop, k ≥ 0.
  const double layers = std::floor((stop - e.start) * e.speed / (2 * particleRadius)) + 1;
  return layers * double(emitterLayerCount(e, particleRadius));
}

SceneResult parseSceneText(std::string_view text, std::string_view displayName,
                           std::span<const std::string> overrides,
                           const SceneReadOptions& options) {
  SceneResult result;
  Diagnostics diag{std::string(displayName)};
  Json root;
  // JSON's parser takes a NUL byte for the end of its input and would read
  // a scene followed by "\0garbage" as the scene alone.
  if (const std::size_t nul = text.find('\0'); nul != std::string_view::npos) {
    const auto [line, column] = lineColumn(text, nul + 1);
    diag.error("line " + std::to_string(line) + ", column " + std::to_string(column),
               "a NUL byte: a scene file is JSON text, and nothing after the byte would be read");
    result.errors = diag.take();
    return result;
  }
  if (const auto deep = findTooDeep(text)) {
    diag.error(deep->path, "nested deeper than " + std::to_string(kMaxJsonDepth) +
                               " arrays or objects (at line " + std::to_string(deep->line) +
                               ", column " + std::to_string(deep->column) + ")");
    result.errors = diag.take();
    return result;
  }
  try {
    SceneSax sax(root, diag);
    Json::sax_parse(text.begin(), text.end(), &sax);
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
  scene.sourceHash = fnv1a64(std::as_bytes(std::span(text.data(), text.size())));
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
  const std::string shown = echoedText(path.string());
  const auto fail = [&](const std::string& problem) {
    SceneResult r;
    r.errors.push_back("error: " + shown + ": cannot read the scene: " + problem);
    return r;
  };
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) return fail(missingFileProblem(path));
  if (std::filesystem::is_directory(status)) return fail("it is a folder, not a file");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxSceneFileBytes) return fail("the file is larger than 64 MiB");

  // Opened without blocking: a FIFO that no program writes to would block the
  // open for ever. A pipe (a FIFO with a writer, `<(...)`, /dev/stdin) is then
  // given kFifoWaitSeconds for its first byte or its end.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return fail(std::strerror(errno));
  struct FdCloser {
    int fd;
    ~FdCloser() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) == 0 && S_ISFIFO(st.st_mode)) {
    pollfd p{fd, POLLIN, 0};
    int ready = 0;
    do {
      ready = ::poll(&p, 1, kFifoWaitSeconds * 1000);
    } while (ready < 0 && errno == EINTR);
    if (ready == 0)
      return fail("it is a FIFO and nothing was written to it within " +
                  std::to_string(kFifoWaitSeconds) +
                  " s (start the program that writes it first, or pipe the scene in)");
  }
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) (void)::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  // Read in chunks with a cap: a pipe or device has no size to check first.
  std::string text;
  char chunk[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return fail(std::string("read error: ") + std::strerror(errno));
    if (n == 0) break;
    text.append(chunk, static_cast<std::size_t>(n));
    if (text.size() > kMaxSceneFileBytes) return fail("the file is larger than 64 MiB");
  }
  return parseSceneText(text, path.string(), overrides, options);
}

}  // namespace flotsam::cli
