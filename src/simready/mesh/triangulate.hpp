// Polygon triangulation that keeps corners: every output triangle's corners are corners of the
// input polygon, UV indices included, so seams and parts survive.
#pragma once

#include "simready/mesh/mesh.hpp"

#include <vector>

namespace simready {

/// Splits a polygon (given by its corner positions) into n-2 triangles by ear clipping in the
/// polygon's best-fit (Newell) plane, so non-convex polygons triangulate correctly; falls back to
/// the least-bad ear for self-overlapping or degenerate polygons. Output: local corner triples.
/// \pre corners.size() >= 3
std::vector<std::array<Index, 3>> triangulate_polygon(const std::vector<Vec3>& corners);

/// The mesh with every polygon triangulated (see triangulate_polygon); triangles keep the part,
/// material and per-corner UVs of their polygon. \p triangle_face, when given, receives the
/// source face of every triangle.
Mesh triangulate(const Mesh& mesh, std::vector<Index>* triangle_face = nullptr);

}  // namespace simready
