// The volume mesh: linear tetrahedra in regions (one per part), with the boundary triangles that
// carry the surface (and its UVs, where the surface had them) into the tet-mesh formats.
#pragma once

#include "simready/mesh/mesh.hpp"
#include "simready/mesh/topology.hpp"

#include <nlohmann/json.hpp>

#include <array>
#include <string>
#include <vector>

namespace simready::tet {

using Tet = std::array<Index, 4>;

struct TetMesh {
  std::vector<Vec3> points;
  std::vector<Tet> tets;                 ///< positively oriented: (p1-p0, p2-p0, p3-p0) is right-handed
  std::vector<Index> tet_region;         ///< index into region_names, per tet
  std::vector<Triangle> boundary;        ///< boundary triangles, outward
  std::vector<Index> boundary_region;    ///< per boundary triangle
  std::vector<std::string> region_names;
  /// Optional per-point UV (NaN where a point has none: interior points, faces without UVs). On a
  /// seam a point has one UV per side; this keeps one of them.
  std::vector<Vec2> point_uv;

  std::size_t num_points() const { return points.size(); }
  std::size_t num_tets() const { return tets.size(); }
  /// Appends \p other as new region(s), its names kept.
  void append(const TetMesh& other);
};

/// A box of nx x ny x nz cubes, each split into six tetrahedra around its main diagonal (Kuhn's
/// subdivision, conforming across cubes), with its boundary: for tests and benchmarks.
/// \pre cells are all >= 1 and lo < hi
TetMesh box_mesh(const Vec3& lo, const Vec3& hi, std::array<int, 3> cells, const std::string& name = "box");

/// Six times the signed volume of (a, b, c, d): positive when (b-a, c-a, d-a) is right-handed.
double signed_volume6(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);
double tet_volume(const TetMesh& mesh, std::size_t t);

/// Volume enclosed by a closed, outward-oriented triangle surface (divergence theorem).
double enclosed_volume(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles);

/// Dihedral angles (radians) at the six edges of a tetrahedron.
std::array<double, 6> dihedral_angles(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);
/// Circumradius over shortest edge: sqrt(3/8) = 0.612 for the regular tetrahedron, large for slivers and needles.
double radius_edge_ratio(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

/// The figures users check a tet mesh by.
struct TetQuality {
  std::size_t tets = 0, points = 0;
  double min_dihedral_degrees = 0, max_dihedral_degrees = 0;
  double radius_edge_min = 0, radius_edge_p50 = 0, radius_edge_p95 = 0, radius_edge_max = 0;
  /// Tets per radius-edge bin: [0, 1), [1, 1.5), [1.5, 2), [2, 3), [3, 5), [5, inf).
  std::array<std::size_t, 6> radius_edge_histogram{};
  std::size_t non_positive_tets = 0;
  double tet_volume = 0;      ///< sum of the tet volumes
  double surface_volume = 0;  ///< volume enclosed by the surface that was tetrahedralized
  double volume_relative_difference = 0;
};

/// Measures \p mesh (tets of region \p region, every region when kNone) against the volume
/// enclosed by its boundary triangles of the same region.
TetQuality measure_tet_quality(const TetMesh& mesh, Index region = kNone);
nlohmann::json to_json(const TetQuality& q);

}  // namespace simready::tet
