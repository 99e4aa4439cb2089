#pragma once
// Private drawing helpers of the slice renderer: an RGB canvas with clipped pixel writes, lines, and a
// small built-in 5x7 bitmap font (digits, lower-case letters, a few capitals, . - = , [ ] ( ) +) so
// the PNGs carry their own labels without a font library. Plain value types: no shared state.
#include <idmp/io/slice_render.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace idmp::slice_detail {

inline constexpr int kGlyphW = 5, kGlyphH = 7, kAdvance = 6;  // glyph cell and pen advance (px, scale 1)
inline constexpr Rgb8 kMarginBg{40, 40, 40}, kMarginFg{235, 235, 235};  // legend and axes bands

struct Canvas {
  int w, h;
  std::vector<std::uint8_t> rgb;
  std::uint8_t* px(int x, int y) { return rgb.data() + 3 * (static_cast<std::size_t>(y) * w + x); }
  /// Writes outside the canvas are dropped, so callers may draw near edges without clamping.
  void set(int x, int y, const Rgb8& c);
  void line(double x0, double y0, double x1, double y1, const Rgb8& c);
  /// Fills [x0, x1) x [y0, y1) (clipped).
  void fill(int x0, int y0, int x1, int y1, const Rgb8& c);
};

/// Width in pixels of `s` drawn at `scale` (kAdvance per character, without the trailing gap).
int text_width_px(const std::string& s, int scale = 1);
/// Draws `s` with its top-left corner at (x, y). Characters without a glyph advance as spaces.
void draw_text(Canvas& c, int x, int y, const std::string& s, const Rgb8& colour, int scale = 1);
/// True when the font has a glyph for `ch` (capitals without their own glyph use the lower-case one).
bool has_glyph(char ch);

/// Title band, axes with metre ticks and the colour bar with its unit (slice_axes.cpp).
struct Layout {
  int x0 = 0, y0 = 0;  ///< field origin in the image
  int fw = 0, fh = 0;  ///< field size
  int w = 0, h = 0;    ///< image size
};
Layout slice_layout(const SliceRenderOptions& o, int fw, int fh);
void draw_axes(Canvas& c, const Layout& l, const SliceRenderOptions& o);
void draw_legend(Canvas& c, const Layout& l, bool axes, double lo, double hi);

}  // namespace idmp::slice_detail
