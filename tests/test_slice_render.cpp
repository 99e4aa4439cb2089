// Slice renderer on an analytic field: one horizontal plane of points at z = 0, so the true distance
// on a vertical slice is simply |z| and pixel colours must follow it.
#include <gtest/gtest.h>

#include <filesystem>

#include "idmp/distance_field.hpp"
#include "idmp/io/slice_render.hpp"

using namespace idmp;

namespace {

std::shared_ptr<const FieldSnapshot> plane_field() {
  const double h = 0.02;  // the default training resolution
  const int n = 51;       // 1 m x 1 m
  Eigen::Matrix3Xd P(3, n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) P.col(i * n + j) = Eigen::Vector3d(-0.5 + h * i, -0.5 + h * j, 0.0);
  DistanceField f(FieldConfig{});
  f.insert(P);
  f.refit();
  return f.snapshot();
}

// Vertical x-z slice through the plane's middle: 80 x 60 pixels of 1 cm, z from 0 to 0.6 m.
SliceRenderOptions xz_slice() {
  SliceRenderOptions o;
  o.axis = 1;
  o.offset_m = 0.0;
  o.extent_m = {-0.4, 0.4, 0.0, 0.6};
  o.pixel_m = 0.01;
  o.arrow_step_px = 0;
  o.legend = false;
  o.axes = false;
  return o;
}

double luma(const Rgb8& c) { return 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2]; }

constexpr Rgb8 kMarginBg{40, 40, 40};  // the renderer's margin colour

// Pixels in [x0, x1) x [y0, y1) of the image that differ from the margin background.
int ink_in(const SliceImage& img, int x0, int y0, int x1, int y1) {
  int n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) n += img.at(x, y) != kMarginBg;
  return n;
}

}  // namespace

TEST(SliceRender, SizeWithAndWithoutLegend) {
  const auto f = plane_field();
  auto o = xz_slice();
  const SliceImage a = render_slice_image(*f, o);
  EXPECT_EQ(a.width, 80);
  EXPECT_EQ(a.field_width, 80);
  EXPECT_EQ(a.height, 60);
  EXPECT_EQ(a.rgb.size(), 80u * 60u * 3u);
  o.legend = true;
  const SliceImage b = render_slice_image(*f, o);
  EXPECT_EQ(b.width, 80 + SliceRenderOptions::kLegendWidth_px);
  EXPECT_EQ(b.field_width, 80);
  EXPECT_EQ(b.height, 60);
}

TEST(SliceRender, ColoursFollowDistance) {
  const auto f = plane_field();
  auto o = xz_slice();
  o.range_m = std::array<double, 2>{0.0, 0.5};
  const SliceImage img = render_slice_image(*f, o);
  // Row y has its centre at z = 0.6 - (y + 0.5) cm; column 40 is x = 0.005 m.
  const Rgb8 near = img.at(40, 58), mid = img.at(40, 35), far = img.at(40, 5);  // z = 1.5, 24.5, 54.5 cm
  EXPECT_LT(luma(near), luma(mid));
  EXPECT_LT(luma(mid), luma(far));
  // Near the surface the colour is the colormap's low end; beyond the range it saturates at the top end.
  EXPECT_EQ(far, slice_colormap(1.0));
  const Rgb8 want = slice_colormap(0.015 / 0.5);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(near[static_cast<std::size_t>(k)], want[static_cast<std::size_t>(k)], 12);
  // Same height, different x: same distance, same colour (the plane is flat).
  EXPECT_EQ(img.at(20, 35), img.at(60, 35));
  EXPECT_DOUBLE_EQ(img.range_hi_m, 0.5);
}

TEST(SliceRender, DefaultRangeIsSliceMaximum) {
  const auto f = plane_field();
  const SliceImage img = render_slice_image(*f, xz_slice());
  EXPECT_NEAR(img.range_hi_m, 0.595, 0.01);  // the top row's distance
  EXPECT_EQ(img.range_lo_m, 0.0);
}

TEST(SliceRender, ArrowsAndOverlayAreDrawn) {
  const auto f = plane_field();
  auto o = xz_slice();
  const SliceImage plain = render_slice_image(*f, o);
  o.arrow_step_px = 20;
  const SliceImage arrows = render_slice_image(*f, o);
  EXPECT_NE(plain.rgb, arrows.rgb);
  // The gradient points up (+z): the pixel just above a grid point is ink, the one just below is not.
  EXPECT_NE(arrows.at(10, 8), plain.at(10, 8));
  EXPECT_EQ(arrows.at(10, 13), plain.at(10, 13));

  SliceOverlay ov;
  ov.points_W = Eigen::Matrix3Xd(3, 2);
  ov.points_W.col(0) = Eigen::Vector3d(0.005, 0.0, 0.305);  // pixel (40, 29)
  ov.points_W.col(1) = Eigen::Vector3d(0.105, 0.5, 0.305);  // outside the slab: not drawn
  ov.slab_m = 0.01;
  o.overlays.push_back(ov);
  const SliceImage over = render_slice_image(*f, o);
  EXPECT_EQ(over.at(40, 29), ov.colour);
  EXPECT_EQ(over.at(50, 29), arrows.at(50, 29));
}

TEST(SliceRender, EmptyFieldIsGrey) {
  DistanceField f(FieldConfig{});
  f.refit();
  const SliceImage img = render_slice_image(*f.snapshot(), xz_slice());
  EXPECT_EQ(img.at(3, 3), (Rgb8{128, 128, 128}));
}

TEST(SliceRender, RejectsBadArguments) {
  const auto f = plane_field();
  auto expect_bad = [&](auto mutate) {
    auto o = xz_slice();
    mutate(o);
    EXPECT_THROW(render_slice_image(*f, o), InvalidInput);
  };
  expect_bad([](SliceRenderOptions& o) { o.axis = 3; });
  expect_bad([](SliceRenderOptions& o) { o.axis = -1; });
  expect_bad([](SliceRenderOptions& o) { o.offset_m = std::nan(""); });
  expect_bad([](SliceRenderOptions& o) { o.extent_m = {0.4, -0.4, 0.0, 0.6}; });
  expect_bad([](SliceRenderOptions& o) { o.extent_m = {-0.4, 0.4, 0.0, INFINITY}; });
  expect_bad([](SliceRenderOptions& o) { o.pixel_m = 0.0; });
  expect_bad([](SliceRenderOptions& o) { o.pixel_m = 1e-6; });  // 800k pixels a side
  expect_bad([](SliceRenderOptions& o) { o.range_m = std::array<double, 2>{0.5, 0.5}; });
  expect_bad([](SliceRenderOptions& o) { o.arrow_step_px = -1; });
  expect_bad([](SliceRenderOptions& o) {
    SliceOverlay ov;
    ov.points_W = Eigen::Matrix3Xd::Constant(3, 1, std::nan(""));
    o.overlays.push_back(ov);
  });
  const auto bad_dir = std::filesystem::temp_directory_path() / "idmp_no_such_dir" / "x" / "slice.png";
  EXPECT_THROW(write_slice_png(bad_dir.string(), *f, xz_slice()), InvalidInput);
}

TEST(SliceRender, WritesPng) {
  const auto f = plane_field();
  const auto path = std::filesystem::temp_directory_path() / "idmp_test_slice_render.png";
  auto o = SliceRenderOptions::at_height(0.1, {-0.5, 0.5, -0.5, 0.5}, 0.01);
  const SliceImage img = write_slice_png(path.string(), *f, o);
  EXPECT_EQ(img.field_height, 100);
  EXPECT_GT(img.height, img.field_height);  // axes and title by default
  EXPECT_GT(std::filesystem::file_size(path), 100u);
  std::filesystem::remove(path);
}

TEST(SliceRender, TitleNamesFramePlaneAndHeight) {
  EXPECT_EQ(slice_title(SliceRenderOptions::at_height(0.5, {-1, 1, -1, 1}, 0.01)), "W frame, z = 0.50 m, distance");
  auto o = xz_slice();
  EXPECT_EQ(slice_title(o), "W frame, y = 0.00 m, distance");
  o.axis = 0;
  o.offset_m = -0.125;
  EXPECT_EQ(slice_title(o), "W frame, x = -0.125 m, distance");
}

TEST(SliceRender, AxesAndTitleSurroundTheUnchangedField) {
  const auto f = plane_field();
  auto o = xz_slice();
  o.legend = true;
  o.arrow_step_px = 20;
  const SliceImage plain = render_slice_image(*f, o);
  o.axes = true;
  const SliceImage img = render_slice_image(*f, o);
  ASSERT_GT(img.field_x0, 0);
  ASSERT_GT(img.field_y0, 0);
  EXPECT_EQ(img.field_width, 80);
  EXPECT_EQ(img.field_height, 60);
  EXPECT_GT(img.height, img.field_y0 + img.field_height);  // a band below for the horizontal axis
  EXPECT_GE(img.width, img.field_x0 + img.field_width + SliceRenderOptions::kLegendWidth_px);
  EXPECT_EQ(img.rgb.size(), static_cast<std::size_t>(img.width) * img.height * 3);
  // Every field pixel (heat map and arrows) is where the plain render has it, shifted by the margins.
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 80; ++x) ASSERT_EQ(img.at(img.field_x0 + x, img.field_y0 + y), plain.at(x, y)) << x << "," << y;
  const int fx1 = img.field_x0 + img.field_width, fy1 = img.field_y0 + img.field_height;
  EXPECT_GT(ink_in(img, 0, 0, img.width, img.field_y0 - 1), 50);  // title and the vertical axis name
  EXPECT_GT(ink_in(img, 0, img.field_y0, img.field_x0 - 1, fy1), 20);  // vertical tick labels
  EXPECT_GT(ink_in(img, img.field_x0, fy1 + 1, fx1, img.height), 30);  // horizontal ticks, labels, name
  // Axis lines hug the field: the column left of it and the row below it are drawn over their length.
  EXPECT_EQ(ink_in(img, img.field_x0 - 1, img.field_y0, img.field_x0, fy1), img.field_height);
  EXPECT_EQ(ink_in(img, img.field_x0, fy1, fx1, fy1 + 1), img.field_width);
  // The colour bar's unit sits just above it, in the legend column (below the title's row).
  EXPECT_GT(ink_in(img, fx1, img.field_y0 - 10, fx1 + SliceRenderOptions::kLegendWidth_px, img.field_y0 - 1), 10);
}

TEST(SliceRender, TitleFollowsTheOffset) {
  const auto f = plane_field();
  auto o = xz_slice();
  o.axes = true;
  const SliceImage a = render_slice_image(*f, o);
  o.offset_m = 0.25;  // another plane: only the title band is compared
  const SliceImage b = render_slice_image(*f, o);
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.field_y0, b.field_y0);
  int differ = 0;
  for (int y = 0; y < a.field_y0; ++y)
    for (int x = 0; x < a.width; ++x) differ += a.at(x, y) != b.at(x, y);
  EXPECT_GT(differ, 5);
}

TEST(SliceRender, AnnotatedMapPixelsMatchTheField) {
  const auto f = plane_field();
  auto o = xz_slice();
  o.axes = true;
  o.legend = true;
  o.range_m = std::array<double, 2>{0.0, 0.5};
  const SliceImage img = render_slice_image(*f, o);
  // Each field pixel is the colormap of the field's own answer at that pixel's centre.
  Eigen::Matrix3Xd Q(3, 80 * 60);
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 80; ++x) Q.col(y * 80 + x) = slice_pixel_centre_W(o, x, y);
  std::vector<double> d(80 * 60);
  f->query(Q, {d, {}, {}});
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 80; ++x)
      ASSERT_EQ(img.at(img.field_x0 + x, img.field_y0 + y), slice_colormap(d[static_cast<std::size_t>(y * 80 + x)] / 0.5)) << x << "," << y;
}
