// UV charts (islands) and seams of a triangulated mesh. A seam is an interior edge whose two
// triangles give a shared endpoint different UV values; islands are triangles connected through
// edges that are not seams. UVs are compared by value, so duplicated but equal `vt` entries are
// not seams. Adjacency is by point index: weld coincident positions first to see seams that the
// file stores as split vertices.
#pragma once

#include "simready/mesh/mesh.hpp"

#include <vector>

namespace simready {

struct UVChartStats {
  std::size_t triangles_with_uv = 0;
  std::size_t triangles_without_uv = 0;
  std::size_t islands = 0;  ///< charts on the surface: connected through edges that are not seams
  /// Islands as a UV editor shows them: triangles connected through edges whose two UV values
  /// they share, wherever the triangles are in 3D (parts that reuse one atlas region merge here).
  std::size_t uv_space_islands = 0;
  std::size_t seam_edges = 0;
  std::size_t zero_area_uv_triangles = 0;
  /// Triangles whose UV orientation is opposite to the dominant orientation of their island.
  std::size_t flipped_uv_triangles = 0;
  /// Islands whose dominant orientation is mirrored (clockwise in UV for counter-clockwise faces).
  std::size_t mirrored_islands = 0;
  std::size_t corners_outside_unit_square = 0;
  Vec2 uv_min = Vec2::Zero(), uv_max = Vec2::Zero();
};

/// Island label (0..count-1) of every triangle of \p mesh, kNone for triangles without UVs.
/// \pre every face of \p mesh is a triangle
std::vector<Index> uv_island_labels(const Mesh& mesh, std::size_t* count = nullptr, std::size_t* seam_edges = nullptr);

/// Charts, seams and UV-triangle defects of the triangles of \p part (all parts when kNone).
/// \pre every face of \p mesh is a triangle
UVChartStats analyze_uv_charts(const Mesh& mesh, Index part = kNone);

}  // namespace simready
