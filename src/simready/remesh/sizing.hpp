// Curvature-driven sizing fields for adaptive remeshing (the --adaptive target edge length).
//
// The target edge length at a vertex is the longest edge whose chord stays within the
// approximation tolerance of a circle of the vertex's largest principal curvature (Dunyach et
// al. 2013, "Adaptive remeshing for real-time mesh deformation", section 3):
//     L(v) = sqrt(6 tol / kmax(v) - 3 tol^2),
// clamped to [min_length, max_length], then limited by a gradation g so that neighbouring sizes
// never differ by more than g times their distance: L(v) <= L(w) + g |v - w|.
//
// Curvature comes from a least-squares quadric (an order-2 osculating jet, Cazals & Pouget 2003,
// "Estimating differential quantities using polynomial fitting of osculating jets") fitted to the
// two-ring of every vertex in its normal frame. The fit uses positions only, so it is robust on
// marching-cubes output, whose slivers have meaningless normals and cotangent weights but whose
// vertices lie on the surface; a median over the one-ring then removes isolated spikes.
#pragma once

#include "simready/mesh/topology.hpp"

#include <vector>

namespace simready {

/// Estimated largest absolute principal curvature |k|max at every point (0 for points that are
/// not referenced or whose neighbourhood is too small or flat-degenerate to fit).
/// \pre triangles index into points (a soup is fine: adjacency is through shared indices)
/// \throw std::invalid_argument for an index out of range
std::vector<double> max_principal_curvature(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles);

/// Dunyach's length for a curvature: sqrt(6 tol / kmax - 3 tol^2), clamped to [min_length,
/// max_length]; max_length for kmax == 0, min_length when the curvature radius is below tol / 2.
double curvature_edge_length(double kmax, double tolerance, double min_length, double max_length);

/// The largest field f <= \p field with f(v) <= f(w) + gradation * |v - w| along every mesh edge
/// (hence along every edge path): a multi-source Dijkstra pass, f(v) = min_w field(w) + g d(v, w)
/// with d the edge-path distance.
/// \throw std::invalid_argument when field.size() != points.size(), gradation is negative or NaN,
///        or an index is out of range
std::vector<double> limit_gradation(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
                                    std::vector<double> field, double gradation);

/// Per-point target edge length: curvature_edge_length of max_principal_curvature, then
/// limit_gradation. Evaluate it at arbitrary positions with ReferenceSurface::interpolate
/// (remesh.hpp).
/// \param tolerance allowed distance between the mesh and the surface (same unit as points)
/// \param gradation allowed growth of the length per unit distance (e.g. 0.2 to 0.5)
/// \throw std::invalid_argument unless 0 < tolerance, 0 < min_length <= max_length and
///        gradation >= 0, or for an index out of range
std::vector<double> curvature_sizing(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
                                     double tolerance, double min_length, double max_length, double gradation);

}  // namespace simready
