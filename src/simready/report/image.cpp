#include "simready/report/image.hpp"

#include "simready/error.hpp"
#include "simready/io/write_mesh.hpp"

#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

namespace simready::report {

Image::Image(int w, int h, Rgb fill) : width(w), height(h), pixels(static_cast<std::size_t>(w) * h * 3) {
  for (std::size_t i = 0; i < pixels.size(); i += 3) pixels[i] = fill.r, pixels[i + 1] = fill.g, pixels[i + 2] = fill.b;
}

void Image::blend(int x, int y, Rgb c, double alpha) {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  std::uint8_t* p = &pixels[3 * (static_cast<std::size_t>(y) * width + x)];
  const std::uint8_t q[3] = {c.r, c.g, c.b};
  for (int k = 0; k < 3; ++k) p[k] = static_cast<std::uint8_t>(std::lround(p[k] + alpha * (q[k] - p[k])));
}

Image read_image(const std::string& path) {
  int w = 0, h = 0, channels = 0;
  std::unique_ptr<stbi_uc, void (*)(void*)> data(stbi_load(path.c_str(), &w, &h, &channels, 3), stbi_image_free);
  if (!data) {
    const char* why = stbi_failure_reason();
    throw InputError(path, std::string("cannot decode the image: ") + (why ? why : "unknown reason"));
  }
  Image image;
  image.width = w;
  image.height = h;
  image.pixels.assign(data.get(), data.get() + static_cast<std::size_t>(w) * h * 3);
  return image;
}

void write_png(const Image& image, const std::string& path) {
  std::string encoded;
  const auto append = [](void* context, void* bytes, int size) {
    static_cast<std::string*>(context)->append(static_cast<const char*>(bytes), static_cast<std::size_t>(size));
  };
  if (image.empty() ||
      !stbi_write_png_to_func(append, &encoded, image.width, image.height, 3, image.pixels.data(), image.width * 3))
    throw std::runtime_error(path + ": cannot encode the PNG image");
  io::write_atomically(path, [&](std::ostream& out) { out.write(encoded.data(), static_cast<std::streamsize>(encoded.size())); });
}

Image downsample(const Image& image, int factor) {
  if (factor <= 1) return image;
  Image out(image.width / factor, image.height / factor);
  const int n = factor * factor;
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      int sum[3] = {0, 0, 0};
      for (int dy = 0; dy < factor; ++dy)
        for (int dx = 0; dx < factor; ++dx) {
          const Rgb c = image.at(x * factor + dx, y * factor + dy);
          sum[0] += c.r, sum[1] += c.g, sum[2] += c.b;
        }
      out.set(x, y, {static_cast<std::uint8_t>((sum[0] + n / 2) / n), static_cast<std::uint8_t>((sum[1] + n / 2) / n),
                     static_cast<std::uint8_t>((sum[2] + n / 2) / n)});
    }
  return out;
}

Rgb sample_bilinear(const Image& image, double u, double v) {
  if (image.empty() || !std::isfinite(u) || !std::isfinite(v)) return {};
  // Texel centres at (i + 0.5) / width; rows counted from the top.
  const double x = (u - std::floor(u)) * image.width - 0.5;
  const double y = (1.0 - (v - std::floor(v))) * image.height - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const double ax = x - fx, ay = y - fy;
  const auto wrap = [](long i, int n) { return static_cast<int>(((i % n) + n) % n); };
  const int x0 = wrap(static_cast<long>(fx), image.width), x1 = wrap(static_cast<long>(fx) + 1, image.width);
  const int y0 = wrap(static_cast<long>(fy), image.height), y1 = wrap(static_cast<long>(fy) + 1, image.height);
  const Rgb c00 = image.at(x0, y0), c10 = image.at(x1, y0), c01 = image.at(x0, y1), c11 = image.at(x1, y1);
  const auto mix = [&](std::uint8_t a, std::uint8_t b, std::uint8_t c, std::uint8_t d) {
    const double top = a + ax * (b - a), bottom = c + ax * (d - c);
    return static_cast<std::uint8_t>(std::lround(top + ay * (bottom - top)));
  };
  return {mix(c00.r, c10.r, c01.r, c11.r), mix(c00.g, c10.g, c01.g, c11.g), mix(c00.b, c10.b, c01.b, c11.b)};
}

namespace {

Rgb hsv(double h, double s, double v) {
  h = (h - std::floor(h)) * 6;
  const int i = static_cast<int>(h) % 6;
  const double f = h - std::floor(h), p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r = v, g = t, b = p;
  switch (i) {
    case 1: r = q, g = v, b = p; break;
    case 2: r = p, g = v, b = t; break;
    case 3: r = p, g = q, b = v; break;
    case 4: r = t, g = p, b = v; break;
    case 5: r = v, g = p, b = q; break;
    default: break;
  }
  const auto byte = [](double x) { return static_cast<std::uint8_t>(std::lround(255 * std::clamp(x, 0.0, 1.0))); };
  return {byte(r), byte(g), byte(b)};
}

Rgb lerp(Rgb a, Rgb b, double t) {
  const auto m = [t](std::uint8_t x, std::uint8_t y) { return static_cast<std::uint8_t>(std::lround(x + t * (y - x))); };
  return {m(a.r, b.r), m(a.g, b.g), m(a.b, b.b)};
}

}  // namespace

Image checker_texture(int size) {
  Image image(size, size);
  const int squares = 8;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const int i = x * squares / size, j = y * squares / size;
      const double hue = (i + squares * j) / double(squares * squares);
      image.set(x, y, hsv(hue, (i + j) % 2 ? 0.55 : 0.25, (i + j) % 2 ? 0.85 : 1.0));
    }
  return image;
}

Rgb viridis(double t) {
  static const std::array<Rgb, 9> stops = {Rgb{68, 1, 84},    Rgb{72, 40, 120},  Rgb{62, 74, 137},
                                           Rgb{49, 104, 142}, Rgb{38, 130, 142}, Rgb{31, 158, 137},
                                           Rgb{53, 183, 121}, Rgb{109, 205, 89}, Rgb{253, 231, 37}};
  if (!std::isfinite(t)) t = 0;
  const double x = std::clamp(t, 0.0, 1.0) * (stops.size() - 1);
  const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(x), stops.size() - 2);
  return lerp(stops[i], stops[i + 1], x - i);
}

Rgb diverging(double t) {
  if (!std::isfinite(t)) t = 0;
  t = std::clamp(t, -1.0, 1.0);
  const Rgb blue{59, 76, 192}, white{242, 242, 242}, red{180, 4, 38};
  return t < 0 ? lerp(white, blue, -t) : lerp(white, red, t);
}

Rgb scaled(Rgb c, double factor) {
  const auto s = [factor](std::uint8_t x) { return static_cast<std::uint8_t>(std::clamp(std::lround(x * factor), 0L, 255L)); };
  return {s(c.r), s(c.g), s(c.b)};
}

}  // namespace simready::report
