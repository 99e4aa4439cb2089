// `idmp slice`: the distance on an axis-aligned plane as a heat map with gradient arrows,
// the picture used to eyeball a field (smooth growth away from surfaces, arrows pointing away).
#include <idmp/io/map_file.hpp>
#include <idmp/io/slice_render.hpp>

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
  // The drawing itself is io/slice_render's (heat map, gradient arrows, legend, training points near
  // the plane); this command only chooses the plane, the extent and the pixel size.
  SliceRenderOptions opt;
  opt.axis = spec.axis;
  opt.offset_m = spec.offset_m;
  opt.extent_m = {ext[0], ext[1], ext[2], ext[3]};
  opt.pixel_m = res;
  opt.arrow_step_px = 24;
  if (P.cols() > 0) opt.overlays.push_back({P, 0.5 * field.config().resolution_m});
  const SliceImage img = write_slice_png(png_path, field, opt);
  return std::to_string(img.width) + "x" + std::to_string(img.height);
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
  const auto field = idmp::map_snapshot(map);
  const std::string size = render_slice(*field, map.points_W, spec, out);
  std::cerr << "idmp slice: wrote " << out << " (" << size << ")\n";
  return 0;
}
