// Slice renderer: heat map + gradient arrows + overlays, then legend and axes (slice_axes.cpp) around
// them; see idmp/io/slice_render.hpp.
#include <idmp/io/png.hpp>
#include <idmp/io/slice_render.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "slice_canvas.hpp"

namespace idmp {
namespace {

using slice_detail::Canvas;

// In-plane axes (u right, v up) of the plane normal to `axis`, right-handed where possible.
std::array<int, 2> plane_axes(int axis) {
  return axis == 0 ? std::array{1, 2} : axis == 1 ? std::array{0, 2} : std::array{0, 1};
}

// Image size from extent and pixel edge. The epsilon keeps 2.0 / 0.01 at 200 columns, not 201.
int side_px(double lo, double hi, double pixel_m) { return std::max(1, static_cast<int>(std::ceil((hi - lo) / pixel_m - 1e-9))); }

// Black on light backgrounds, white on dark ones (Rec. 601 luma), so arrows stay visible everywhere.
Rgb8 ink_for(const std::uint8_t* bg) {
  return 0.299 * bg[0] + 0.587 * bg[1] + 0.114 * bg[2] > 128 ? Rgb8{10, 10, 10} : Rgb8{245, 245, 245};
}

void draw_arrows(Canvas& c, int fw, const std::vector<double>& d, const std::vector<double>& g, int step,
                 std::array<int, 2> uv) {
  for (int y = step / 2; y < c.h; y += step)
    for (int x = step / 2; x < fw; x += step) {
      const std::size_t i = static_cast<std::size_t>(y) * fw + x;
      if (!std::isfinite(d[i])) continue;
      // Image y grows downwards while v grows upwards.
      const double gu = g[3 * i + static_cast<std::size_t>(uv[0])], gv = -g[3 * i + static_cast<std::size_t>(uv[1])];
      const double n = std::hypot(gu, gv);
      if (!(n > 1e-6)) continue;
      // Length follows the in-plane part of |grad d| (~1), so out-of-plane gradients show as short arrows.
      const double len = 0.8 * step * std::min(1.0, n);
      const double ex = x + len * gu / n, ey = y + len * gv / n;
      const Rgb8 ink = ink_for(c.px(x, y));
      c.line(x, y, ex, ey, ink);
      const double head = std::max(2.0, 0.25 * step), a0 = std::atan2(gv, gu) + std::numbers::pi;
      for (double s : {0.45, -0.45}) c.line(ex, ey, ex + head * std::cos(a0 + s), ey + head * std::sin(a0 + s), ink);
    }
}

void draw_overlay(Canvas& c, int fw, const SliceRenderOptions& o, const SliceOverlay& ov) {
  const auto uv = plane_axes(o.axis);
  for (Eigen::Index j = 0; j < ov.points_W.cols(); ++j) {
    const auto p = ov.points_W.col(j);
    if (!(std::abs(p[o.axis] - o.offset_m) <= ov.slab_m)) continue;
    const long x = std::lround((p[uv[0]] - o.extent_m[0]) / o.pixel_m - 0.5);
    const long y = std::lround((o.extent_m[3] - p[uv[1]]) / o.pixel_m - 0.5);
    for (long dy = -ov.radius_px; dy <= ov.radius_px; ++dy)
      for (long dx = -ov.radius_px; dx <= ov.radius_px; ++dx)
        if (x + dx >= 0 && x + dx < fw) c.set(static_cast<int>(x + dx), static_cast<int>(y + dy), ov.colour);
  }
}

}  // namespace

Rgb8 SliceImage::at(int x, int y) const {
  const auto* p = rgb.data() + 3 * (static_cast<std::size_t>(y) * width + x);
  return {p[0], p[1], p[2]};
}

SliceRenderOptions SliceRenderOptions::at_height(double height_m, const std::array<double, 4>& extent_xy_m, double pixel_m) {
  SliceRenderOptions o;
  o.axis = 2;
  o.offset_m = height_m;
  o.extent_m = extent_xy_m;
  o.pixel_m = pixel_m;
  return o;
}

void SliceRenderOptions::validate() const {
  auto bad = [](const std::string& m) { throw InvalidInput("slice render: " + m); };
  if (axis < 0 || axis > 2) bad("axis must be 0 (x), 1 (y) or 2 (z), got " + std::to_string(axis));
  if (!std::isfinite(offset_m)) bad("offset_m is not finite");
  for (double e : extent_m)
    if (!std::isfinite(e)) bad("extent_m has a non-finite value");
  if (!(extent_m[1] > extent_m[0]) || !(extent_m[3] > extent_m[2])) bad("extent_m must be umin < umax, vmin < vmax");
  if (!(pixel_m > 0) || !std::isfinite(pixel_m)) bad("pixel_m must be positive and finite");
  if ((extent_m[1] - extent_m[0]) / pixel_m > kMaxSide_px || (extent_m[3] - extent_m[2]) / pixel_m > kMaxSide_px)
    bad("extent_m / pixel_m gives more than " + std::to_string(kMaxSide_px) + " pixels a side");
  if (range_m && (!std::isfinite((*range_m)[0]) || !std::isfinite((*range_m)[1]) || !((*range_m)[1] > (*range_m)[0])))
    bad("range_m must be finite with lo < hi");
  if (arrow_step_px < 0) bad("arrow_step_px must be >= 0");
  for (std::size_t k = 0; k < overlays.size(); ++k) {
    const auto& ov = overlays[k];
    if (!(ov.slab_m >= 0)) bad("overlays[" + std::to_string(k) + "].slab_m must be >= 0");
    if (ov.radius_px < 0 || ov.radius_px > 64) bad("overlays[" + std::to_string(k) + "].radius_px must be in 0..64");
    require_finite(ov.points_W, ("slice overlays[" + std::to_string(k) + "].points_W").c_str());
  }
}

Eigen::Vector3d slice_pixel_centre_W(const SliceRenderOptions& o, double x, double y) {
  const auto uv = plane_axes(o.axis);
  Eigen::Vector3d q;
  q[o.axis] = o.offset_m;
  q[uv[0]] = o.extent_m[0] + (x + 0.5) * o.pixel_m;
  q[uv[1]] = o.extent_m[3] - (y + 0.5) * o.pixel_m;
  return q;
}

Rgb8 slice_colormap(double t) {
  // Nine stops approximating viridis (perceptually uniform, colour-blind safe).
  static constexpr double stops[9][3] = {{68, 1, 84},    {71, 44, 122},  {59, 81, 139},   {44, 113, 142}, {33, 144, 141},
                                         {39, 173, 129}, {92, 200, 99},  {170, 220, 50},  {253, 231, 37}};
  t = std::isfinite(t) ? std::clamp(t, 0.0, 1.0) * 8.0 : 0.0;
  const int i = std::min(7, static_cast<int>(t));
  const double f = t - i;
  Rgb8 c{};
  for (int k = 0; k < 3; ++k)
    c[static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(std::lround(stops[i][k] + f * (stops[i + 1][k] - stops[i][k])));
  return c;
}

SliceImage render_slice_image(const FieldSnapshot& field, const SliceRenderOptions& o) {
  o.validate();
  const int fw = side_px(o.extent_m[0], o.extent_m[1], o.pixel_m), h = side_px(o.extent_m[2], o.extent_m[3], o.pixel_m);
  Canvas c{fw, h, {}};
  c.rgb.assign(static_cast<std::size_t>(c.w) * h * 3, 0);

  // One batch query for every pixel centre of the field area.
  const auto n = static_cast<std::size_t>(fw) * h;
  Eigen::Matrix3Xd Q(3, static_cast<Eigen::Index>(n));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < fw; ++x) Q.col(static_cast<Eigen::Index>(y) * fw + x) = slice_pixel_centre_W(o, x, y);
  std::vector<double> d(n), g(3 * n);
  field.query(Q, {d, g, {}});

  double lo = 0.0, hi = 0.0;
  if (o.range_m) {
    lo = (*o.range_m)[0];
    hi = (*o.range_m)[1];
  } else {
    for (double v : d)
      if (std::isfinite(v)) hi = std::max(hi, v);
    if (!(hi > lo)) hi = lo + 1.0;  // empty map or all-zero slice: any range shows it uniformly
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < fw; ++x) {
      const double v = d[static_cast<std::size_t>(y) * fw + x];
      c.set(x, y, std::isfinite(v) ? slice_colormap((v - lo) / (hi - lo)) : Rgb8{128, 128, 128});
    }
  if (o.arrow_step_px > 0) draw_arrows(c, fw, d, g, o.arrow_step_px, plane_axes(o.axis));
  for (const auto& ov : o.overlays) draw_overlay(c, fw, o, ov);
  SliceImage img;
  img.field_width = fw;
  img.field_height = h;
  img.range_lo_m = lo;
  img.range_hi_m = hi;
  if (!o.legend && !o.axes) {
    img.width = fw;
    img.height = h;
    img.rgb = std::move(c.rgb);
    return img;
  }
  // The field is drawn on its own canvas first so arrows and overlays clip at its border, and the
  // margins never change a field pixel.
  const slice_detail::Layout l = slice_detail::slice_layout(o, fw, h);
  Canvas out{l.w, l.h, {}};
  out.rgb.resize(static_cast<std::size_t>(l.w) * l.h * 3);
  out.fill(0, 0, l.w, l.h, slice_detail::kMarginBg);
  for (int y = 0; y < h; ++y) std::copy_n(c.px(0, y), 3 * static_cast<std::size_t>(fw), out.px(l.x0, l.y0 + y));
  if (o.legend) slice_detail::draw_legend(out, l, o.axes, lo, hi);
  if (o.axes) slice_detail::draw_axes(out, l, o);
  img.width = l.w;
  img.height = l.h;
  img.field_x0 = l.x0;
  img.field_y0 = l.y0;
  img.rgb = std::move(out.rgb);
  return img;
}

SliceImage write_slice_png(const std::string& path, const FieldSnapshot& field, const SliceRenderOptions& opt) {
  SliceImage img = render_slice_image(field, opt);
  write_rgb_png(path, img.width, img.height, img.rgb);
  return img;
}

}  // namespace idmp
