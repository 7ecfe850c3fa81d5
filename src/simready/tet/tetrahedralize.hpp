// Tetrahedralization of verified closed surfaces with TetGen 1.5 (libtet, library API): one
// region per part, the surface kept exactly (-Y: no Steiner point on the boundary, so the
// boundary nodes are the surface's points and carry its UVs), interior quality refined
// (Si 2015, "TetGen, a Delaunay-based quality tetrahedral mesh generator", ACM TOMS 41(2)).
#pragma once

#include "simready/mesh/mesh.hpp"
#include "simready/mesh/topology.hpp"
#include "simready/tet/tet_mesh.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace simready::tet {

struct TetOptions {
  /// Radius-edge ratio bound of TetGen's quality refinement (-q); 0: no refinement (plain CDT).
  double radius_edge_ratio = 2.0;
  /// Largest tetrahedron volume (-a), in model units cubed; 0: no limit.
  double max_volume = 0;
};

/// TetGen's switches for \p options (always -p: a piecewise linear complex, -Y: keep the surface).
std::string tetgen_switches(const TetOptions& options);

struct TetResult {
  bool ok = false;
  std::string message;  ///< why TetGen refused, in its words
  TetMesh mesh;         ///< one region, named ""; first the surface's points, in order
  double seconds = 0;
};

/// Tetrahedralizes one closed, outward-oriented, self-intersection-free triangle surface. TetGen
/// runs in a child process (libtet 1.5 crashes on some refusals); never throws for a refused surface.
TetResult tetrahedralize_surface(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
                                 const TetOptions& options);

struct PartsTetResult {
  TetMesh mesh;                        ///< every part that succeeded, one region each
  nlohmann::json report;               ///< per part: quality, switches, seconds
  std::vector<std::string> failures;   ///< "part: why", for parts that could not be tetrahedralized
  double seconds = 0;
  bool ok() const { return failures.empty(); }
};

/// Tetrahedralizes every part of \p surface (polygons are triangulated first) as its own region,
/// with the per-point UVs of the surface (one per point; the first corner's). Parts that are not
/// closed 2-manifolds are refused up front with the count of their open or non-manifold edges.
PartsTetResult tetrahedralize_parts(const Mesh& surface, const TetOptions& options);

}  // namespace simready::tet
