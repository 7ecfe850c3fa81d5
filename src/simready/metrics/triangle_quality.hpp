// Triangle shape figures that decide whether a finite-element mesher and solver will be happy.
#pragma once

#include "simready/mesh/topology.hpp"

#include <nlohmann/json.hpp>

#include <vector>

namespace simready::metrics {

struct TriangleQuality {
  std::size_t triangles = 0;
  double min_angle_degrees = 0, max_angle_degrees = 0;
  double fraction_angles_at_least_25 = 0;  ///< of all 3 * triangles angles
  std::size_t angles_below_10 = 0;
  double min_edge_length = 0, max_edge_length = 0, mean_edge_length = 0;
  /// Histogram of the minimum angle per triangle, in 5-degree bins [0,5) ... [55,60].
  std::vector<std::size_t> min_angle_histogram;
};

TriangleQuality triangle_quality(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles);

nlohmann::json to_json(const TriangleQuality& q);

}  // namespace simready::metrics
