#pragma once
// Private to flotsam::scene: the preview frames' font (bitmap_font.cpp), so
// that text needs no font package.

#include <cstdint>

namespace flotsam::cli {

/// Glyph size in font pixels; a character advances kGlyphWidth + 1.
inline constexpr int kGlyphWidth = 5;
inline constexpr int kGlyphHeight = 7;

/// The kGlyphHeight rows of `c`'s glyph, top first, bit 4 the leftmost
/// pixel; '?' for a character outside printable ASCII.
[[nodiscard]] const std::uint8_t* glyphRows(char c);

}  // namespace flotsam::cli
