// `simready inspect`: every defect a repair pipeline cares about, per part and in total.
#pragma once

#include "simready/mesh/mesh.hpp"
#include "simready/mesh/topology.hpp"
#include "simready/mesh/uv_charts.hpp"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace simready {

/// Figures of one part or of the whole mesh. Topology is taken on the point indices as stored
/// (as the file says it); `welded_*` repeat the key figures after merging coincident positions,
/// which tells a real hole from a seam stored as split vertices.
struct DefectReport {
  std::string name;
  std::size_t points = 0;  ///< referenced points
  std::size_t faces = 0, triangles = 0, quads = 0, ngons = 0;
  std::vector<std::string> materials;
  TopologyStats topology;
  std::size_t degenerate_triangles = 0;  ///< zero area (exactly collinear corners or a repeated point)
  std::size_t duplicate_faces = 0;       ///< faces on the same set of point indices as an earlier face
  std::size_t coincident_faces = 0;      ///< further faces on the same set of positions (after welding)
  std::size_t duplicated_positions = 0;  ///< points at exactly the position of another point
  std::size_t self_intersecting_pairs = 0;       ///< within this part (within each part, in total)
  std::size_t intersecting_pairs_with_other_parts = 0;
  std::size_t welded_boundary_edges = 0, welded_boundary_loops = 0, welded_non_manifold_edges = 0,
              welded_non_manifold_vertices = 0, welded_components = 0;
  UVChartStats uv;
  std::size_t faces_without_uv = 0;
  BoundingBox bbox;
  double average_edge_length = 0;
};

struct InspectReport {
  std::string file;
  DefectReport total;
  std::vector<DefectReport> parts;
  double seconds = 0;
};

/// Analyses \p mesh (polygons allowed; triangulated internally by ear clipping).
InspectReport inspect(const Mesh& mesh, const std::string& file_name);

nlohmann::json to_json(const InspectReport& report);

/// Human-readable tables: all figures of the total, then one line per part.
std::string format_report(const InspectReport& report);

}  // namespace simready
