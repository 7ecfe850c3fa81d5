// Welding merges points that share a position. UVs live on corners, so a seam (one position, two
// UVs) stays a seam: only the point index of corners changes, never their UV index.
#pragma once

#include "simready/mesh/mesh.hpp"

#include <vector>

namespace simready {

/// For every point, the index of its representative: the lowest-index point within \p tolerance
/// (0: bit-identical coordinates; tolerance > 0: clusters by single linkage within the distance).
std::vector<Index> coincident_point_map(const Mesh& mesh, double tolerance = 0.0);

/// Merges coincident points (see coincident_point_map), drops points left unreferenced, and
/// renumbers corners. Corner UV indices are untouched, so UV seams survive.
/// \return the number of points removed.
std::size_t weld_points(Mesh& mesh, double tolerance = 0.0);

}  // namespace simready
