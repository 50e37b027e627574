#include "output/html_viewer.h"

#include "output/viewer_page.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>

namespace flotsam::cli {

namespace {

namespace fs = std::filesystem;

constexpr double kMaxCode16 = 65535;
constexpr double kMaxCode8 = 255;
// Stride doublings past this would overflow; no run has 2^62 frames.
constexpr std::uint64_t kMaxStride = std::uint64_t(1) << 62;

std::uint8_t code8(double value, double scale) {
  const double t = value / scale;
  if (!(t > 0)) return 0;  // also NaN
  return std::uint8_t(std::lround(std::min(t, 1.0) * kMaxCode8));
}

// "second", "4th", "8th", …: the stride in words, as "every second frame" reads.
std::string everyNth(std::uint64_t n) {
  if (n == 2) return "second";
  if (n == 3) return "third";
  const std::uint64_t tens = n % 100, units = n % 10;
  const char* suffix = tens >= 11 && tens <= 13 ? "th"
                       : units == 1             ? "st"
                       : units == 2             ? "nd"
                       : units == 3             ? "rd"
                                                : "th";
  return std::to_string(n) + suffix;
}

void putU16(std::uint8_t* at, std::uint16_t v) {
  at[0] = std::uint8_t(v & 0xFF);
  at[1] = std::uint8_t(v >> 8);
}

// A JSON text that can stand inside a <script> element: no "<" in it, so
// no "</script" or "<!--" (JSON has "<" only in strings, where \u003c means
// the same).
std::string scriptSafe(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    if (c == '<')
      out += "\\u003c";
    else
      out += c;
  }
  return out;
}

// The same for three.js's own text: "</script" would end its element early.
std::string scriptSafeCode(std::string_view code) {
  std::string out(code);
  for (std::size_t at = out.find("</script"); at != std::string::npos;
       at = out.find("</script", at + 3))
    out.replace(at, 2, "<\\/");
  return out;
}

// A file written through a temporary and a rename; error() says why a call failed.
class PageFile {
 public:
  explicit PageFile(const fs::path& path) : m_path(path), m_tmp(path.string() + ".tmp") {
    m_file = std::fopen(m_tmp.c_str(), "wb");
    if (!m_file) m_error = "cannot create " + m_tmp.string() + ": " + std::strerror(errno);
  }
  ~PageFile() {
    if (m_file) {
      std::fclose(m_file);
      std::error_code ec;
      fs::remove(m_tmp, ec);
    }
  }
  PageFile(const PageFile&) = delete;
  PageFile& operator=(const PageFile&) = delete;

  bool put(std::string_view text) {
    if (!m_file) return false;
    if (std::fwrite(text.data(), 1, text.size(), m_file) != text.size()) {
      m_error = "cannot write " + m_tmp.string() + ": " + std::strerror(errno);
      return false;
    }
    return true;
  }

  bool finish() {
    if (!m_file) return false;
    const bool flushed = std::fflush(m_file) == 0;
    const int flushErrno = errno;
    const bool closed = std::fclose(m_file) == 0;
    m_file = nullptr;
    std::error_code ec;
    if (!flushed || !closed) {
      m_error =
          "cannot write " + m_tmp.string() + ": " + std::strerror(flushed ? errno : flushErrno);
      fs::remove(m_tmp, ec);
      return false;
    }
    fs::rename(m_tmp, m_path, ec);
    if (ec) {
      m_error = "cannot rename " + m_tmp.string() + " to " + m_path.string() + ": " + ec.message();
      fs::remove(m_tmp, ec);
      return false;
    }
    return true;
  }

  const std::string& error() const { return m_error; }

 private:
  fs::path m_path, m_tmp;
  std::string m_error;
  std::FILE* m_file = nullptr;
};

nlohmann::ordered_json shapeJson(const ViewerShape& s) {
  nlohmann::ordered_json j;
  j["name"] = s.name;
  j["type"] = s.type;
  if (s.type == "box" || s.type == "bounds") j["half_extents"] = s.halfExtents;
  if (s.type == "bounds") j["centre"] = s.centre;
  if (s.type == "sphere" || s.type == "capsule" || s.type == "cylinder") j["radius"] = s.radius;
  if (s.type == "capsule" || s.type == "cylinder") j["height"] = s.height;
  if (s.type == "mesh") {
    // float32, little-endian as the page's Float32Array reads it on the usual hosts.
    static_assert(std::endian::native == std::endian::little,
                  "the page reads little-endian floats");
    std::string b64;
    appendBase64({reinterpret_cast<const std::uint8_t*>(s.triangles.data()),
                  s.triangles.size() * sizeof(float)},
                 b64);
    j["triangles"] = b64;
  }
  return j;
}

}  // namespace

void appendBase64(std::span<const std::uint8_t> bytes, std::string& out) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  out.reserve(out.size() + (bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const std::uint32_t v = std::uint32_t(bytes[i]) << 16 | std::uint32_t(bytes[i + 1]) << 8 |
                            std::uint32_t(bytes[i + 2]);
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    std::uint32_t v = std::uint32_t(bytes[i]) << 16;
    if (rest == 2) v |= std::uint32_t(bytes[i + 1]) << 8;
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
}

Result<std::string> readThreeJs(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    return fail("not found: install the Debian package libjs-three");
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (!in || ss.str().empty()) return fail(std::string("cannot be read: ") + std::strerror(errno));
  return std::move(ss).str();
}

ViewerRecorder::ViewerRecorder(ViewerSettings settings) : m_settings(std::move(settings)) {
  if (!(m_settings.speedScale > 0)) m_settings.speedScale = 1;
  if (!(m_settings.pressureScale > 0)) m_settings.pressureScale = 1;
}

void ViewerRecorder::addFrame(std::uint64_t index, double time, std::span<const Vec3> positions,
                              std::span<const Vec3> velocities, std::span<const Real> pressures,
                              std::span<const ViewerPose> bodies) {
  ++m_recorded;
  ViewerFrame f;
  f.index = index;
  f.time = time;
  f.particles = std::uint32_t(std::min<std::size_t>(positions.size(), 0xFFFFFFFFu));
  const std::size_t n = f.particles;
  Vec3 lo = Vec3::Constant(std::numeric_limits<Real>::max()), hi = -lo;
  for (std::size_t i = 0; i < n; ++i)
    if (positions[i].allFinite()) lo = lo.cwiseMin(positions[i]), hi = hi.cwiseMax(positions[i]);
  if (!(lo.array() <= hi.array()).all()) lo = hi = Vec3::Zero();
  // The bounds in float, rounded outwards: they hold every particle in a
  // double build too.
  for (int k = 0; k < 3; ++k) {
    float flo = float(lo[k]), fhi = float(hi[k]);
    if (double(flo) > double(lo[k])) flo = std::nextafter(flo, -std::numeric_limits<float>::max());
    if (double(fhi) < double(hi[k])) fhi = std::nextafter(fhi, std::numeric_limits<float>::max());
    f.lo[std::size_t(k)] = flo;
    f.hi[std::size_t(k)] = fhi;
  }
  f.data.assign(n * kViewerBytesPerParticle, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      const double extent = double(f.hi[std::size_t(k)]) - double(f.lo[std::size_t(k)]);
      const double t = extent > 0 ? (double(positions[i][k]) - f.lo[std::size_t(k)]) / extent : 0;
      const double q = std::isfinite(t) ? std::clamp(t, 0.0, 1.0) * kMaxCode16 : 0;
      putU16(&f.data[6 * i + 2 * std::size_t(k)], std::uint16_t(std::lround(q)));
    }
  // Speeds as fractions of the frame's own top speed (the page scales them
  // to the run's, known only at its end); pressures of the fixed scale.
  double topSpeed = 0, topPressure = 0;
  for (std::size_t i = 0; i < n && i < velocities.size(); ++i)
    if (const double v = double(velocities[i].norm()); std::isfinite(v))
      topSpeed = std::max(topSpeed, v);
  for (std::size_t i = 0; i < n && i < pressures.size(); ++i)
    if (const double p = double(pressures[i]); std::isfinite(p))
      topPressure = std::max(topPressure, p);
  f.topSpeed = float(topSpeed);
  f.topPressure = float(topPressure);
  m_topSpeed = std::max(m_topSpeed, double(f.topSpeed));
  std::uint8_t* speed = f.data.data() + 6 * n;
  std::uint8_t* pressure = speed + n;
  for (std::size_t i = 0; i < n; ++i) {
    speed[i] = i < velocities.size() && f.topSpeed > 0
                   ? code8(double(velocities[i].norm()), double(f.topSpeed))
                   : 0;
    pressure[i] = i < pressures.size() ? code8(double(pressures[i]), m_settings.pressureScale) : 0;
  }
  f.bodies.assign(bodies.begin(), bodies.end());

  if (index % m_stride != 0) {
    m_last = std::move(f);
    return;
  }
  m_last.reset();
  m_bytes += f.data.size();
  m_frames.push_back(std::move(f));
  // Over the cap: keep every second frame of those held, until it fits or
  // one frame is left.
  while (m_bytes > m_settings.maxFrameBytes && m_frames.size() > 1 && m_stride < kMaxStride) {
    m_stride *= 2;
    std::vector<ViewerFrame> kept;
    kept.reserve(m_frames.size() / 2 + 1);
    m_bytes = 0;
    for (ViewerFrame& g : m_frames) {
      if (g.index % m_stride == 0) {
        m_bytes += g.data.size();
        kept.push_back(std::move(g));
      } else if (&g == &m_frames.back()) {
        m_last = std::move(g);  // the latest frame stays, outside the cap
      }
    }
    m_frames = std::move(kept);
  }
}

std::vector<const ViewerFrame*> ViewerRecorder::frames() const {
  std::vector<const ViewerFrame*> out;
  out.reserve(m_frames.size() + 1);
  for (const ViewerFrame& f : m_frames) out.push_back(&f);
  if (m_last && (m_frames.empty() || m_last->index > m_frames.back().index))
    out.push_back(&*m_last);
  return out;
}

std::size_t ViewerRecorder::heldBytes() const {
  return m_bytes + (m_last ? m_last->data.size() : 0);
}

Result<void> ViewerRecorder::write(const fs::path& path, std::string_view threeJs) const {
  const std::vector<const ViewerFrame*> shown = frames();
  nlohmann::ordered_json meta;
  meta["name"] = m_settings.name;
  meta["particle_radius"] = m_settings.particleRadius;
  meta["duration"] = m_settings.duration;
  meta["output_fps"] = m_settings.outputFps;
  if (m_settings.container) meta["container"] = *m_settings.container;
  meta["speed_scale"] = speedScale();
  meta["pressure_scale"] = m_settings.pressureScale;
  meta["frames_recorded"] = m_recorded;
  meta["stride"] = m_stride;
  meta["max_frame_bytes"] = m_settings.maxFrameBytes;
  std::string note;
  if (m_stride > 1) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "%zu of the run's %llu frames are shown (every %s frame, and the last): the "
                  "page holds at most %zu MiB of frame data",
                  shown.size(), static_cast<unsigned long long>(m_recorded),
                  everyNth(m_stride).c_str(), m_settings.maxFrameBytes >> 20);
    note = buf;
  }
  meta["note"] = note;
  nlohmann::ordered_json shapes = nlohmann::ordered_json::array();
  for (const ViewerShape& s : m_settings.bodies) shapes.push_back(shapeJson(s));
  meta["bodies"] = shapes;
  const auto dump = [](const nlohmann::ordered_json& j) {
    return scriptSafe(j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  };

  PageFile file(path);
  if (!file.put(kViewerPageHead) || !file.put("<script>\n") || !file.put(scriptSafeCode(threeJs)) ||
      !file.put("\n</script>\n<script>\nconst META = ") || !file.put(dump(meta)) ||
      !file.put(";\nconst FRAMES = [\n"))
    return fail(file.error());
  std::string line;
  for (const ViewerFrame* f : shown) {
    nlohmann::ordered_json j;
    j["k"] = f->index;
    j["t"] = f->time;
    j["n"] = f->particles;
    j["lo"] = f->lo;
    j["hi"] = f->hi;
    j["vs"] = f->topSpeed;
    j["pm"] = f->topPressure;
    j["b"] = f->bodies;
    line = dump(j);
    line.pop_back();  // the closing brace: the payload goes last
    line += ",\"d\":\"";
    appendBase64(f->data, line);
    line += "\"},\n";
    if (!file.put(line)) return fail(file.error());
  }
  if (!file.put("];\n</script>\n<script>\n") || !file.put(kViewerPageScript) ||
      !file.put("\n</script>\n</body>\n</html>\n") || !file.finish())
    return fail(file.error());
  return {};
}

}  // namespace flotsam::cli
