// Combinatorial defects of a triangle soup given by point indices: boundaries and holes,
// non-manifold edges and vertices, orientation, components, Euler characteristic and genus.
#pragma once

#include "simready/mesh/mesh.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace simready {

using Triangle = std::array<Index, 3>;

/// Triangles of a triangulated mesh (every face has 3 corners), optionally only those of one part.
/// \pre every face of \p mesh is a triangle
std::vector<Triangle> mesh_triangles(const Mesh& mesh, Index part = kNone);

struct TopologyStats {
  std::size_t referenced_points = 0;
  std::size_t unreferenced_points = 0;
  std::size_t collapsed_triangles = 0;  ///< triangles naming one point twice (left out of the rest)
  std::size_t edges = 0;
  std::size_t boundary_edges = 0;     ///< edges with one incident triangle
  std::size_t boundary_loops = 0;     ///< closed curves of boundary edges: the holes
  std::size_t non_manifold_edges = 0; ///< edges with three or more incident triangles
  std::size_t non_manifold_vertices = 0;  ///< vertices whose triangles form more than one fan (bow-ties)
  std::size_t inconsistent_edges = 0; ///< two-triangle edges traversed in the same direction by both
  std::size_t components = 0;         ///< connected through shared points
  long euler_characteristic = 0;      ///< V - E + F over referenced points
  /// Sum of the genera of all components, defined only when every component is an oriented
  /// 2-manifold (with or without boundary): g = (2 - chi - b) / 2 per component.
  std::optional<long> genus;
};

/// \param num_points size of the point array the triangles index into
TopologyStats analyze_topology(const std::vector<Triangle>& triangles, std::size_t num_points);

/// The triangles around every point, in compressed rows: those of point v are
/// triangles[start[v]] .. triangles[start[v + 1] - 1], in increasing order.
struct PointTriangles {
  std::vector<std::uint32_t> start;  ///< num_points + 1 entries
  std::vector<Index> triangles;
};
PointTriangles triangles_around_points(const std::vector<Triangle>& triangles, std::size_t num_points);

/// Component label (0..k-1) of every triangle, connected through shared points.
std::vector<Index> triangle_components(const std::vector<Triangle>& triangles, std::size_t num_points,
                                       std::size_t* count = nullptr);

}  // namespace simready
