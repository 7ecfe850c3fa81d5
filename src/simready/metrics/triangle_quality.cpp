#include "simready/metrics/triangle_quality.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace simready::metrics {

TriangleQuality triangle_quality(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles) {
  TriangleQuality q;
  q.triangles = triangles.size();
  q.min_angle_histogram.assign(12, 0);
  if (triangles.empty()) return q;
  const double to_degrees = 180.0 / std::acos(-1.0);
  q.min_angle_degrees = std::numeric_limits<double>::infinity();
  q.min_edge_length = std::numeric_limits<double>::infinity();
  std::size_t good = 0;
  double edge_sum = 0;
  for (const Triangle& t : triangles) {
    double smallest = 180.0;
    for (int k = 0; k < 3; ++k) {
      const Vec3& o = points[t[k]];
      const Vec3 a = points[t[(k + 1) % 3]] - o, b = points[t[(k + 2) % 3]] - o;
      // atan2 of |a x b| and a.b is accurate for angles near 0 and 180 degrees, unlike acos.
      const double angle = std::atan2(a.cross(b).norm(), a.dot(b)) * to_degrees;
      smallest = std::min(smallest, angle);
      q.max_angle_degrees = std::max(q.max_angle_degrees, angle);
      good += angle >= 25.0;
      q.angles_below_10 += angle < 10.0;
      const double len = a.norm();
      edge_sum += len;
      q.min_edge_length = std::min(q.min_edge_length, len);
      q.max_edge_length = std::max(q.max_edge_length, len);
    }
    q.min_angle_degrees = std::min(q.min_angle_degrees, smallest);
    ++q.min_angle_histogram[std::min<std::size_t>(11, static_cast<std::size_t>(smallest / 5.0))];
  }
  q.fraction_angles_at_least_25 = static_cast<double>(good) / (3.0 * triangles.size());
  q.mean_edge_length = edge_sum / (3.0 * triangles.size());  // each interior edge counted twice: same mean
  return q;
}

nlohmann::json to_json(const TriangleQuality& q) {
  return {{"triangles", q.triangles},
          {"min_angle_degrees", q.min_angle_degrees},
          {"max_angle_degrees", q.max_angle_degrees},
          {"fraction_angles_at_least_25_degrees", q.fraction_angles_at_least_25},
          {"angles_below_10_degrees", q.angles_below_10},
          {"edge_length", {{"min", q.min_edge_length}, {"mean", q.mean_edge_length}, {"max", q.max_edge_length}}},
          {"min_angle_histogram_5_degree_bins", q.min_angle_histogram}};
}

}  // namespace simready::metrics
