#pragma once
/// @file preview_renderer.h
/// A small software renderer for preview frames: an orthographic view along
/// −z (x to the right, y up), fluid particles as shaded discs coloured by
/// speed, a container's samples as a translucent grey that darkens where many
/// lie behind one another (so it reads as a glass tank: its side walls and
/// floor as lines, its front and back walls as a light tint), and bodies'
/// samples as opaque tiles that hide fluid behind them and are hidden by
/// fluid in front. Captions (the scene's name, the simulated time and a
/// colour legend) are drawn in a built-in 5 × 7 bitmap font.

#include <flotsam/real.h>

#include <array>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace flotsam::cli {

/// A rectangle of image pixels: its top-left corner and its size.
struct PixelRect {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;
};

/// Renders particle frames into an RGB image.
class PreviewRenderer {
 public:
  /// Frames `region` (its x and y extent; z only orders the particles).
  /// `particleRadius` (m) sets the disc size; `speedScale` (m/s) is the speed
  /// drawn in the hottest colour. Width and height in pixels, > 0.
  PreviewRenderer(const Aabb& region, Real particleRadius, Real speedScale, int width = 640,
                  int height = 480);

  /// Fills the image with the background.
  void clear();
  /// Adds boundary samples (m), drawn behind all fluid.
  void drawBoundary(std::span<const Vec3> points);
  /// Draws a solid body's samples (m) as opaque tiles of one sample spacing
  /// in `rgb`, shaded lighter towards the viewer, depth-tested like fluid.
  void drawSolid(std::span<const Vec3> points, const std::array<std::uint8_t, 3>& rgb);
  /// Draws fluid particles (m) with their velocities (m/s), nearest (largest z) in front.
  void drawFluid(std::span<const Vec3> positions, std::span<const Vec3> velocities);
  /// Draws a thin bar along the bottom edge, `fraction` (0…1) of the width long.
  void drawTimeBar(double fraction);

  /// Draws `text` in the built-in font, `scale` (≥ 1) image pixels per font
  /// pixel, its top-left corner at (x, y), over a darkened box; clipped to
  /// the image. Characters outside printable ASCII are drawn as '?'.
  void drawText(int x, int y, std::string_view text, const std::array<std::uint8_t, 3>& rgb,
                int scale);
  /// Draws the captions: the scene's `name` at the top left (cut to what
  /// fits, with "..."), the simulated `time` (s) under it as "t = 0.400 s",
  /// and at the top right the legend, a bar of the speed colours from 0
  /// (bottom) to the speed scale (top) with those two values in m/s.
  void drawCaptions(std::string_view name, double time);
  /// Where drawCaptions puts the name, the time and the legend's bar.
  [[nodiscard]] PixelRect nameRect() const;
  [[nodiscard]] PixelRect timeRect() const;
  [[nodiscard]] PixelRect legendRect() const;
  /// Image pixels per font pixel of the captions: 1 up to 320 × 240, 2 at
  /// 640 × 480.
  [[nodiscard]] int textScale() const;

  /// The image, 3 bytes per pixel, rows top to bottom.
  [[nodiscard]] const std::vector<std::uint8_t>& rgb() const { return m_rgb; }
  /// Width in pixels.
  [[nodiscard]] int width() const { return m_width; }
  /// Height in pixels.
  [[nodiscard]] int height() const { return m_height; }

 private:
  /// Pixel coordinates of a world point (x right, y up).
  void project(const Vec3& p, double& px, double& py) const;
  /// Whether a disc of `reach` pixels around (px, py) can touch the image (false for NaN).
  [[nodiscard]] bool onCanvas(double px, double py, int reach) const;

  int m_width;
  int m_height;
  double m_scale = 1;       ///< pixels per metre
  double m_originX = 0;     ///< pixel x of world x = 0
  double m_originY = 0;     ///< pixel y of world y = 0 (y grows downwards in the image)
  double m_discRadius = 1;  ///< pixels
  Real m_speedScale = 1;
  std::vector<std::uint8_t> m_rgb;
  std::vector<float> m_depth;  ///< z of the fluid or solid drawn at each pixel
};

}  // namespace flotsam::cli
