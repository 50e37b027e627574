#include "output/preview_renderer.h"

#include "output/bitmap_font.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace flotsam::cli {

namespace {

constexpr std::array<std::uint8_t, 3> kBackground = {24, 26, 32};
constexpr std::array<std::uint8_t, 3> kWall = {170, 172, 178};
constexpr std::array<std::uint8_t, 3> kTimeBar = {90, 150, 220};
// Each boundary sample lets this fraction of what is behind it show through.
constexpr double kWallTransmission = 0.93;
constexpr int kMarginPixels = 12;
constexpr std::array<std::uint8_t, 3> kText = {235, 236, 240};
// Captions: their distance from the image's edges and between lines, in
// font pixels; the text box darkens what is behind it to this fraction.
constexpr int kCaptionInset = 2;
constexpr int kLineAdvance = kGlyphHeight + 3;
constexpr double kTextBoxShade = 0.45;
// The legend's bar, font pixels, and the longest time caption, characters.
constexpr int kLegendBarWidth = 7;
constexpr int kLegendBarHeight = 60;
constexpr int kTimeChars = 16;
// Width kept free for the legend and its labels at the right, characters.
constexpr int kLegendChars = 10;

// Speed colour map, slow to fast: deep blue, cyan, yellow, red.
constexpr std::array<std::array<double, 3>, 4> kSpeedStops = {
    {{25, 70, 170}, {40, 185, 230}, {250, 220, 70}, {220, 45, 35}}};

std::array<double, 3> speedColour(double t) {
  t = std::clamp(t, 0.0, 1.0) * double(kSpeedStops.size() - 1);
  const std::size_t i = std::min<std::size_t>(std::size_t(t), kSpeedStops.size() - 2);
  const double f = t - double(i);
  std::array<double, 3> c{};
  for (int k = 0; k < 3; ++k) c[k] = kSpeedStops[i][k] * (1 - f) + kSpeedStops[i + 1][k] * f;
  return c;
}

}  // namespace

PreviewRenderer::PreviewRenderer(const Aabb& region, Real particleRadius, Real speedScale,
                                 int width, int height)
    : m_width(std::max(width, 1)), m_height(std::max(height, 1)), m_speedScale(speedScale) {
  const double dx = std::max(double(region.hi.x() - region.lo.x()), 1e-9);
  const double dy = std::max(double(region.hi.y() - region.lo.y()), 1e-9);
  const double usableX = std::max(1, m_width - 2 * kMarginPixels);
  const double usableY = std::max(1, m_height - 2 * kMarginPixels);
  m_scale = std::min(usableX / dx, usableY / dy);
  const double cx = 0.5 * (double(region.lo.x()) + double(region.hi.x()));
  const double cy = 0.5 * (double(region.lo.y()) + double(region.hi.y()));
  m_originX = 0.5 * m_width - cx * m_scale;
  m_originY = 0.5 * m_height + cy * m_scale;
  m_discRadius =
      std::clamp(double(particleRadius) * m_scale, 1.0, double(std::max(m_width, m_height)));
  if (!std::isfinite(m_discRadius)) m_discRadius = 1;
  if (!(m_speedScale > 0)) m_speedScale = 1;
  m_rgb.resize(std::size_t(m_width) * std::size_t(m_height) * 3);
  m_depth.resize(std::size_t(m_width) * std::size_t(m_height));
  clear();
}

bool PreviewRenderer::onCanvas(double px, double py, int reach) const {
  // Also keeps the conversions to int below in range.
  return px > -reach - 1 && py > -reach - 1 && px < m_width + reach + 1 &&
         py < m_height + reach + 1;
}

void PreviewRenderer::project(const Vec3& p, double& px, double& py) const {
  px = m_originX + double(p.x()) * m_scale;
  py = m_originY - double(p.y()) * m_scale;
}

void PreviewRenderer::clear() {
  for (std::size_t i = 0; i < m_depth.size(); ++i) {
    std::copy(kBackground.begin(), kBackground.end(), m_rgb.begin() + std::ptrdiff_t(3 * i));
    m_depth[i] = -std::numeric_limits<float>::infinity();
  }
}

void PreviewRenderer::drawBoundary(std::span<const Vec3> points) {
  // Count the samples over each pixel, then blend toward the wall colour.
  std::vector<std::uint16_t> count(m_depth.size(), 0);
  // Squares about one sample spacing (2r) wide, so a wall seen face-on is an even tint.
  const int r = std::max(0, int(m_discRadius - 0.5));
  for (const Vec3& p : points) {
    double px, py;
    project(p, px, py);
    if (!onCanvas(px, py, r)) continue;
    const int cx = int(std::lround(px)), cy = int(std::lround(py));
    for (int y = std::max(0, cy - r); y <= std::min(m_height - 1, cy + r); ++y)
      for (int x = std::max(0, cx - r); x <= std::min(m_width - 1, cx + r); ++x) {
        std::uint16_t& c = count[std::size_t(y) * std::size_t(m_width) + std::size_t(x)];
        if (c < 0xFFFF) ++c;
      }
  }
  for (std::size_t i = 0; i < count.size(); ++i) {
    if (count[i] == 0) continue;
    const double cover = 1 - std::pow(kWallTransmission, double(count[i]));
    for (int k = 0; k < 3; ++k) {
      std::uint8_t& ch = m_rgb[3 * i + std::size_t(k)];
      ch = std::uint8_t(std::lround(ch * (1 - cover) + kWall[std::size_t(k)] * cover));
    }
  }
}

void PreviewRenderer::drawSolid(std::span<const Vec3> points,
                                const std::array<std::uint8_t, 3>& rgb) {
  if (points.empty()) return;
  // Depth range of the body, for shading: nearer samples lighter.
  double zLo = std::numeric_limits<double>::infinity(), zHi = -zLo;
  for (const Vec3& p : points)
    if (std::isfinite(double(p.z())))
      zLo = std::min(zLo, double(p.z())), zHi = std::max(zHi, double(p.z()));
  const double zSpan = std::max(zHi - zLo, 1e-12);
  const int r = std::max(0, int(m_discRadius - 0.5));
  for (const Vec3& p : points) {
    double px, py;
    project(p, px, py);
    const float z = float(p.z());
    if (!onCanvas(px, py, r) || !std::isfinite(z)) continue;
    const double shade = 0.6 + 0.4 * (double(z) - zLo) / zSpan;
    const int cx = int(std::lround(px)), cy = int(std::lround(py));
    for (int y = std::max(0, cy - r); y <= std::min(m_height - 1, cy + r); ++y)
      for (int x = std::max(0, cx - r); x <= std::min(m_width - 1, cx + r); ++x) {
        const std::size_t pix = std::size_t(y) * std::size_t(m_width) + std::size_t(x);
        if (!(z > m_depth[pix])) continue;
        m_depth[pix] = z;
        for (int k = 0; k < 3; ++k)
          m_rgb[3 * pix + std::size_t(k)] =
              std::uint8_t(std::clamp(rgb[std::size_t(k)] * shade, 0.0, 255.0));
      }
  }
}

void PreviewRenderer::drawFluid(std::span<const Vec3> positions, std::span<const Vec3> velocities) {
  const double R = m_discRadius;
  const int reach = int(std::ceil(R));
  for (std::size_t i = 0; i < positions.size(); ++i) {
    double px, py;
    project(positions[i], px, py);
    const float z = float(positions[i].z());
    if (!onCanvas(px, py, reach) || !std::isfinite(z)) continue;
    const double speed = i < velocities.size() ? double(velocities[i].norm()) : 0.0;
    const auto colour = speedColour(speed / double(m_speedScale));
    const int cx = int(std::floor(px)), cy = int(std::floor(py));
    for (int y = std::max(0, cy - reach); y <= std::min(m_height - 1, cy + reach); ++y)
      for (int x = std::max(0, cx - reach); x <= std::min(m_width - 1, cx + reach); ++x) {
        const double dx = (x + 0.5) - px, dy = (y + 0.5) - py;
        const double d2 = (dx * dx + dy * dy) / (R * R);
        if (d2 > 1) continue;
        const std::size_t pix = std::size_t(y) * std::size_t(m_width) + std::size_t(x);
        if (!(z > m_depth[pix])) continue;
        m_depth[pix] = z;
        // A sphere lit from the viewer: brighter at the centre.
        const double shade = 0.55 + 0.45 * std::sqrt(1 - d2);
        for (int k = 0; k < 3; ++k)
          m_rgb[3 * pix + std::size_t(k)] =
              std::uint8_t(std::clamp(colour[std::size_t(k)] * shade, 0.0, 255.0));
      }
  }
}

void PreviewRenderer::drawTimeBar(double fraction) {
  if (!std::isfinite(fraction)) return;
  const int length = int(std::lround(std::clamp(fraction, 0.0, 1.0) * m_width));
  for (int y = std::max(0, m_height - 3); y < m_height; ++y)
    for (int x = 0; x < length; ++x)
      std::copy(kTimeBar.begin(), kTimeBar.end(),
                m_rgb.begin() +
                    std::ptrdiff_t(3 * (std::size_t(y) * std::size_t(m_width) + std::size_t(x))));
}

}  // namespace flotsam::cli

namespace flotsam::cli {

int PreviewRenderer::textScale() const {
  return std::max(1, std::min(m_width / 320, m_height / 240));
}

void PreviewRenderer::drawText(int x, int y, std::string_view text,
                               const std::array<std::uint8_t, 3>& rgb, int scale) {
  scale = std::max(1, scale);
  const int advance = (kGlyphWidth + 1) * scale;
  // The darkened box, one font pixel around the text.
  const int x0 = std::max(0, x - scale), y0 = std::max(0, y - scale);
  const int x1 = std::min(m_width, x + int(text.size()) * advance + scale);
  const int y1 = std::min(m_height, y + (kGlyphHeight + 1) * scale);
  for (int py = y0; py < y1; ++py)
    for (int px = x0; px < x1; ++px)
      for (int k = 0; k < 3; ++k) {
        std::uint8_t& ch =
            m_rgb[3 * (std::size_t(py) * std::size_t(m_width) + std::size_t(px)) + std::size_t(k)];
        ch = std::uint8_t(std::lround(ch * kTextBoxShade));
      }
  for (std::size_t i = 0; i < text.size(); ++i) {
    const std::uint8_t* rows = glyphRows(text[i]);
    const int gx = x + int(i) * advance;
    for (int row = 0; row < kGlyphHeight; ++row)
      for (int col = 0; col < kGlyphWidth; ++col) {
        if (!(rows[row] & (0x10 >> col))) continue;
        for (int sy = 0; sy < scale; ++sy)
          for (int sx = 0; sx < scale; ++sx) {
            const int px = gx + col * scale + sx, py = y + row * scale + sy;
            if (px < 0 || py < 0 || px >= m_width || py >= m_height) continue;
            std::copy(rgb.begin(), rgb.end(),
                      m_rgb.begin() + std::ptrdiff_t(3 * (std::size_t(py) * std::size_t(m_width) +
                                                          std::size_t(px))));
          }
      }
  }
}

// A caption's box is its text and one font pixel around it (drawText's
// darkened box).
PixelRect PreviewRenderer::nameRect() const {
  const int s = textScale();
  const int chars =
      std::max(1, m_width / ((kGlyphWidth + 1) * s) - 2 * kCaptionInset - kLegendChars);
  return {kCaptionInset * s, kCaptionInset * s, chars * (kGlyphWidth + 1) * s + 2 * s,
          (kGlyphHeight + 2) * s};
}

PixelRect PreviewRenderer::timeRect() const {
  const int s = textScale();
  return {kCaptionInset * s, (kCaptionInset + kLineAdvance) * s,
          kTimeChars * (kGlyphWidth + 1) * s + 2 * s, (kGlyphHeight + 2) * s};
}

PixelRect PreviewRenderer::legendRect() const {
  const int s = textScale();
  const int height = std::min(kLegendBarHeight * s, std::max(1, m_height / 2));
  return {m_width - (kCaptionInset + kLegendBarWidth) * s, (kCaptionInset + kLineAdvance) * s,
          kLegendBarWidth * s, height};
}

void PreviewRenderer::drawCaptions(std::string_view name, double time) {
  const int s = textScale();
  const int advance = (kGlyphWidth + 1) * s;
  const PixelRect nr = nameRect();
  const std::size_t fit = std::size_t((nr.width - 2 * s) / advance);
  std::string shown(name.substr(0, fit));
  if (name.size() > fit && fit > 3) shown = std::string(name.substr(0, fit - 3)) + "...";
  if (!shown.empty()) drawText(nr.x + s, nr.y + s, shown, kText, s);

  char buf[64];
  if (std::isfinite(time)) {
    std::snprintf(buf, sizeof buf, "t = %.3f s", time);
    const PixelRect tr = timeRect();
    drawText(tr.x + s, tr.y + s, std::string_view(buf).substr(0, kTimeChars), kText, s);
  }

  // The legend: its bar, slow (bottom) to fast (top), and its two values.
  const PixelRect lr = legendRect();
  const std::string title = "speed m/s";
  drawText(m_width - kCaptionInset * s - int(title.size()) * advance, (kCaptionInset + 1) * s,
           title, kText, s);
  for (int y = 0; y < lr.height; ++y) {
    const double t = lr.height > 1 ? double(lr.height - 1 - y) / double(lr.height - 1) : 0;
    const auto c = speedColour(t);
    for (int x = 0; x < lr.width; ++x) {
      const int px = lr.x + x, py = lr.y + y;
      if (px < 0 || py < 0 || px >= m_width || py >= m_height) continue;
      for (int k = 0; k < 3; ++k)
        m_rgb[3 * (std::size_t(py) * std::size_t(m_width) + std::size_t(px)) + std::size_t(k)] =
            std::uint8_t(std::lround(c[std::size_t(k)]));
    }
  }
  std::snprintf(buf, sizeof buf, "%.3g", double(m_speedScale));
  const std::string top = buf;
  const int labelRight = lr.x - 2 * s;
  drawText(labelRight - int(top.size()) * advance, lr.y, top, kText, s);
  drawText(labelRight - advance, lr.y + lr.height - kGlyphHeight * s, "0", kText, s);
}

}  // namespace flotsam::cli
