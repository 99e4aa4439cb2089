#pragma once
// Slice pictures of a distance field (the IDMP paper's Figs. 1-2): the distance on an axis-aligned plane
// as a perceptual heat map, gradient arrows on a coarser grid, optional point overlays (ground-truth
// surfaces, training points near the plane), a colour bar with its unit (m) and, by default, a title
// (frame, plane, height) and axes with tick labels in metres around the field. Free functions, no shared
// state: safe to call concurrently (the field query itself runs in parallel on TBB).
#include <idmp/field_snapshot.hpp>
#include <idmp/types.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace idmp {

using Rgb8 = std::array<std::uint8_t, 3>;

/// Points drawn over the heat map: those within slab_m of the plane, as (2 radius_px + 1)^2 dots.
struct SliceOverlay {
  Eigen::Matrix3Xd points_W;
  double slab_m = 0.01;
  Rgb8 colour{255, 40, 200};  ///< magenta: absent from the colormap, so it reads on any background
  int radius_px = 0;
};

/// What to draw. The plane is normal to `axis` (0 x, 1 y, 2 z) at `offset_m`; its in-plane axes (u to the
/// right, v up in the image) are (x, y) for a z plane, (x, z) for a y plane and (y, z) for an x plane.
struct SliceRenderOptions {
  int axis = 2;
  double offset_m = 0.0;
  std::array<double, 4> extent_m{-1.0, 1.0, -1.0, 1.0};  ///< umin, umax, vmin, vmax
  double pixel_m = 0.01;                                 ///< edge of one pixel; width = ceil((umax-umin)/pixel_m)
  /// Distance mapped to the colormap's ends; default [0, largest finite distance on the slice].
  std::optional<std::array<double, 2>> range_m;
  int arrow_step_px = 20;  ///< gradient arrow grid spacing; 0 = no arrows
  bool legend = true;      ///< adds kLegendWidth_px columns right of the field: colour bar, range labels, unit
  /// Adds a title band above the field (slice_title) and axes with metre tick labels left of and below
  /// it; the field's pixels then start at (SliceImage::field_x0, field_y0) and are otherwise unchanged.
  bool axes = true;
  std::vector<SliceOverlay> overlays;

  static constexpr int kLegendWidth_px = 56;
  static constexpr int kMaxSide_px = 8192;

  /// Plane z = height_m (the common case: a horizontal cut through the scene).
  static SliceRenderOptions at_height(double height_m, const std::array<double, 4>& extent_xy_m, double pixel_m);
  /// Throws InvalidInput naming the first bad field (axis, non-finite or empty extent, pixel size, size
  /// over kMaxSide_px, empty or non-finite range, negative arrow step / slab / radius, non-finite points).
  void validate() const;
};

/// A rendered slice: rgb is width * height * 3 bytes, row-major. Field pixel (x, y) of
/// slice_pixel_centre_W is image pixel (field_x0 + x, field_y0 + y); field row 0 is at v = vmax.
/// Without axes the field starts at (0, 0) and height = field_height.
struct SliceImage {
  int width = 0, height = 0;  ///< whole image: field + legend (+ axes and title margins)
  int field_width = 0;        ///< columns showing the field
  double range_lo_m = 0, range_hi_m = 0;  ///< distances at the colormap's ends
  std::vector<std::uint8_t> rgb;
  int field_x0 = 0, field_y0 = 0;  ///< top-left pixel of the field in the image
  int field_height = 0;            ///< rows showing the field
  Rgb8 at(int x, int y) const;
};

/// The title drawn above an annotated slice: frame, plane and quantity, e.g.
/// "W frame, z = 0.50 m, distance" (the offset with the fewest of 2..6 decimals that is exact).
std::string slice_title(const SliceRenderOptions& opt);

/// World point of the centre of pixel (x, y) on the plane (x, y may be fractional).
Eigen::Vector3d slice_pixel_centre_W(const SliceRenderOptions& opt, double x, double y);

/// Perceptual (viridis-like) colormap, t in [0, 1] (clamped): dark blue-violet -> green -> yellow,
/// monotone in lightness so near/far also read in grey-scale prints.
Rgb8 slice_colormap(double t);

/// Renders the slice (one batch query of every pixel centre: distance + gradient). Pixels whose distance
/// is not finite (empty map) are grey. Throws InvalidInput on bad options.
SliceImage render_slice_image(const FieldSnapshot& field, const SliceRenderOptions& opt);

/// render_slice_image + write_rgb_png (atomic). Throws InvalidInput on bad options or an unwritable path.
SliceImage write_slice_png(const std::string& path, const FieldSnapshot& field, const SliceRenderOptions& opt);

}  // namespace idmp
