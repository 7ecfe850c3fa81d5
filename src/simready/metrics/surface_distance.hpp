// Distance between two surfaces, measured the way the paper reports it: two-sided, from
// area-uniform samples, with exact point-triangle distances through a BVH.
#pragma once

#include "simready/mesh/topology.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <vector>

namespace simready {
class TriangleBVH;
}

namespace simready::metrics {

struct DistanceStats {
  std::size_t samples = 0;
  double mean = 0, rms = 0, max = 0;
};

/// Distances of all samples, and of those within a threshold of the other surface. Stage 1 creates
/// surface where the source has none (hole caps, faces cut by another part) and drops source
/// surface (interior shells, hidden sides of inter-penetrating parts); those samples lie farther
/// than any remeshing error could, so the threshold tells the two kinds apart.
struct SplitDistance {
  DistanceStats all, near;
  double threshold = 0;
  double fraction_beyond = 0;  ///< of the samples (~ of the area) farther than the threshold
};

/// Area-uniform sample points on a triangle soup (plus every vertex, where maxima tend to be):
/// triangle t receives round(count * area_t / total) points, stratified, with a fixed seed.
std::vector<Vec3> sample_surface(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
                                 std::size_t count, std::uint64_t seed = 1);

/// Distances from every sample to the surface held by \p target (parallel).
SplitDistance distances_to(const std::vector<Vec3>& samples, const TriangleBVH& target, double threshold);

struct SurfaceDistance {
  SplitDistance result_to_source, source_to_result;
  double bbox_diagonal = 0;        ///< of the source
  double source_edge_length = 0;   ///< average edge length of the source (RSD's unit)
};

/// Two-sided sampled distance between \p result and \p source, both given with a BVH.
/// \p samples_per_side defaults to clamp(20 * triangles, 1e5, 2e6).
SurfaceDistance surface_distance(const std::vector<Vec3>& result_points, const std::vector<Triangle>& result_triangles,
                                 const TriangleBVH& result_tree, const std::vector<Vec3>& source_points,
                                 const std::vector<Triangle>& source_triangles, const TriangleBVH& source_tree,
                                 double bbox_diagonal, double source_edge_length, double threshold,
                                 std::size_t samples_per_side = 0);

/// Figures in world units, as a fraction of the bbox diagonal, and as RSD (distance / source edge).
nlohmann::json to_json(const SurfaceDistance& d);

}  // namespace simready::metrics
