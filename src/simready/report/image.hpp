// RGB images for the visual report: PNG/JPEG decoding of the model's textures, PNG encoding of
// our renders (stb_image / stb_image_write, Debian libstb-dev), and the colour maps.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace simready::report {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb& o) const { return r == o.r && g == o.g && b == o.b; }
};

/// 8-bit RGB, row 0 at the top.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> pixels;  ///< width * height * 3

  Image() = default;
  Image(int w, int h, Rgb fill = {});
  Rgb at(int x, int y) const {
    const std::uint8_t* p = &pixels[3 * (static_cast<std::size_t>(y) * width + x)];
    return {p[0], p[1], p[2]};
  }
  void set(int x, int y, Rgb c) {
    std::uint8_t* p = &pixels[3 * (static_cast<std::size_t>(y) * width + x)];
    p[0] = c.r, p[1] = c.g, p[2] = c.b;
  }
  /// Blends \p c over the pixel with opacity \p alpha in [0, 1].
  void blend(int x, int y, Rgb c, double alpha);
  bool empty() const { return width == 0 || height == 0; }
};

/// Decodes a PNG, JPEG, BMP or TGA file.
/// \throw InputError naming the file when it cannot be read or decoded.
Image read_image(const std::string& path);

/// Encodes \p image as PNG into \p path, atomically (a temporary file renamed).
/// \throw std::runtime_error when the file cannot be written.
void write_png(const Image& image, const std::string& path);

/// Box-filters \p image down by an integer \p factor (supersampling's last step).
/// \pre factor >= 1 divides neither more nor less than the image: trailing pixels are dropped
Image downsample(const Image& image, int factor);

/// Bilinear sample with wrap-around (UVs repeat, as renderers and the OBJ convention do);
/// \p u, \p v in UV convention: v up, (0, 0) the image's bottom-left corner.
Rgb sample_bilinear(const Image& image, double u, double v);

/// A checker of 8 x 8 squares whose hue changes from square to square, for models without a
/// texture: a UV mapping that tears or stretches shows as broken or smeared squares.
Image checker_texture(int size = 512);

/// Perceptually uniform sequential colour map (matplotlib's viridis), t clamped to [0, 1].
Rgb viridis(double t);
/// Blue-white-red diverging colour map, t clamped to [-1, 1].
Rgb diverging(double t);
/// c scaled by \p factor (lighting), clamped.
Rgb scaled(Rgb c, double factor);

}  // namespace simready::report
