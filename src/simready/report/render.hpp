// A small software rasterizer for the visual report: orthographic views of a triangle mesh with
// a depth buffer, rendered to a fragment buffer (face + barycentric coordinates per pixel) that a
// shading function turns into colours. No GPU, no GL: the report is made on any machine.
#pragma once

#include "simready/mesh/mesh.hpp"
#include "simready/mesh/topology.hpp"
#include "simready/report/image.hpp"

#include <array>
#include <functional>
#include <vector>

namespace simready::report {

/// An orthographic camera looking at a bounding box from azimuth / elevation (degrees, +y up,
/// azimuth 0 looks along -z), scaled so that the box fills the image with a margin.
struct Camera {
  Vec3 centre = Vec3::Zero(), right = Vec3::UnitX(), up = Vec3::UnitY(), towards_viewer = Vec3::UnitZ();
  double pixels_per_unit = 1;
  int width = 0, height = 0;
  /// Screen position (x right, y down, in pixels) and depth (larger is farther).
  Vec3 project(const Vec3& p) const;
};
Camera look_at_box(const BoundingBox& box, double azimuth_degrees, double elevation_degrees, int width, int height,
                   double margin = 0.06);
/// The same, fitted to the points themselves (tighter than their box seen at an angle).
Camera look_at_points(const std::vector<Vec3>& points, double azimuth_degrees, double elevation_degrees, int width,
                      int height, double margin = 0.06);

/// What is visible at every pixel: the face (kNone for background) and where on it.
struct Fragments {
  int width = 0, height = 0;
  std::vector<Index> face;
  std::vector<std::array<float, 3>> barycentric;
  std::vector<float> depth;
  std::vector<std::array<Vec3, 3>> screen;  ///< the screen triangles rasterized, per face
  /// Distance in pixels from the fragment at pixel i to edge k (corners k, k+1) of its face.
  double edge_distance(std::size_t i, int k) const;
};

/// Rasterizes screen-space triangles (x, y in pixels, z depth) with a depth test; both
/// orientations are drawn. Pixel centres are sampled at (x + 0.5, y + 0.5).
Fragments rasterize(std::vector<std::array<Vec3, 3>> screen, int width, int height);

/// The mesh's triangles seen by \p camera.
Fragments rasterize(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles, const Camera& camera);

/// Colours every covered pixel with shade(pixel index, face, barycentric); others get \p background.
Image shade(const Fragments& fragments, const std::function<Rgb(std::size_t, Index, const Vec3&)>& shade_fn, Rgb background);

/// Area-weighted point normals (zero for unreferenced points).
std::vector<Vec3> point_normals(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles);

/// Diffuse lighting factor of a surface with normal \p n seen by \p camera: a head light plus a
/// key light from the upper left, two-sided (the inside of an open shell is lit too).
double lighting(const Vec3& n, const Camera& camera);

/// Draws a line from \p a to \p b (pixels) with opacity \p alpha, no depth test.
void draw_line(Image& image, const Vec2& a, const Vec2& b, Rgb colour, double alpha);

}  // namespace simready::report
