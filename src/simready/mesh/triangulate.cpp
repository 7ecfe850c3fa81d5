#include "simready/mesh/triangulate.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace simready {
namespace {

/// Point p strictly or on-boundary inside the counter-clockwise triangle abc.
bool inside_ccw_triangle(const Vec2& p, const Vec2& a, const Vec2& b, const Vec2& c) {
  return signed_area2(a, b, p) >= 0 && signed_area2(b, c, p) >= 0 && signed_area2(c, a, p) >= 0;
}

}  // namespace

std::vector<std::array<Index, 3>> triangulate_polygon(const std::vector<Vec3>& corners) {
  const std::size_t n = corners.size();
  std::vector<std::array<Index, 3>> out;
  out.reserve(n - 2);
  if (n == 3) {
    out.push_back({0, 1, 2});
    return out;
  }
  // Newell's normal is robust for non-planar and non-convex polygons.
  Vec3 normal = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& p = corners[i];
    const Vec3& q = corners[(i + 1) % n];
    normal += Vec3((p.y() - q.y()) * (p.z() + q.z()), (p.z() - q.z()) * (p.x() + q.x()), (p.x() - q.x()) * (p.y() + q.y()));
  }
  if (!(normal.norm() > 0)) {  // collinear or coincident corners: any fan is as good as another
    for (Index i = 1; i + 1 < n; ++i) out.push_back({0, i, i + 1});
    return out;
  }
  normal.normalize();
  // Orthonormal frame of the plane; with (u, v, normal) right-handed the polygon is counter-clockwise.
  const Vec3 helper = std::abs(normal.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 u = normal.cross(helper).normalized();
  const Vec3 v = normal.cross(u);
  std::vector<Vec2> q(n);
  for (std::size_t i = 0; i < n; ++i) q[i] = Vec2(corners[i].dot(u), corners[i].dot(v));

  std::vector<Index> ring(n);
  for (Index i = 0; i < n; ++i) ring[i] = i;
  while (ring.size() > 3) {
    const std::size_t m = ring.size();
    std::size_t best = m;  // best ear: convex, empty, largest smallest angle
    double best_quality = -std::numeric_limits<double>::infinity();
    std::size_t fallback = 0;  // when no true ear exists (self-overlapping polygon): most convex corner
    double fallback_turn = -std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < m; ++k) {
      const Vec2& a = q[ring[(k + m - 1) % m]];
      const Vec2& b = q[ring[k]];
      const Vec2& c = q[ring[(k + 1) % m]];
      const double turn = signed_area2(a, b, c);
      const double scale = (b - a).norm() * (c - b).norm();
      const double normalized_turn = scale > 0 ? turn / scale : 0.0;
      if (normalized_turn > fallback_turn) {
        fallback_turn = normalized_turn;
        fallback = k;
      }
      if (turn <= 0) continue;  // reflex or flat corner cannot be an ear tip
      bool empty = true;
      for (std::size_t j = 0; j < m && empty; ++j) {
        if (j == k || j == (k + 1) % m || j == (k + m - 1) % m) continue;
        const Vec2& p = q[ring[j]];
        if (p == a || p == b || p == c) continue;  // repeated positions do not block an ear
        if (inside_ccw_triangle(p, a, b, c)) empty = false;
      }
      if (!empty) continue;
      // Quality: the smallest angle of the ear, so long polygons do not produce needles.
      auto angle = [](const Vec2& o, const Vec2& x, const Vec2& y) {
        const Vec2 d1 = x - o, d2 = y - o;
        return std::atan2(std::abs(d1.x() * d2.y() - d1.y() * d2.x()), d1.dot(d2));
      };
      const double quality = std::min({angle(a, b, c), angle(b, c, a), angle(c, a, b)});
      if (quality > best_quality) {
        best_quality = quality;
        best = k;
      }
      if (m > 64) break;  // large polygons: first ear, keeping the cost quadratic
    }
    const std::size_t tip = best < m ? best : fallback;
    out.push_back({ring[(tip + m - 1) % m], ring[tip], ring[(tip + 1) % m]});
    ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(tip));
  }
  out.push_back({ring[0], ring[1], ring[2]});
  return out;
}

Mesh triangulate(const Mesh& mesh, std::vector<Index>* triangle_face) {
  Mesh out;
  out.points = mesh.points;
  out.uvs = mesh.uvs;
  out.part_names = mesh.part_names;
  out.material_names = mesh.material_names;
  out.material_libraries = mesh.material_libraries;
  out.source_dir = mesh.source_dir;
  const std::size_t nt = mesh.num_triangles_after_triangulation();
  out.corner_point.reserve(3 * nt);
  out.corner_uv.reserve(3 * nt);
  out.face_start.reserve(nt + 1);
  if (triangle_face) {
    triangle_face->clear();
    triangle_face->reserve(nt);
  }
  std::vector<Vec3> corners;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const Index begin = mesh.face_begin(f), size = mesh.face_size(f);
    corners.resize(size);
    for (Index i = 0; i < size; ++i) corners[i] = mesh.points[mesh.corner_point[begin + i]];
    for (const auto& t : triangulate_polygon(corners)) {
      const Index p[3] = {mesh.corner_point[begin + t[0]], mesh.corner_point[begin + t[1]], mesh.corner_point[begin + t[2]]};
      const Index uv[3] = {mesh.corner_uv[begin + t[0]], mesh.corner_uv[begin + t[1]], mesh.corner_uv[begin + t[2]]};
      out.add_face(p, mesh.face_has_uv(f) ? uv : nullptr, 3, mesh.face_part[f], mesh.face_material[f]);
      if (triangle_face) triangle_face->push_back(static_cast<Index>(f));
    }
  }
  return out;
}

}  // namespace simready
