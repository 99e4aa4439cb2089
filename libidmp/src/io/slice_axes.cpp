// Annotation of slice pictures: title band (frame, plane, height, quantity), axes with tick labels in
// metres below and left of the field, and the colour bar with its unit. Everything is drawn outside the
// field's pixels, so the heat map itself is the same with and without annotation.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "slice_canvas.hpp"

namespace idmp {
namespace slice_detail {
namespace {

constexpr int kTopBand_px = 24;     // title row at y = 3, vertical axis name at y = 14
constexpr int kBottomBand_px = 26;  // ticks, their labels, then the horizontal axis name
constexpr int kTick_px = 4;

std::array<int, 2> in_plane(int axis) { return axis == 0 ? std::array{1, 2} : axis == 1 ? std::array{0, 2} : std::array{0, 1}; }

struct Tick {
  double value_m;
  std::string label;
};

// Ticks at multiples of a 1-2-5 step, about `target` of them (at least two where the span allows).
std::vector<Tick> ticks(double lo, double hi, int target) {
  const double raw = (hi - lo) / std::max(1, target), p = std::pow(10.0, std::floor(std::log10(raw)));
  static constexpr double mant[] = {0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0};
  int k = 3;
  while (k < 6 && mant[k] * p < raw) ++k;
  std::vector<Tick> out;
  for (; k >= 0; --k) {
    const double step = mant[k] * p;
    const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
    out.clear();
    for (double i = std::ceil(lo / step - 1e-9); i * step <= hi + 1e-9 * step; i += 1.0) {
      const double v = std::abs(i) < 0.5 ? 0.0 : i * step;  // never print "-0.0"
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
      out.push_back({v, buf});
    }
    if (out.size() >= 2) break;
  }
  return out;
}

int column_of(const SliceRenderOptions& o, const Layout& l, double u_m) {
  const long x = std::lround((u_m - o.extent_m[0]) / o.pixel_m - 0.5);
  return l.x0 + static_cast<int>(std::clamp(x, 0L, static_cast<long>(l.fw - 1)));
}
int row_of(const SliceRenderOptions& o, const Layout& l, double v_m) {
  const long y = std::lround((o.extent_m[3] - v_m) / o.pixel_m - 0.5);
  return l.y0 + static_cast<int>(std::clamp(y, 0L, static_cast<long>(l.fh - 1)));
}

std::vector<Tick> u_ticks(const SliceRenderOptions& o, int fw) { return ticks(o.extent_m[0], o.extent_m[1], std::clamp(fw / 70, 2, 8)); }
std::vector<Tick> v_ticks(const SliceRenderOptions& o, int fh) { return ticks(o.extent_m[2], o.extent_m[3], std::clamp(fh / 50, 2, 8)); }
std::string axis_name(int a) { return std::string(1, "xyz"[a]) + " [m]"; }

}  // namespace

Layout slice_layout(const SliceRenderOptions& o, int fw, int fh) {
  Layout l{0, 0, fw, fh, fw, fh};
  const int legend_w = o.legend ? SliceRenderOptions::kLegendWidth_px : 0;
  if (!o.axes) {
    l.w = fw + legend_w;
    return l;
  }
  int label_w = 0;  // the vertical axis name sits in the top band, so only tick labels set the margin
  for (const Tick& t : v_ticks(o, fh)) label_w = std::max(label_w, text_width_px(t.label));
  l.x0 = label_w + kTick_px + 8;
  l.y0 = kTopBand_px;
  const auto u = u_ticks(o, fw);
  const int right_pad = u.empty() ? 2 : text_width_px(u.back().label) / 2 + 2;
  l.w = std::max({l.x0 + fw + std::max(legend_w, right_pad), l.x0 + text_width_px(slice_title(o)) + 4});
  l.h = l.y0 + fh + kBottomBand_px;
  return l;
}

void draw_axes(Canvas& c, const Layout& l, const SliceRenderOptions& o) {
  const auto uv = in_plane(o.axis);
  const Rgb8 fg = kMarginFg;
  draw_text(c, l.x0, 3, slice_title(o), fg);
  draw_text(c, 2, 14, axis_name(uv[1]), fg);
  // Axis lines one pixel outside the field, ticks pointing away from it.
  c.line(l.x0 - 1, l.y0 - 1, l.x0 - 1, l.y0 + l.fh, fg);
  c.line(l.x0 - 1, l.y0 + l.fh, l.x0 + l.fw, l.y0 + l.fh, fg);
  for (const Tick& t : u_ticks(o, l.fw)) {
    const int x = column_of(o, l, t.value_m), yb = l.y0 + l.fh + 1;
    c.line(x, yb, x, yb + kTick_px - 1, fg);
    draw_text(c, x - text_width_px(t.label) / 2, yb + kTick_px + 1, t.label, fg);
  }
  for (const Tick& t : v_ticks(o, l.fh)) {
    const int y = row_of(o, l, t.value_m), xr = l.x0 - 2;
    c.line(xr - kTick_px + 1, y, xr, y, fg);
    draw_text(c, xr - kTick_px - 1 - text_width_px(t.label), std::clamp(y - kGlyphH / 2, 0, c.h - kGlyphH), t.label, fg);
  }
  const std::string u_name = axis_name(uv[0]);
  draw_text(c, l.x0 + l.fw - text_width_px(u_name), l.y0 + l.fh + kTick_px + kGlyphH + 5, u_name, fg);
}

void draw_legend(Canvas& c, const Layout& l, bool axes, double lo, double hi) {
  const int lx = l.x0 + l.fw;
  c.fill(lx, 0, lx + SliceRenderOptions::kLegendWidth_px, c.h, kMarginBg);
  // With axes the bar spans the field's rows; alone it keeps a little room above for its unit.
  const int top = axes ? l.y0 : kGlyphH + 3, bottom = axes ? l.y0 + l.fh - 1 : c.h - 9, x0 = lx + 5, x1 = x0 + 10;
  if (bottom <= top) return;
  for (int y = top; y <= bottom; ++y) c.fill(x0, y, x1, y + 1, slice_colormap(static_cast<double>(bottom - y) / (bottom - top)));
  draw_text(c, x0, top - kGlyphH - 2, "[m]", kMarginFg);
  auto label = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, std::abs(v) >= 10 ? "%.1f" : "%.2f", v);
    return std::string(buf);
  };
  auto tick = [&](int y, double v) {
    c.line(x1, y, x1 + 1, y, kMarginFg);  // short, with a gap, so it never reads as a minus sign
    draw_text(c, x1 + 5, std::clamp(y - kGlyphH / 2, 0, c.h - kGlyphH), label(v), kMarginFg);
  };
  tick(top, hi);
  tick(bottom, lo);
  if (bottom - top > 6 * kGlyphH) tick((top + bottom) / 2, 0.5 * (lo + hi));
}

}  // namespace slice_detail

std::string slice_title(const SliceRenderOptions& o) {
  // Shortest of 2..6 decimals that gives the offset back (0.5 -> "0.50", 0.125 -> "0.125").
  char buf[48];
  for (int p = 2; p <= 6; ++p) {
    std::snprintf(buf, sizeof buf, "%.*f", p, o.offset_m);
    if (std::abs(std::strtod(buf, nullptr) - o.offset_m) <= 1e-9 * std::max(1.0, std::abs(o.offset_m))) break;
  }
  return std::string("W frame, ") + "xyz"[std::clamp(o.axis, 0, 2)] + " = " + buf + " m, distance";
}

}  // namespace idmp
