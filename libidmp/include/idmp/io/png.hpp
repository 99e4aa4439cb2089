#pragma once
// PNG codec for depth images (16-bit single channel) and RGB previews (8-bit). libpng underneath.
// All functions are free functions with no shared state: safe to call concurrently on different files.
#include <idmp/camera.hpp>
#include <idmp/types.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace idmp {

/// Depth PNG units per metre when a sequence does not say (1 unit = 1 mm), for reading and writing.
inline constexpr double kDefaultDepthScale = 1000.0;

/// Largest image the readers, the writers and the simulator accept, defined once so the simulator can
/// never write a sequence `idmp run` refuses: sides up to kMaxImageSide pixels and at most
/// kMaxImagePixels in all (2^27, e.g. 11585 x 11585; such a depth image alone takes 512 MB as floats).
inline constexpr int kMaxImageSide = 16384;
inline constexpr std::size_t kMaxImagePixels = std::size_t{1} << 27;
/// Largest value of a 16-bit depth PNG (0 means "no return").
inline constexpr double kMaxDepthPngUnits = 65535.0;

/// Throws InvalidInput "WHAT: width = W is outside 1..16384" (or height, or the pixel count) unless the
/// size is within the limits above.
void require_image_size(long long width, long long height, const std::string& what);

struct PngSize {
  int width = 0, height = 0;
};
/// Width and height from a PNG's header (signature + IHDR) without decoding any pixel, so a size
/// mismatch or an absurd header is reported before megabytes are allocated. Throws InvalidInput naming
/// the file if it is not a PNG or its size is beyond the limits.
PngSize read_png_size(const std::string& path);

/// Reads a 16-bit single-channel PNG. Pixel value 0 or `invalid_value` -> 0 m (no return), any other
/// value v -> v / depth_scale metres (depth_scale = PNG units per metre, e.g. 1000 for mm).
/// Throws InvalidInput with a one-line message naming the file if it is unreadable, not a 16-bit
/// grayscale PNG, truncated or corrupt, or if depth_scale is not a positive finite number.
DepthImage read_depth_png(const std::string& path, double depth_scale, std::uint16_t invalid_value = 0);
/// The same into a caller-owned image whose pixel buffer is reused when it already has the capacity: a
/// sequence read frame after frame then touches the same memory instead of faulting in a fresh
/// megabyte per image (RESULTS section 61). On an error `out` holds unspecified pixels (it is scratch).
void read_depth_png(const std::string& path, double depth_scale, std::uint16_t invalid_value, DepthImage& out);

/// Writes depth in metres as a 16-bit grayscale PNG with value round(d * depth_scale). Invalid depths
/// (0, negative, NaN, inf, or a value that does not fit in 1..65535) are written as 0.
/// The file is written to a temporary sibling and renamed, so readers never see a partial file.
/// Throws InvalidInput on a bad image (size mismatch), bad scale, or an unwritable path.
void write_depth_png(const std::string& path, const DepthImage& img, double depth_scale);

/// Writes an 8-bit RGB PNG; rgb holds width * height * 3 bytes, row-major, r g b per pixel.
/// Atomic like write_depth_png. Throws InvalidInput on a size mismatch or an unwritable path.
void write_rgb_png(const std::string& path, int width, int height, const std::vector<std::uint8_t>& rgb);

}  // namespace idmp
