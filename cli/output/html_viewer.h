#pragma once
/// @file html_viewer.h
/// The playback page of `flotsam run --html` (shared/scene-format.md): a
/// self-contained `view.html` that opens from file:// with no server and
/// plays the run back with three.js (inlined into the page when it is
/// written): particles coloured by speed or pressure, the bodies as their
/// shapes, the container, play/pause/scrub, the time, the scene's name and
/// the particle count.
///
/// The recorder keeps every output frame compact in memory — positions as
/// uint16 within the frame's own particle bounds (an error of at most
/// 1/131070 of the bounds' extent), speed and pressure as a uint8 each —
/// and writes the page once, at the end of the run (also one that diverged
/// or was interrupted). Past `ViewerSettings::maxFrameBytes` it keeps every
/// second frame of those it holds, then every fourth, and so on, and the
/// page says so; the last frame recorded is always kept.

#include <flotsam/real.h>
#include <flotsam/result.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace flotsam::cli {

/// Frame data a page holds at most before frames are subsampled, bytes (8
/// bytes per particle and frame: 64 MiB hold 128 frames of 64k particles,
/// and a page of that size still opens in a browser within seconds).
inline constexpr std::size_t kViewerMaxFrameBytes = std::size_t(64) << 20;

/// A mesh body with more triangles than this is drawn as its box: the page
/// stays small (36 bytes a triangle, before base64) and quick to draw.
inline constexpr std::size_t kViewerMaxTriangles = 20000;

/// Bytes per particle and frame: three uint16 coordinates, a uint8 speed and
/// a uint8 pressure.
inline constexpr std::size_t kViewerBytesPerParticle = 8;

/// How a body is drawn.
struct ViewerShape {
  /// "box", "sphere", "capsule", "cylinder", "mesh" (a mesh body as its
  /// triangles, a convex one as its hull), or "bounds" (a mesh of more than
  /// kViewerMaxTriangles drawn as its box in the body frame).
  std::string type = "box";
  std::string name;  ///< the body's name
  /// Box and bounds: half extents, m; bounds: the box's centre in the body
  /// frame (centre of mass, principal axes), m.
  std::array<double, 3> halfExtents{};
  std::array<double, 3> centre{};
  double radius = 0;  ///< sphere, capsule, cylinder, m
  /// Capsule: the length of its cylinder between the caps' centres; cylinder:
  /// its whole length; both along the local y axis, m.
  double height = 0;
  /// Mesh: 9 numbers per triangle, its corners in the body frame, m.
  std::vector<float> triangles;
};

/// What a page shows besides the frames.
struct ViewerSettings {
  std::string name;           ///< the scene's name, shown on the page
  double particleRadius = 0;  ///< m, > 0: the drawn particle size
  double duration = 0;        ///< the scene's duration, s
  double outputFps = 0;       ///< frames per simulated second, > 0
  /// The container's corners, m, when the scene has one.
  std::optional<std::array<double, 6>> container;
  /// m/s drawn in the hottest colour when no frame has a particle moving
  /// (> 0); otherwise the page's speed scale is the run's top speed, the
  /// largest of the recorded frames' `topSpeed`.
  double speedScale = 1;
  double pressureScale = 1;  ///< Pa drawn in the hottest colour, > 0
  /// The cap on frame data held, bytes (default kViewerMaxFrameBytes).
  std::size_t maxFrameBytes = kViewerMaxFrameBytes;
  std::vector<ViewerShape> bodies;  ///< in scene order
};

/// A body's pose in a frame: the centre of mass (x, y, z, m) and the
/// orientation of its body frame (qx, qy, qz, qw).
using ViewerPose = std::array<float, 7>;

/// One recorded frame.
struct ViewerFrame {
  std::uint64_t index = 0;          ///< the output frame's number (its fluid.csv row)
  double time = 0;                  ///< s
  std::array<float, 3> lo{}, hi{};  ///< the particles' bounds the positions are quantized in, m
  std::uint32_t particles = 0;      ///< particles in the frame
  /// The frame's top speed, m/s (0 when nothing moves): its speed code 255.
  float topSpeed = 0;
  /// The frame's top pressure, Pa (0 when no particle is under pressure).
  float topPressure = 0;
  /// particles × 3 little-endian uint16 coordinates, then a uint8 speed
  /// (0…255 for 0…topSpeed) and a uint8 pressure (0…255 for
  /// 0…ViewerSettings::pressureScale, clamped) per particle.
  std::vector<std::uint8_t> data;
  std::vector<ViewerPose> bodies;  ///< one per body, scene order
};

/// Collects the frames of a run and writes the page.
class ViewerRecorder {
 public:
  explicit ViewerRecorder(ViewerSettings settings);

  /// Records output frame `index` at `time` (s): positions (m), velocities
  /// (m/s) and pressures (Pa, may be empty: drawn as 0) of the fluid, and
  /// the bodies' poses. Frames come in increasing `index`. Non-finite
  /// values are drawn at the bounds' corner and as 0 (the run never hands
  /// them: it checks a frame before writing it).
  void addFrame(std::uint64_t index, double time, std::span<const Vec3> positions,
                std::span<const Vec3> velocities, std::span<const Real> pressures,
                std::span<const ViewerPose> bodies);

  /// The frames the page will hold, in order: those whose index is a
  /// multiple of stride(), and the last one recorded.
  [[nodiscard]] std::vector<const ViewerFrame*> frames() const;
  /// 1 until the cap is reached, then 2, 4, …
  [[nodiscard]] std::uint64_t stride() const { return m_stride; }
  /// Frames recorded so far.
  [[nodiscard]] std::uint64_t recorded() const { return m_recorded; }
  /// The page's speed scale, m/s: the top speed of the frames recorded so
  /// far, or ViewerSettings::speedScale while none has a moving particle.
  [[nodiscard]] double speedScale() const {
    return m_topSpeed > 0 ? m_topSpeed : m_settings.speedScale;
  }
  /// Bytes of frame data held now (at most the cap plus one frame).
  [[nodiscard]] std::size_t heldBytes() const;

  /// Writes the page to `path` (through `path.tmp` and a rename), with
  /// `threeJs`, the text of three.js, inlined; the error says why not.
  [[nodiscard]] Result<void> write(const std::filesystem::path& path,
                                   std::string_view threeJs) const;

 private:
  ViewerSettings m_settings;
  std::vector<ViewerFrame> m_frames;  // index % m_stride == 0
  std::optional<ViewerFrame> m_last;  // the latest frame, when not in m_frames
  double m_topSpeed = 0;              // the largest topSpeed recorded, m/s
  std::size_t m_bytes = 0;            // data bytes in m_frames
  std::uint64_t m_stride = 1;
  std::uint64_t m_recorded = 0;
};

/// The text of three.js, read from `path`; when it cannot, an error ("not
/// found: install the Debian package libjs-three", or the system's reason).
[[nodiscard]] Result<std::string> readThreeJs(const std::filesystem::path& path);

/// The standard base64 (RFC 4648, with padding) of `bytes`, appended to `out`.
void appendBase64(std::span<const std::uint8_t> bytes, std::string& out);

}  // namespace flotsam::cli
