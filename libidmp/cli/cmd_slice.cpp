// `idmp slice`: the distance on an axis-aligned plane as a heat map with iso-lines and gradient arrows,
// the picture used to eyeball a field (smooth growth away from surfaces, arrows pointing away).
#include <idmp/io/map_file.hpp>
#include <idmp/io/png.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>

#include "cli_args.hpp"
#include "commands.hpp"

namespace idmp::cli {

namespace {

// In-plane axes (u right, v up in the image) for a plane normal to `axis`.
std::array<int, 2> plane_axes(int axis) { return axis == 0 ? std::array{1, 2} : axis == 1 ? std::array{0, 2} : std::array{0, 1}; }

// Dark blue -> teal -> yellow -> near white: monotone in brightness, so grey-scale prints still read.
std::array<std::uint8_t, 3> heat(double t) {
  static constexpr double stops[5][3] = {{25, 25, 70}, {35, 105, 190}, {50, 190, 150}, {235, 215, 60}, {255, 250, 235}};
  t = std::clamp(t, 0.0, 1.0) * 4.0;
  const int i = std::min(3, static_cast<int>(t));
  const double f = t - i;
  std::array<std::uint8_t, 3> c{};
  for (int k = 0; k < 3; ++k) c[static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(stops[i][k] + f * (stops[i + 1][k] - stops[i][k]));
  return c;
}

struct Canvas {
  int w, h;
  std::vector<std::uint8_t> rgb;
  void set(int x, int y, std::array<std::uint8_t, 3> c) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    std::copy(c.begin(), c.end(), rgb.begin() + 3 * (static_cast<std::ptrdiff_t>(y) * w + x));
  }
  void line(double x0, double y0, double x1, double y1, std::array<std::uint8_t, 3> c) {
    const int n = static_cast<int>(std::ceil(std::max(std::abs(x1 - x0), std::abs(y1 - y0)))) + 1;
    for (int i = 0; i <= n; ++i) {
      const double t = static_cast<double>(i) / n;
      set(static_cast<int>(std::lround(x0 + t * (x1 - x0))), static_cast<int>(std::lround(y0 + t * (y1 - y0))), c);
    }
  }
};

}  // namespace

SliceSpec parse_slice_spec(const std::string& s, const std::string& what) {
  SliceSpec spec;
  const auto v = s.size() > 2 && s[1] == '=' ? to_double(s.substr(2)) : std::nullopt;
  if (!v || (s[0] != 'x' && s[0] != 'y' && s[0] != 'z'))
    throw InvalidInput(what + ": expected z=H, x=X or y=Y (metres), got '" + s + "'");
  spec.axis = s[0] - 'x';
  spec.offset_m = *v;
  return spec;
}

std::string render_slice(const FieldSnapshot& field, const Eigen::Matrix3Xd& P, const SliceSpec& spec,
                         const std::string& png_path) {
  const auto [ua, va] = plane_axes(spec.axis);
  std::vector<double> ext;
  if (spec.extent_m) {
    ext = *spec.extent_m;
  } else {
    if (P.cols() == 0) throw InvalidInput("slice '" + png_path + "': the map is empty; give --extent");
    const double pad = 0.1 * std::max(P.row(ua).maxCoeff() - P.row(ua).minCoeff(), P.row(va).maxCoeff() - P.row(va).minCoeff()) + 0.1;
    ext = {P.row(ua).minCoeff() - pad, P.row(ua).maxCoeff() + pad, P.row(va).minCoeff() - pad, P.row(va).maxCoeff() + pad};
  }
  if (ext.size() != 4 || !(ext[1] > ext[0]) || !(ext[3] > ext[2]))
    throw InvalidInput("slice '" + png_path + "': --extent must be umin,umax,vmin,vmax with umin < umax, vmin < vmax");
  const double res = spec.res_m.value_or(std::max(ext[1] - ext[0], ext[3] - ext[2]) / 800.0);
  const double wd = std::ceil((ext[1] - ext[0]) / res), hd = std::ceil((ext[3] - ext[2]) / res);
  if (!(res > 0) || wd > 8192 || hd > 8192)
    throw InvalidInput("slice '" + png_path + "': --res gives an image over 8192 pixels a side");
  Canvas c{std::max(1, static_cast<int>(wd)), std::max(1, static_cast<int>(hd)), {}};
  c.rgb.assign(static_cast<std::size_t>(c.w) * c.h * 3, 0);

  // One batch query for every pixel centre (row 0 = top = largest v).
  Eigen::Matrix3Xd Q(3, static_cast<Eigen::Index>(c.w) * c.h);
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < c.w; ++x) {
      auto q = Q.col(static_cast<Eigen::Index>(y) * c.w + x);
      q[spec.axis] = spec.offset_m;
      q[ua] = ext[0] + (x + 0.5) * res;
      q[va] = ext[3] - (y + 0.5) * res;
    }
  std::vector<double> d, g, var;
  answer_queries(field, Q, d, g, var);
  double dmax = 0.0;
  for (double x : d)
    if (std::isfinite(x)) dmax = std::max(dmax, x);
  const double iso = dmax > 2.0 ? 0.5 : 0.1;  // iso-line spacing, metres
  for (int y = 0; y < c.h; ++y)
    for (int x = 0; x < c.w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * c.w + x;
      if (!std::isfinite(d[i])) {
        c.set(x, y, {128, 128, 128});
        continue;
      }
      auto col = heat(dmax > 0 ? d[i] / dmax : 0.0);
      // Darken pixels where the iso-level changes from the left or upper neighbour.
      const bool edge = (x > 0 && std::floor(d[i] / iso) != std::floor(d[i - 1] / iso)) ||
                        (y > 0 && std::floor(d[i] / iso) != std::floor(d[i - static_cast<std::size_t>(c.w)] / iso));
      if (edge)
        for (auto& ch : col) ch = static_cast<std::uint8_t>(ch / 2);
      if (d[i] < 0.5 * field.config().resolution_m) col = {200, 20, 20};  // the surface itself
      c.set(x, y, col);
    }
  // Gradient arrows, projected onto the plane, on a 24-pixel grid.
  const int step = 24;
  for (int y = step / 2; y < c.h; y += step)
    for (int x = step / 2; x < c.w; x += step) {
      const std::size_t i = static_cast<std::size_t>(y) * c.w + x;
      if (!std::isfinite(d[i])) continue;
      const double gu = g[3 * i + static_cast<std::size_t>(ua)], gv = -g[3 * i + static_cast<std::size_t>(va)];
      const double len = 0.7 * step * std::min(1.0, std::hypot(gu, gv));
      const double n = std::hypot(gu, gv);
      if (n < 1e-6) continue;
      const double ex = x + len * gu / n, ey = y + len * gv / n;
      c.line(x, y, ex, ey, {15, 15, 15});
      for (double s : {2.6, -2.6}) {  // arrow head: two strokes back from the tip, about +-30 degrees
        const double a = std::atan2(gv, gu) + M_PI + s * 0.2;
        c.line(ex, ey, ex + 5.0 * std::cos(a), ey + 5.0 * std::sin(a), {15, 15, 15});
      }
    }
  write_rgb_png(png_path, c.w, c.h, c.rgb);
  return std::to_string(c.w) + "x" + std::to_string(c.h);
}

}  // namespace idmp::cli

int run_slice_command(const std::vector<std::string>& args) {
  using namespace idmp::cli;
  const ParsedArgs a(args, "idmp slice",
                     {{"out"}, {"z"}, {"axis"}, {"offset"}, {"extent"}, {"res"}, {"threads"}}, {"MAPFILE"});
  if (a.help()) {
    std::cout << "usage: idmp slice MAPFILE --out F.png (--z H | --axis x|y|z --offset M)\n"
                 "  [--extent umin,umax,vmin,vmax] [--res M] [--threads N]\n"
                 "  (u, v) are (x, y) for a z plane, (y, z) for an x plane, (x, z) for a y plane\n";
    return 0;
  }
  const std::string out = a.require("out");
  SliceSpec spec;
  if (a.has("z")) {
    if (a.has("axis") || a.has("offset")) a.fail("give either --z H or --axis A --offset M, not both");
    spec.offset_m = *a.get_double("z");
  } else {
    const std::string axis = a.require("axis");
    if (axis != "x" && axis != "y" && axis != "z") a.fail("--axis: expected x, y or z, got '" + axis + "'");
    spec.axis = axis[0] - 'x';
    if (!a.has("offset")) a.fail("--offset is required with --axis");
    spec.offset_m = *a.get_double("offset");
  }
  spec.extent_m = a.get_doubles("extent", 4);
  spec.res_m = a.get_double("res");
  if (spec.res_m && !(*spec.res_m > 0)) a.fail("--res: must be positive");
  const auto threads = limit_threads(a.get_int("threads", 1, 4096));
  const idmp::LoadedMap map = idmp::load_map(a.positional(0));
  const auto field = snapshot_from_map(map);
  const std::string size = render_slice(*field, map.points_W, spec, out);
  std::cerr << "idmp slice: wrote " << out << " (" << size << ")\n";
  return 0;
}
