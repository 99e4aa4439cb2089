// Depth PNG decoding into a reused image (the sequence loop's form): the pixels equal an independent
// conversion of the written units whatever the image held before, interlaced files decode the same,
// and a failed read leaves the next read correct.
#include <gtest/gtest.h>
#include <idmp/io/png.hpp>
#include <png.h>

#include <cstdio>
#include <random>

#include "support/temp_dir.hpp"

namespace {

// Units per pixel: about 10% no return (0), a few at the invalid marker, the rest 300..8000.
std::vector<std::uint16_t> random_units(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> u(300, 8000), kind(0, 99);
  std::vector<std::uint16_t> out(static_cast<std::size_t>(w) * h);
  for (auto& v : out) {
    const int k = kind(rng);
    v = k < 10 ? 0 : (k < 13 ? 65535 : static_cast<std::uint16_t>(u(rng)));
  }
  return out;
}

// Written with libpng directly so that the reader is checked against a file it did not write, and so
// that Adam7 interlacing (which our writer never produces) can be exercised.
void write_units_png(const std::string& path, int w, int h, const std::vector<std::uint16_t>& units, bool interlaced) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  ASSERT_FALSE(setjmp(png_jmpbuf(png)));
  png_init_io(png, f);
  png_set_IHDR(png, info, static_cast<png_uint_32>(w), static_cast<png_uint_32>(h), 16, PNG_COLOR_TYPE_GRAY,
               interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  std::vector<png_byte> bytes(units.size() * 2);
  for (std::size_t i = 0; i < units.size(); ++i) {
    bytes[2 * i] = static_cast<png_byte>(units[i] >> 8);
    bytes[2 * i + 1] = static_cast<png_byte>(units[i] & 0xFF);
  }
  std::vector<png_bytep> rows(static_cast<std::size_t>(h));
  for (int y = 0; y < h; ++y) rows[static_cast<std::size_t>(y)] = bytes.data() + static_cast<std::size_t>(y) * w * 2;
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(f);
}

void expect_pixels(const idmp::DepthImage& img, int w, int h, const std::vector<std::uint16_t>& units,
                   double scale, std::uint16_t invalid) {
  ASSERT_EQ(img.width, w);
  ASSERT_EQ(img.height, h);
  ASSERT_EQ(img.depth_m.size(), units.size());
  std::size_t bad = 0;
  for (std::size_t i = 0; i < units.size(); ++i) {
    const std::uint16_t v = units[i];
    const float want = (v == 0 || v == invalid) ? 0.0f : static_cast<float>(v * (1.0 / scale));
    bad += img.depth_m[i] != want;
  }
  EXPECT_EQ(bad, 0u);
}

TEST(IoPngReuse, ReusedImagesDecodeLikeFreshOnes) {
  const idmp::test::TempDir dir("png_reuse");
  struct Case { int w, h; bool interlaced; unsigned seed; };
  const Case cases[] = {{160, 120, false, 1}, {37, 211, false, 2}, {160, 120, true, 3}, {640, 480, false, 4}, {5, 3, true, 5}};
  idmp::DepthImage reused;  // carries every previous case's size and pixels into the next read
  for (const Case& c : cases) {
    const auto units = random_units(c.w, c.h, c.seed);
    char name[32];
    std::snprintf(name, sizeof name, "d%u.png", c.seed);  // (GCC 12 -Wrestrict misfires on "d" + to_string)
    const std::string path = dir / name;
    write_units_png(path, c.w, c.h, units, c.interlaced);
    SCOPED_TRACE(path);
    expect_pixels(idmp::read_depth_png(path, 1000.0, 65535), c.w, c.h, units, 1000.0, 65535);
    idmp::read_depth_png(path, 5000.0, 0, reused);
    expect_pixels(reused, c.w, c.h, units, 5000.0, 0);
  }
}

TEST(IoPngReuse, AFailedReadIntoAnImageLeavesTheNextReadCorrect) {
  const idmp::test::TempDir dir("png_reuse_fail");
  const auto units = random_units(64, 48, 9);
  const std::string good = dir / "good.png", cut = dir / "cut.png";
  write_units_png(good, 64, 48, units, false);
  {  // the first half of the file: the header decodes, the rows do not
    std::FILE* in = std::fopen(good.c_str(), "rb");
    std::vector<char> bytes(1 << 20);
    const std::size_t n = std::fread(bytes.data(), 1, bytes.size(), in);
    std::fclose(in);
    std::FILE* out = std::fopen(cut.c_str(), "wb");
    std::fwrite(bytes.data(), 1, n / 2, out);
    std::fclose(out);
  }
  idmp::DepthImage img;
  try {
    idmp::read_depth_png(cut, 1000.0, 0, img);
    FAIL() << "a truncated PNG was read";
  } catch (const idmp::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("cut.png"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
  idmp::read_depth_png(good, 1000.0, 0, img);
  expect_pixels(img, 64, 48, units, 1000.0, 0);
}

}  // namespace
