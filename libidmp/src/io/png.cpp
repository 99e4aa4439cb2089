// PNG codec on libpng. libpng reports errors by longjmp; C++ exceptions must not unwind through its C
// frames, so each libpng session runs in a function whose only locals are trivially destructible.
// Buffers live in a caller-owned Session struct, the FILE* and png structs are released by the caller
// after the jump, and the error text is copied into the session before jumping.
#include <idmp/io/png.hpp>

#include <png.h>

#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>

#include "atomic_write.hpp"

namespace idmp {
namespace {

// Dimensions beyond the shared limits (png.hpp) are treated as corrupt headers rather than an
// invitation to allocate GBs.
constexpr auto kMaxPngSide = static_cast<png_uint_32>(kMaxImageSide);

struct Session {
  std::jmp_buf jump;
  char error[256] = {0};
  png_uint_32 width = 0, height = 0;
  int bit_depth = 0, color_type = 0, channels = 0, passes = 1;
  std::size_t stride = 0;          // bytes per decoded row
  png_structp png = nullptr;       // a read session between its two phases; released by ReadStructs
  png_infop info = nullptr;
  std::vector<png_byte> pixels;    // to-be-encoded rows, or decoded rows: one row, all for interlaced files
  std::vector<png_bytep> rows;
};

struct ReadStructs {  // releases a read session however its phases ended (outside any setjmp frame)
  Session& s;
  ~ReadStructs() { if (s.png) png_destroy_read_struct(&s.png, s.info ? &s.info : nullptr, nullptr); }
};

void on_error(png_structp png, png_const_charp msg) {
  auto* s = static_cast<Session*>(png_get_error_ptr(png));
  std::snprintf(s->error, sizeof(s->error), "%s", msg ? msg : "libpng error");
  std::longjmp(s->jump, 1);
}
void on_warning(png_structp, png_const_charp) {}  // warnings (e.g. bad gamma) do not invalidate depth

struct FileCloser {
  std::FILE* f = nullptr;
  ~FileCloser() { if (f) std::fclose(f); }
};

// The two read phases return false with s.error set on any libpng failure; only trivially
// destructible locals here. The buffers are sized between them, outside any setjmp frame.
bool read_header(std::FILE* f, Session& s) {
  s.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &s, on_error, on_warning);
  if (s.png) s.info = png_create_info_struct(s.png);
  if (!s.png || !s.info) { std::snprintf(s.error, sizeof(s.error), "out of memory"); return false; }
  if (setjmp(s.jump)) return false;
  png_init_io(s.png, f);
  png_set_user_limits(s.png, kMaxPngSide, kMaxPngSide);
  png_read_info(s.png, s.info);
  s.width = png_get_image_width(s.png, s.info);
  s.height = png_get_image_height(s.png, s.info);
  s.bit_depth = png_get_bit_depth(s.png, s.info);
  s.color_type = png_get_color_type(s.png, s.info);
  s.channels = png_get_channels(s.png, s.info);
  if (s.bit_depth != 16 || s.color_type != PNG_COLOR_TYPE_GRAY) {
    std::snprintf(s.error, sizeof(s.error), "not a 16-bit single-channel PNG (bit depth %d, color type %d)",
                  s.bit_depth, s.color_type);
    return false;
  }
  if (std::size_t{s.width} * s.height > kMaxImagePixels) png_error(s.png, "image too large");
  s.passes = png_set_interlace_handling(s.png);
  png_read_update_info(s.png, s.info);
  s.stride = png_get_rowbytes(s.png, s.info);
  return true;
}

// Big-endian 16-bit units -> metres; 0 and invalid_value are no return.
void convert_row(const png_byte* row, png_uint_32 width, double inv_scale, std::uint16_t invalid_value,
                 float* depth_m) {
  for (png_uint_32 x = 0; x < width; ++x) {
    const std::uint16_t v = static_cast<std::uint16_t>((row[2 * x] << 8) | row[2 * x + 1]);
    depth_m[x] = (v == 0 || v == invalid_value) ? 0.0f : static_cast<float>(v * inv_scale);
  }
}

// A non-interlaced file is decoded row by row through one row buffer, so no second copy of the
// image is allocated (and faulted in) per frame; an interlaced one needs every row at once.
bool read_rows(Session& s, double inv_scale, std::uint16_t invalid_value, float* depth_m) {
  if (setjmp(s.jump)) return false;
  if (s.passes == 1) {
    for (png_uint_32 y = 0; y < s.height; ++y) {
      png_read_row(s.png, s.pixels.data(), nullptr);
      convert_row(s.pixels.data(), s.width, inv_scale, invalid_value, depth_m + std::size_t{y} * s.width);
    }
  } else {
    png_read_image(s.png, s.rows.data());
    for (png_uint_32 y = 0; y < s.height; ++y)
      convert_row(s.rows[y], s.width, inv_scale, invalid_value, depth_m + std::size_t{y} * s.width);
  }
  png_read_end(s.png, nullptr);  // checks the trailing chunks: a truncated file fails here
  return true;
}

bool encode(std::FILE* f, Session& s) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &s, on_error, on_warning);
  if (!png) { std::snprintf(s.error, sizeof(s.error), "out of memory"); return false; }
  png_infop info = png_create_info_struct(png);
  if (!info) { png_destroy_write_struct(&png, nullptr); std::snprintf(s.error, sizeof(s.error), "out of memory"); return false; }
  if (setjmp(s.jump)) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, f);
  // Depth PNGs are written per frame in the simulator loop; level 1 is ~4x faster than the default
  // and only slightly larger on smooth depth.
  png_set_compression_level(png, 1);
  png_set_IHDR(png, info, s.width, s.height, s.bit_depth, s.color_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_write_image(png, s.rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

void require_scale(double depth_scale, const std::string& path) {
  if (!(std::isfinite(depth_scale) && depth_scale > 0))
    throw InvalidInput("depth_scale for '" + path + "' must be positive and finite, got " +
                       std::to_string(depth_scale));
}

// Shared tail of both writers: s.pixels holds the rows; writes tmp, flushes, renames.
void write_session(const std::string& path, Session& s, std::size_t stride) {
  s.rows.resize(s.height);
  for (png_uint_32 y = 0; y < s.height; ++y) s.rows[y] = s.pixels.data() + y * stride;
  const std::string tmp = io_detail::temp_sibling(path);
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw InvalidInput("cannot write '" + path + "': " + std::strerror(errno));
  const bool ok = encode(f, s);
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) {
    io_detail::discard_temp(tmp);
    throw InvalidInput("cannot write '" + path + "': " + (ok ? "write error" : s.error));
  }
  io_detail::commit_temp(tmp, path);
}

}  // namespace

void require_image_size(long long width, long long height, const std::string& what) {
  const std::string range = " is outside 1.." + std::to_string(kMaxImageSide);
  if (width < 1 || width > kMaxImageSide) throw InvalidInput(what + ": width = " + std::to_string(width) + range);
  if (height < 1 || height > kMaxImageSide) throw InvalidInput(what + ": height = " + std::to_string(height) + range);
  if (static_cast<std::size_t>(width) * static_cast<std::size_t>(height) > kMaxImagePixels)
    throw InvalidInput(what + ": " + std::to_string(width) + "x" + std::to_string(height) + " is more than " +
                       std::to_string(kMaxImagePixels) + " pixels");
}

PngSize read_png_size(const std::string& path) {
  FileCloser file{std::fopen(path.c_str(), "rb")};
  if (!file.f) throw InvalidInput("cannot read depth PNG '" + path + "': " + std::strerror(errno));
  // Signature (8), IHDR length (4) and type (4), width and height (4 + 4, big endian).
  png_byte h[24];
  if (std::fread(h, 1, sizeof h, file.f) != sizeof h || png_sig_cmp(h, 0, 8) != 0)
    throw InvalidInput("depth PNG '" + path + "' is not a PNG file (bad signature)");
  if (std::memcmp(h + 12, "IHDR", 4) != 0) throw InvalidInput("depth PNG '" + path + "' is corrupt: no IHDR header");
  auto be32 = [](const png_byte* p) {
    return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
  };
  const std::uint32_t w = be32(h + 16), hh = be32(h + 20);
  require_image_size(w, hh, "depth PNG '" + path + "'");
  return {static_cast<int>(w), static_cast<int>(hh)};
}

void read_depth_png(const std::string& path, double depth_scale, std::uint16_t invalid_value, DepthImage& out) {
  require_scale(depth_scale, path);
  FileCloser file{std::fopen(path.c_str(), "rb")};
  if (!file.f) throw InvalidInput("cannot read depth PNG '" + path + "': " + std::strerror(errno));
  png_byte sig[8];
  if (std::fread(sig, 1, 8, file.f) != 8 || png_sig_cmp(sig, 0, 8) != 0)
    throw InvalidInput("depth PNG '" + path + "' is not a PNG file (bad signature)");
  std::rewind(file.f);
  Session s;
  const ReadStructs release{s};
  auto fail = [&] { return InvalidInput("depth PNG '" + path + "' is corrupt or unsupported: " + s.error); };
  if (!read_header(file.f, s)) throw fail();
  s.pixels.resize(s.passes == 1 ? s.stride : s.stride * s.height);
  if (s.passes != 1) {
    s.rows.resize(s.height);
    for (png_uint_32 y = 0; y < s.height; ++y) s.rows[y] = s.pixels.data() + y * s.stride;
  }
  out.width = static_cast<int>(s.width);
  out.height = static_cast<int>(s.height);
  out.depth_m.resize(std::size_t{s.width} * s.height);  // keeps the capacity of a reused image
  if (!read_rows(s, 1.0 / depth_scale, invalid_value, out.depth_m.data())) throw fail();
}

DepthImage read_depth_png(const std::string& path, double depth_scale, std::uint16_t invalid_value) {
  DepthImage img;
  read_depth_png(path, depth_scale, invalid_value, img);
  return img;
}

void write_depth_png(const std::string& path, const DepthImage& img, double depth_scale) {
  require_scale(depth_scale, path);
  if (img.width <= 0 || img.height <= 0 ||
      img.depth_m.size() != static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height))
    throw InvalidInput("depth image for '" + path + "' has size " + std::to_string(img.width) + "x" +
                       std::to_string(img.height) + " but " + std::to_string(img.depth_m.size()) + " pixels");
  require_image_size(img.width, img.height, "depth image for '" + path + "'");
  Session s;
  s.width = static_cast<png_uint_32>(img.width);
  s.height = static_cast<png_uint_32>(img.height);
  s.bit_depth = 16;
  s.color_type = PNG_COLOR_TYPE_GRAY;
  s.pixels.resize(img.depth_m.size() * 2);
  for (std::size_t i = 0; i < img.depth_m.size(); ++i) {
    const double u = std::round(static_cast<double>(img.depth_m[i]) * depth_scale);
    const std::uint16_t v = (std::isfinite(u) && u >= 1.0 && u <= kMaxDepthPngUnits) ? static_cast<std::uint16_t>(u) : 0;
    s.pixels[2 * i] = static_cast<png_byte>(v >> 8);
    s.pixels[2 * i + 1] = static_cast<png_byte>(v & 0xFF);
  }
  write_session(path, s, std::size_t{s.width} * 2);
}

void write_rgb_png(const std::string& path, int width, int height, const std::vector<std::uint8_t>& rgb) {
  if (width <= 0 || height <= 0 ||
      rgb.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3)
    throw InvalidInput("RGB image for '" + path + "' has size " + std::to_string(width) + "x" +
                       std::to_string(height) + " but " + std::to_string(rgb.size()) + " bytes");
  Session s;
  s.width = static_cast<png_uint_32>(width);
  s.height = static_cast<png_uint_32>(height);
  s.bit_depth = 8;
  s.color_type = PNG_COLOR_TYPE_RGB;
  s.pixels.assign(rgb.begin(), rgb.end());
  write_session(path, s, std::size_t{s.width} * 3);
}

}  // namespace idmp
