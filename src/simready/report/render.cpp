#include "simready/report/render.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace simready::report {

Vec3 Camera::project(const Vec3& p) const {
  const Vec3 d = p - centre;
  return {0.5 * width + pixels_per_unit * d.dot(right), 0.5 * height - pixels_per_unit * d.dot(up), -d.dot(towards_viewer)};
}

Camera look_at_points(const std::vector<Vec3>& points, double azimuth_degrees, double elevation_degrees, int width,
                      int height, double margin) {
  Camera c;
  c.width = width;
  c.height = height;
  const double az = azimuth_degrees * M_PI / 180, el = elevation_degrees * M_PI / 180;
  c.towards_viewer = Vec3(std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el));
  c.right = Vec3::UnitY().cross(c.towards_viewer).normalized();
  c.up = c.towards_viewer.cross(c.right);
  if (points.empty()) return c;
  // Centred on the middle of the points' extent along right and up, so the view is filled.
  Vec2 lo = Vec2::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  Vec3 sum = Vec3::Zero();
  for (const Vec3& p : points) {
    const Vec2 q(p.dot(c.right), p.dot(c.up));
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
    sum += p;
  }
  const Vec3 mean = sum / static_cast<double>(points.size());
  const Vec2 mid = 0.5 * (lo + hi);
  c.centre = mean + (mid.x() - mean.dot(c.right)) * c.right + (mid.y() - mean.dot(c.up)) * c.up;
  const double half_x = 0.5 * (hi.x() - lo.x()), half_y = 0.5 * (hi.y() - lo.y());
  const double usable = 1 - 2 * margin;
  c.pixels_per_unit = std::min(usable * 0.5 * width / std::max(half_x, 1e-300), usable * 0.5 * height / std::max(half_y, 1e-300));
  return c;
}

Camera look_at_box(const BoundingBox& box, double azimuth_degrees, double elevation_degrees, int width, int height,
                   double margin) {
  std::vector<Vec3> corners;
  if (!box.empty())
    for (int corner = 0; corner < 8; ++corner)
      corners.emplace_back((corner & 1) ? box.max.x() : box.min.x(), (corner & 2) ? box.max.y() : box.min.y(),
                           (corner & 4) ? box.max.z() : box.min.z());
  return look_at_points(corners, azimuth_degrees, elevation_degrees, width, height, margin);
}

double Fragments::edge_distance(std::size_t i, int k) const {
  const std::array<Vec3, 3>& t = screen[face[i]];
  const Vec2 a = t[k].head<2>(), b = t[(k + 1) % 3].head<2>(), c = t[(k + 2) % 3].head<2>();
  const double length = (b - a).norm();
  if (length <= 0) return 0;
  const double twice_area = std::abs((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
  return barycentric[i][(k + 2) % 3] * twice_area / length;
}

Fragments rasterize(std::vector<std::array<Vec3, 3>> screen, int width, int height) {
  Fragments f;
  f.width = width;
  f.height = height;
  const std::size_t n = static_cast<std::size_t>(width) * height;
  f.face.assign(n, kNone);
  f.barycentric.assign(n, {0.f, 0.f, 0.f});
  f.depth.assign(n, std::numeric_limits<float>::infinity());
  const auto edge = [](const Vec3& a, const Vec3& b, double x, double y) {
    return (b.x() - a.x()) * (y - a.y()) - (b.y() - a.y()) * (x - a.x());
  };
  for (std::size_t t = 0; t < screen.size(); ++t) {
    const Vec3 &a = screen[t][0], &b = screen[t][1], &c = screen[t][2];
    const double area = edge(a, b, c.x(), c.y());
    if (!(std::abs(area) > 1e-12)) continue;  // also skips NaN corners
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x(), b.x(), c.x()}))));
    const int x1 = std::min(width - 1, static_cast<int>(std::ceil(std::max({a.x(), b.x(), c.x()}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y(), b.y(), c.y()}))));
    const int y1 = std::min(height - 1, static_cast<int>(std::ceil(std::max({a.y(), b.y(), c.y()}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double w0 = edge(b, c, px, py) / area, w1 = edge(c, a, px, py) / area, w2 = 1 - w0 - w1;
        constexpr double eps = -1e-9;
        if (w0 < eps || w1 < eps || w2 < eps) continue;
        const double z = w0 * a.z() + w1 * b.z() + w2 * c.z();
        const std::size_t i = static_cast<std::size_t>(y) * width + x;
        if (z >= f.depth[i]) continue;
        f.depth[i] = static_cast<float>(z);
        f.face[i] = static_cast<Index>(t);
        f.barycentric[i] = {static_cast<float>(w0), static_cast<float>(w1), static_cast<float>(w2)};
      }
  }
  f.screen = std::move(screen);
  return f;
}

Fragments rasterize(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles, const Camera& camera) {
  std::vector<Vec3> projected(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) projected[i] = camera.project(points[i]);
  std::vector<std::array<Vec3, 3>> screen(triangles.size());
  for (std::size_t t = 0; t < triangles.size(); ++t)
    screen[t] = {projected[triangles[t][0]], projected[triangles[t][1]], projected[triangles[t][2]]};
  return rasterize(std::move(screen), camera.width, camera.height);
}

Image shade(const Fragments& fragments, const std::function<Rgb(std::size_t, Index, const Vec3&)>& shade_fn, Rgb background) {
  Image image(fragments.width, fragments.height, background);
  tbb::parallel_for(tbb::blocked_range<int>(0, fragments.height), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y)
      for (int x = 0; x < fragments.width; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * fragments.width + x;
        if (fragments.face[i] == kNone) continue;
        const auto& w = fragments.barycentric[i];
        image.set(x, y, shade_fn(i, fragments.face[i], Vec3(w[0], w[1], w[2])));
      }
  });
  return image;
}

std::vector<Vec3> point_normals(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles) {
  std::vector<Vec3> normals(points.size(), Vec3::Zero());
  for (const Triangle& t : triangles) {
    const Vec3 n = (points[t[1]] - points[t[0]]).cross(points[t[2]] - points[t[0]]);  // twice the area
    for (Index p : t) normals[p] += n;
  }
  for (Vec3& n : normals)
    if (n.squaredNorm() > 0) n.normalize();
  return normals;
}

double lighting(const Vec3& n, const Camera& camera) {
  if (!(n.squaredNorm() > 0)) return 0.6;
  const Vec3 key = (camera.towards_viewer + 0.6 * camera.up - 0.5 * camera.right).normalized();
  return std::min(1.0, 0.25 + 0.45 * std::abs(n.dot(camera.towards_viewer)) + 0.4 * std::abs(n.dot(key)));
}

void draw_line(Image& image, const Vec2& a, const Vec2& b, Rgb colour, double alpha) {
  const double length = (b - a).cwiseAbs().maxCoeff();
  if (!std::isfinite(length)) return;
  const int steps = std::max(1, static_cast<int>(std::ceil(length)));
  for (int s = 0; s <= steps; ++s) {
    const Vec2 p = a + (b - a) * (double(s) / steps);
    image.blend(static_cast<int>(std::floor(p.x())), static_cast<int>(std::floor(p.y())), colour, alpha);
  }
}

}  // namespace simready::report
