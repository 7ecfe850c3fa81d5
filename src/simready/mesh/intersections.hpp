// Exact geometric tests on triangle soups (CGAL, exact predicates): degenerate triangles and
// intersecting triangle pairs. This is one of the few translation units that include CGAL.
#pragma once

#include "simready/mesh/topology.hpp"

#include <utility>
#include <vector>

namespace simready {

/// 1 for every triangle whose corners are collinear (exactly) or name the same point twice.
std::vector<char> degenerate_triangles(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles);

/// Pairs (i < j) of non-degenerate triangles that intersect anywhere other than in the points or
/// edge they share: triangles sharing an edge intersect only when they overlap in their common
/// plane, triangles sharing a point only when one's opposite edge meets the other. Adjacency is by
/// point index, so weld coincident positions first for "touching at a point" not to count.
/// Triangles with the same three points (duplicates) are not reported here.
/// Candidates come from CGAL's box intersection; each is decided with exact predicates.
std::vector<std::pair<Index, Index>> intersecting_triangle_pairs(const std::vector<Vec3>& points,
                                                                 const std::vector<Triangle>& triangles);

}  // namespace simready
