// Closed test surfaces built in code (spheres from the icosahedron), shared by the tests and the
// benchmarks. Header-only and free of GoogleTest so the bench programs can include it too.
#pragma once

#include "simready/mesh/topology.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

namespace simready::test {

struct Shape {
  std::vector<Vec3> points;
  std::vector<Triangle> triangles;
};

/// Copies a Shape into any mesh type with `points` and `triangles` members (TriangleSoup,
/// TriangleSurface, a bench's Model); other members keep their defaults.
template <class Mesh>
Mesh as(Shape s) {
  Mesh m;
  m.points = std::move(s.points);
  m.triangles = std::move(s.triangles);
  return m;
}

/// The regular icosahedron with vertices (0, +-1, +-phi) and its cyclic permutations (edge
/// length 2, not normalised), faces oriented outward.
inline Shape icosahedron() {
  const double t = (1 + std::sqrt(5.0)) / 2;
  Shape s;
  s.points = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
              {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  s.triangles = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  return s;
}

/// Icosahedron subdivided \p levels times (each triangle into 4, midpoints pushed onto the
/// sphere): 20 * 4^levels triangles, closed and oriented outward.
inline Shape icosphere(int levels, double radius = 1.0, const Vec3& centre = Vec3::Zero()) {
  Shape s = icosahedron();
  for (Vec3& p : s.points) p.normalize();
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<Index, Index>, Index> midpoint;
    auto middle = [&](Index a, Index b) {
      const auto key = std::minmax(a, b);
      if (auto it = midpoint.find(key); it != midpoint.end()) return it->second;
      s.points.push_back((s.points[a] + s.points[b]).normalized());
      return midpoint[key] = static_cast<Index>(s.points.size() - 1);
    };
    std::vector<Triangle> finer;
    finer.reserve(4 * s.triangles.size());
    for (const Triangle& t : s.triangles) {
      const Index ab = middle(t[0], t[1]), bc = middle(t[1], t[2]), ca = middle(t[2], t[0]);
      finer.push_back({t[0], ab, ca});
      finer.push_back({t[1], bc, ab});
      finer.push_back({t[2], ca, bc});
      finer.push_back({ab, bc, ca});
    }
    s.triangles = std::move(finer);
  }
  for (Vec3& p : s.points) p = centre + radius * p;
  return s;
}

/// Geodesic sphere of frequency \p n: every icosahedron face cut into n^2 triangles (20 n^2 in
/// all), points pushed onto the sphere, closed and oriented outward. Points on shared icosahedron
/// edges are computed by the same two-term sums from both faces, hence bit-identical and welded
/// exactly.
inline Shape geodesic_sphere(int n, double radius = 1.0, const Vec3& centre = Vec3::Zero()) {
  const Shape ico = icosahedron();
  Shape s;
  std::vector<Vec3> flat;  // unprojected, for welding
  std::map<std::array<double, 3>, Index> index;
  auto weld = [&](const Vec3& p) {
    const auto [it, added] = index.emplace(std::array<double, 3>{p.x(), p.y(), p.z()}, Index(flat.size()));
    if (added) flat.push_back(p);
    return it->second;
  };
  for (const Triangle& f : ico.triangles) {
    const Vec3 &A = ico.points[f[0]], &B = ico.points[f[1]], &C = ico.points[f[2]];
    auto point = [&](int i, int j) {  // i steps towards B, j towards C
      const int k = n - i - j;
      Vec3 p = Vec3::Zero();
      if (k) p += double(k) * A;
      if (i) p += double(i) * B;
      if (j) p += double(j) * C;
      return weld(p / double(n));
    };
    for (int i = 0; i < n; ++i)
      for (int j = 0; i + j < n; ++j) {
        s.triangles.push_back({point(i, j), point(i + 1, j), point(i, j + 1)});
        if (i + j + 2 <= n) s.triangles.push_back({point(i + 1, j), point(i + 1, j + 1), point(i, j + 1)});
      }
  }
  s.points.reserve(flat.size());
  for (const Vec3& p : flat) s.points.push_back(centre + radius * p.normalized());
  return s;
}

}  // namespace simready::test
