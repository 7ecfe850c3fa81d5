#include "simready/pipeline/verify.hpp"

#include "simready/mesh/intersections.hpp"
#include "simready/metrics/triangle_quality.hpp"
#include "simready/tet/tetgen_check.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace simready::pipeline {

nlohmann::json verify_topology(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles, bool* ok) {
  const TopologyStats t = analyze_topology(triangles, points.size());
  const std::vector<char> degenerate = degenerate_triangles(points, triangles);
  double volume6 = 0;
  for (const Triangle& tri : triangles) volume6 += points[tri[0]].dot(points[tri[1]].cross(points[tri[2]]));
  const auto degenerate_count = static_cast<std::size_t>(std::count(degenerate.begin(), degenerate.end(), 1));
  *ok = !triangles.empty() && t.boundary_edges == 0 && t.non_manifold_edges == 0 && t.non_manifold_vertices == 0 &&
        t.inconsistent_edges == 0 && degenerate_count == 0 && volume6 > 0;
  return {{"triangles", triangles.size()},
          {"points", points.size()},
          {"components", t.components},
          {"boundary_edges", t.boundary_edges},
          {"non_manifold_edges", t.non_manifold_edges},
          {"non_manifold_vertices", t.non_manifold_vertices},
          {"inconsistently_oriented_edges", t.inconsistent_edges},
          {"degenerate_triangles", degenerate_count},
          {"genus", t.genus ? nlohmann::json(*t.genus) : nlohmann::json(nullptr)},
          {"enclosed_volume", volume6 / 6.0},
          {"oriented_outward", volume6 > 0}};
}

SurfaceVerification verify_surface(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles, bool run_tetgen) {
  SurfaceVerification out;
  bool topo_ok = false;
  out.verification = verify_topology(points, triangles, &topo_ok);
  const std::size_t self = intersecting_triangle_pairs(points, triangles).size();
  out.verification["self_intersecting_pairs"] = self;
  out.quality = metrics::to_json(metrics::triangle_quality(points, triangles));
  if (!topo_ok) out.failures.push_back("not a closed, consistently oriented 2-manifold");
  if (self > 0) out.failures.push_back(fmt::format("{} self-intersecting triangle pairs", self));
  if (run_tetgen && out.failures.empty()) {
    const tet::TetgenCheck tc = tet::tetgen_accepts(points, triangles);
    out.tetgen_seconds = tc.seconds;
    out.verification["tetgen"] = {{"accepted", tc.accepted}, {"tetrahedra", tc.tetrahedra}, {"message", tc.message}, {"seconds", tc.seconds}};
    if (!tc.accepted) out.failures.push_back("TetGen refused it: " + tc.message);
  }
  out.verification["simulation_ready"] = out.failures.empty();
  return out;
}

}  // namespace simready::pipeline
