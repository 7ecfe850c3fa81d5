#include "simready/tet/tet_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace simready::tet {

void TetMesh::append(const TetMesh& other) {
  const Index point_offset = static_cast<Index>(points.size());
  const Index region_offset = static_cast<Index>(region_names.size());
  const bool uvs = !point_uv.empty() || !other.point_uv.empty();
  if (uvs && point_uv.size() != points.size())
    point_uv.resize(points.size(), Vec2::Constant(std::numeric_limits<double>::quiet_NaN()));
  points.insert(points.end(), other.points.begin(), other.points.end());
  if (uvs) {
    if (other.point_uv.size() == other.points.size())
      point_uv.insert(point_uv.end(), other.point_uv.begin(), other.point_uv.end());
    else
      point_uv.resize(points.size(), Vec2::Constant(std::numeric_limits<double>::quiet_NaN()));
  }
  for (const Tet& t : other.tets) tets.push_back({t[0] + point_offset, t[1] + point_offset, t[2] + point_offset, t[3] + point_offset});
  for (Index r : other.tet_region) tet_region.push_back(r + region_offset);
  for (const Triangle& t : other.boundary) boundary.push_back({t[0] + point_offset, t[1] + point_offset, t[2] + point_offset});
  for (Index r : other.boundary_region) boundary_region.push_back(r + region_offset);
  region_names.insert(region_names.end(), other.region_names.begin(), other.region_names.end());
}

TetMesh box_mesh(const Vec3& lo, const Vec3& hi, std::array<int, 3> cells, const std::string& name) {
  TetMesh m;
  const int nx = cells[0], ny = cells[1], nz = cells[2];
  auto id = [&](int i, int j, int k) { return static_cast<Index>((k * (ny + 1) + j) * (nx + 1) + i); };
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i)
        m.points.push_back(lo + Vec3(double(i) / nx, double(j) / ny, double(k) / nz).cwiseProduct(hi - lo));
  const int axes[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        for (const auto& order : axes) {
          // The path from the cube's corner (0,0,0) to (1,1,1) along the axes in this order.
          int c[3] = {0, 0, 0};
          Tet t;
          t[0] = id(i, j, k);
          for (int s = 0; s < 3; ++s) {
            c[order[s]] = 1;
            t[s + 1] = id(i + c[0], j + c[1], k + c[2]);
          }
          if (signed_volume6(m.points[t[0]], m.points[t[1]], m.points[t[2]], m.points[t[3]]) < 0) std::swap(t[2], t[3]);
          m.tets.push_back(t);
        }
  m.tet_region.assign(m.tets.size(), 0);
  m.region_names = {name};
  // The boundary: two triangles per cube face on the box's sides, outward.
  auto quad = [&](Index a, Index b, Index c, Index d) {  // counter-clockwise seen from outside
    m.boundary.push_back({a, b, c});
    m.boundary.push_back({a, c, d});
  };
  for (int j = 0; j < ny; ++j)
    for (int k = 0; k < nz; ++k) {
      quad(id(0, j, k), id(0, j, k + 1), id(0, j + 1, k + 1), id(0, j + 1, k));
      quad(id(nx, j, k), id(nx, j + 1, k), id(nx, j + 1, k + 1), id(nx, j, k + 1));
    }
  for (int i = 0; i < nx; ++i)
    for (int k = 0; k < nz; ++k) {
      quad(id(i, 0, k), id(i + 1, 0, k), id(i + 1, 0, k + 1), id(i, 0, k + 1));
      quad(id(i, ny, k), id(i, ny, k + 1), id(i + 1, ny, k + 1), id(i + 1, ny, k));
    }
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      quad(id(i, j, 0), id(i, j + 1, 0), id(i + 1, j + 1, 0), id(i + 1, j, 0));
      quad(id(i, j, nz), id(i + 1, j, nz), id(i + 1, j + 1, nz), id(i, j + 1, nz));
    }
  m.boundary_region.assign(m.boundary.size(), 0);
  return m;
}

double signed_volume6(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return (b - a).dot((c - a).cross(d - a));
}

double tet_volume(const TetMesh& mesh, std::size_t t) {
  const Tet& v = mesh.tets[t];
  return signed_volume6(mesh.points[v[0]], mesh.points[v[1]], mesh.points[v[2]], mesh.points[v[3]]) / 6.0;
}

double enclosed_volume(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles) {
  // Relative to the first point: the sum does not lose digits to a far-away origin.
  if (triangles.empty()) return 0;
  const Vec3 o = points[triangles[0][0]];
  double v6 = 0;
  for (const Triangle& t : triangles) v6 += signed_volume6(o, points[t[0]], points[t[1]], points[t[2]]);
  return v6 / 6.0;
}

std::array<double, 6> dihedral_angles(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  // Outward face normals; face i is opposite vertex i. The dihedral angle at the edge shared by
  // faces i and j is pi minus the angle between their outward normals.
  const Vec3 p[4] = {a, b, c, d};
  Vec3 n[4];
  const int face[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  for (int i = 0; i < 4; ++i) {
    n[i] = (p[face[i][1]] - p[face[i][0]]).cross(p[face[i][2]] - p[face[i][0]]);
    if ((p[i] - p[face[i][0]]).dot(n[i]) > 0) n[i] = -n[i];
    const double len = n[i].norm();
    if (len > 0) n[i] /= len;
  }
  std::array<double, 6> out{};
  int k = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) out[k++] = M_PI - std::acos(std::clamp(n[i].dot(n[j]), -1.0, 1.0));
  return out;
}

double radius_edge_ratio(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const Vec3 u = b - a, v = c - a, w = d - a;
  const double det = 2.0 * u.dot(v.cross(w));
  const double shortest = std::sqrt(std::min({u.squaredNorm(), v.squaredNorm(), w.squaredNorm(), (c - b).squaredNorm(),
                                              (d - b).squaredNorm(), (d - c).squaredNorm()}));
  if (det == 0 || shortest == 0) return std::numeric_limits<double>::infinity();
  const Vec3 centre = (u.squaredNorm() * v.cross(w) + v.squaredNorm() * w.cross(u) + w.squaredNorm() * u.cross(v)) / det;
  return centre.norm() / shortest;
}

TetQuality measure_tet_quality(const TetMesh& mesh, Index region) {
  TetQuality q;
  std::vector<double> ratios;
  std::vector<char> used(mesh.points.size(), 0);
  double min_dihedral = M_PI, max_dihedral = 0;
  double volume6 = 0;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    if (region != kNone && mesh.tet_region[t] != region) continue;
    const Tet& v = mesh.tets[t];
    const Vec3 &a = mesh.points[v[0]], &b = mesh.points[v[1]], &c = mesh.points[v[2]], &d = mesh.points[v[3]];
    for (Index i : v) used[i] = 1;
    const double v6 = signed_volume6(a, b, c, d);  // from edge vectors: no digits lost to a far origin
    volume6 += v6;
    if (v6 <= 0) ++q.non_positive_tets;
    for (double angle : dihedral_angles(a, b, c, d)) {
      min_dihedral = std::min(min_dihedral, angle);
      max_dihedral = std::max(max_dihedral, angle);
    }
    const double r = radius_edge_ratio(a, b, c, d);
    ratios.push_back(r);
    const double bins[5] = {1.0, 1.5, 2.0, 3.0, 5.0};
    ++q.radius_edge_histogram[std::upper_bound(bins, bins + 5, r) - bins];
  }
  q.tets = ratios.size();
  q.points = static_cast<std::size_t>(std::count(used.begin(), used.end(), 1));
  q.tet_volume = volume6 / 6.0;
  std::vector<Triangle> faces;
  for (std::size_t f = 0; f < mesh.boundary.size(); ++f)
    if (region == kNone || mesh.boundary_region[f] == region) faces.push_back(mesh.boundary[f]);
  q.surface_volume = enclosed_volume(mesh.points, faces);
  q.volume_relative_difference =
      q.surface_volume != 0 ? std::abs(q.tet_volume - q.surface_volume) / std::abs(q.surface_volume) : 0;
  if (!ratios.empty()) {
    q.min_dihedral_degrees = min_dihedral * 180 / M_PI;
    q.max_dihedral_degrees = max_dihedral * 180 / M_PI;
    std::sort(ratios.begin(), ratios.end());
    auto at = [&](double f) { return ratios[std::min(ratios.size() - 1, static_cast<std::size_t>(f * (ratios.size() - 1) + 0.5))]; };
    q.radius_edge_min = ratios.front();
    q.radius_edge_p50 = at(0.5);
    q.radius_edge_p95 = at(0.95);
    q.radius_edge_max = ratios.back();
  }
  return q;
}

nlohmann::json to_json(const TetQuality& q) {
  return {{"tetrahedra", q.tets},
          {"points", q.points},
          {"min_dihedral_degrees", q.min_dihedral_degrees},
          {"max_dihedral_degrees", q.max_dihedral_degrees},
          {"radius_edge_ratio",
           {{"min", q.radius_edge_min},
            {"p50", q.radius_edge_p50},
            {"p95", q.radius_edge_p95},
            {"max", q.radius_edge_max},
            {"histogram_bins", {"<1", "1-1.5", "1.5-2", "2-3", "3-5", ">=5"}},
            {"histogram", q.radius_edge_histogram}}},
          {"non_positive_tets", q.non_positive_tets},
          {"tet_volume", q.tet_volume},
          {"surface_volume", q.surface_volume},
          {"volume_relative_difference", q.volume_relative_difference}};
}

}  // namespace simready::tet
