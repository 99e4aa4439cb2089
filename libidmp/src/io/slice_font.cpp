// The slice renderer's built-in 5x7 bitmap font and canvas primitives (see slice_canvas.hpp). Written
// for this project: each glyph is 7 rows of 5 bits (the low bits of a byte), the highest = leftmost pixel.
#include <algorithm>
#include <array>
#include <cmath>

#include "slice_canvas.hpp"

namespace idmp::slice_detail {
namespace {

using Glyph = std::array<std::uint8_t, kGlyphH>;

// Each glyph is 14 hex digits, its 7 rows top to bottom. The strings run in character order: digits,
// then a-m and n-z; a symbol's entry starts with the character itself. Capitals other than W X Y Z C
// use the lower-case glyph.
constexpr const char* kDigits = "0E11131519110E 040C040404040E 0E11010204081F 1F02040201110E 02060A121F0202 1F101E0101110E 0608101E11110E 1F010204080808 0E11110E11110E 0E11110F01020C";
constexpr const char* kLowerAM = "00000E010F110F 1010161911111E 00000E1010110E 01010D1311110F 00000E111F100E 0609081C080808 000F11110F010E 10101619111111 04000C0404040E 0200060202120C 10101214181412 0C04040404040E 00001A15151111";
constexpr const char* kLowerNZ = "00001619111111 00000E1111110E 001E111E101010 000F110F010101 00001619101010 00000F100E011E 08081C08080906 0000111111130D 00001111110A04 0000111115150A 0000110A040A11 0011110F01110E 00001F0204081F";
constexpr const char* kSymbols = "W1111111515150A X11110A040A1111 Y11110A04040404 Z1F01020408101F C0E11101010110E .00000000000C0C -0000001F000000 =00001F001F0000 ,000000000C0408 [0E08080808080E ]0E02020202020E (02040808080402 )08040202020408 +0004041F040400";

int hex(char c) { return c <= '9' ? c - '0' : c - 'A' + 10; }

Glyph parse(const char* p) {
  Glyph g{};
  for (int r = 0; r < kGlyphH; ++r) g[static_cast<std::size_t>(r)] = static_cast<std::uint8_t>(16 * hex(p[2 * r]) + hex(p[2 * r + 1]));
  return g;
}

// The font as a table over 7-bit characters, decoded once (thread-safe static initialisation).
struct Font {
  std::array<Glyph, 128> glyph{};
  std::array<bool, 128> present{};
  void put(char ch, const char* hex14) {
    glyph[static_cast<std::size_t>(ch)] = parse(hex14);
    present[static_cast<std::size_t>(ch)] = true;
  }
  void run(char first, const char* s) {  // glyphs of consecutive characters, 15 characters apart
    for (int i = 0; s[15 * i] != '\0'; ++i) {
      put(static_cast<char>(first + i), s + 15 * i);
      if (s[15 * i + 14] == '\0') break;
    }
  }
  Font() {
    run('0', kDigits);
    run('a', kLowerAM);
    run('n', kLowerNZ);
    for (const char* p = kSymbols; *p != '\0'; p += 16) {
      put(p[0], p + 1);
      if (p[15] == '\0') break;
    }
  }
};

const Glyph* glyph(char ch) {
  static const Font font;
  const auto i = static_cast<unsigned char>(ch);
  if (i >= 128) return nullptr;
  if (font.present[i]) return &font.glyph[i];
  if (ch >= 'A' && ch <= 'Z') return &font.glyph[static_cast<std::size_t>(ch - 'A' + 'a')];
  return nullptr;
}

}  // namespace

void Canvas::set(int x, int y, const Rgb8& c) {
  if (x < 0 || y < 0 || x >= w || y >= h) return;
  std::copy(c.begin(), c.end(), px(x, y));
}

void Canvas::line(double x0, double y0, double x1, double y1, const Rgb8& c) {
  const int n = static_cast<int>(std::ceil(std::max(std::abs(x1 - x0), std::abs(y1 - y0)))) + 1;
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    set(static_cast<int>(std::lround(x0 + t * (x1 - x0))), static_cast<int>(std::lround(y0 + t * (y1 - y0))), c);
  }
}

void Canvas::fill(int x0, int y0, int x1, int y1, const Rgb8& c) {
  for (int y = std::max(0, y0); y < std::min(h, y1); ++y)
    for (int x = std::max(0, x0); x < std::min(w, x1); ++x) set(x, y, c);
}

int text_width_px(const std::string& s, int scale) {
  return s.empty() ? 0 : scale * (kAdvance * static_cast<int>(s.size()) - (kAdvance - kGlyphW));
}

bool has_glyph(char ch) { return glyph(ch) != nullptr; }

void draw_text(Canvas& c, int x, int y, const std::string& s, const Rgb8& colour, int scale) {
  for (char ch : s) {
    if (const Glyph* g = glyph(ch))
      for (int r = 0; r < kGlyphH; ++r)
        for (int b = 0; b < kGlyphW; ++b)
          if (((*g)[static_cast<std::size_t>(r)] >> (kGlyphW - 1 - b)) & 1) c.fill(x + b * scale, y + r * scale, x + (b + 1) * scale, y + (r + 1) * scale, colour);
    x += kAdvance * scale;
  }
}

}  // namespace idmp::slice_detail
