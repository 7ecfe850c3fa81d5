#include "simready/metrics/surface_distance.hpp"

#include "simready/mesh/triangle_bvh.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace simready::metrics {

std::vector<Vec3> sample_surface(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
                                 std::size_t count, std::uint64_t seed) {
  std::vector<double> area(triangles.size());
  double total = 0;
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const Triangle& tri = triangles[t];
    area[t] = 0.5 * (points[tri[1]] - points[tri[0]]).cross(points[tri[2]] - points[tri[0]]).norm();
    total += area[t];
  }
  std::vector<Vec3> samples;
  samples.reserve(count + points.size() + triangles.size());
  std::vector<char> used(points.size(), 0);
  for (const Triangle& tri : triangles)
    for (Index p : tri)
      if (!used[p]) {
        used[p] = 1;
        samples.push_back(points[p]);
      }
  if (total <= 0) return samples;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double carry = 0;  // fractional samples carried to the next triangle keeps the total exact
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    carry += count * area[t] / total;
    const auto n = static_cast<std::size_t>(carry);
    carry -= static_cast<double>(n);
    const Vec3 &a = points[triangles[t][0]], &b = points[triangles[t][1]], &c = points[triangles[t][2]];
    for (std::size_t i = 0; i < n; ++i) {
      double u = unit(rng), v = unit(rng);
      if (u + v > 1) {
        u = 1 - u;
        v = 1 - v;
      }
      samples.push_back(a + u * (b - a) + v * (c - a));
    }
  }
  return samples;
}

SplitDistance distances_to(const std::vector<Vec3>& samples, const TriangleBVH& target, double threshold) {
  struct Sum {
    double sum = 0, sum2 = 0, max = 0;
    double near_sum = 0, near_sum2 = 0, near_max = 0;
    std::size_t near = 0;
  };
  const Sum s = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, samples.size(), 1024), Sum{},
      [&](const tbb::blocked_range<std::size_t>& r, Sum acc) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          const double d2 = target.closest_point(samples[i]).squared_distance;
          const double d = std::sqrt(d2);
          acc.sum += d;
          acc.sum2 += d2;
          acc.max = std::max(acc.max, d);
          if (d <= threshold) {
            ++acc.near;
            acc.near_sum += d;
            acc.near_sum2 += d2;
            acc.near_max = std::max(acc.near_max, d);
          }
        }
        return acc;
      },
      [](Sum x, const Sum& y) {
        x.sum += y.sum;
        x.sum2 += y.sum2;
        x.max = std::max(x.max, y.max);
        x.near += y.near;
        x.near_sum += y.near_sum;
        x.near_sum2 += y.near_sum2;
        x.near_max = std::max(x.near_max, y.near_max);
        return x;
      });
  auto stats = [](std::size_t n, double sum, double sum2, double max) {
    DistanceStats out;
    out.samples = n;
    if (n > 0) {
      out.mean = sum / n;
      out.rms = std::sqrt(sum2 / n);
      out.max = max;
    }
    return out;
  };
  SplitDistance out;
  out.threshold = threshold;
  out.all = stats(samples.size(), s.sum, s.sum2, s.max);
  out.near = stats(s.near, s.near_sum, s.near_sum2, s.near_max);
  out.fraction_beyond = samples.empty() ? 0.0 : 1.0 - static_cast<double>(s.near) / samples.size();
  return out;
}

SurfaceDistance surface_distance(const std::vector<Vec3>& result_points, const std::vector<Triangle>& result_triangles,
                                 const TriangleBVH& result_tree, const std::vector<Vec3>& source_points,
                                 const std::vector<Triangle>& source_triangles, const TriangleBVH& source_tree,
                                 double bbox_diagonal, double source_edge_length, double threshold,
                                 std::size_t samples_per_side) {
  auto count_for = [&](std::size_t triangles) {
    if (samples_per_side) return samples_per_side;
    return std::clamp<std::size_t>(20 * triangles, 100000, 2000000);
  };
  SurfaceDistance d;
  d.bbox_diagonal = bbox_diagonal;
  d.source_edge_length = source_edge_length;
  d.result_to_source =
      distances_to(sample_surface(result_points, result_triangles, count_for(result_triangles.size()), 11), source_tree, threshold);
  d.source_to_result =
      distances_to(sample_surface(source_points, source_triangles, count_for(source_triangles.size()), 13), result_tree, threshold);
  return d;
}

nlohmann::json to_json(const SurfaceDistance& d) {
  auto figures = [&](const DistanceStats& s) {
    auto rel = [&](double v) { return d.bbox_diagonal > 0 ? v / d.bbox_diagonal : 0.0; };
    auto rsd = [&](double v) { return d.source_edge_length > 0 ? v / d.source_edge_length : 0.0; };
    return nlohmann::json{{"samples", s.samples},
                          {"mean", s.mean},
                          {"rms", s.rms},
                          {"max", s.max},
                          {"mean_fraction_of_bbox_diagonal", rel(s.mean)},
                          {"rms_fraction_of_bbox_diagonal", rel(s.rms)},
                          {"max_fraction_of_bbox_diagonal", rel(s.max)},
                          {"rsd_mean", rsd(s.mean)},
                          {"rsd_rms", rsd(s.rms)},
                          {"rsd_max", rsd(s.max)}};
  };
  auto side = [&](const SplitDistance& s) {
    nlohmann::json j = figures(s.near);
    j["all_samples"] = figures(s.all);
    j["threshold"] = s.threshold;
    j["fraction_beyond_threshold"] = s.fraction_beyond;
    return j;
  };
  // Top level of each side: the samples within the threshold (surface that has a counterpart).
  return {{"result_to_source", side(d.result_to_source)},
          {"source_to_result", side(d.source_to_result)},
          {"bbox_diagonal", d.bbox_diagonal},
          {"source_average_edge_length", d.source_edge_length}};
}

}  // namespace simready::metrics
