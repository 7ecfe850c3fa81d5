// Verification of closed output surfaces: what "simulation ready" means, in one place, for
// convert's own parts and for any mesh `simready check` is given (a peer tool's output).
#pragma once

#include "simready/mesh/topology.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace simready::pipeline {

/// Topology of one surface (no TetGen): boundary and non-manifold edges/vertices, orientation
/// consistency, degenerate triangles, components, genus, enclosed volume and outward orientation.
/// \p ok is set to whether it is a closed, consistently and outward oriented 2-manifold without
/// degenerate triangles.
nlohmann::json verify_topology(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles, bool* ok);

struct SurfaceVerification {
  nlohmann::json verification;  ///< topology + self_intersecting_pairs + tetgen + simulation_ready
  nlohmann::json quality;       ///< triangle angles and edge lengths
  std::vector<std::string> failures;
  double tetgen_seconds = 0;
  bool ready() const { return failures.empty(); }
};

/// The topology, exact self-intersections (CGAL), triangle quality and, when \p run_tetgen and
/// the rest passed, TetGen (-pY) as the final judge.
SurfaceVerification verify_surface(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles, bool run_tetgen);

}  // namespace simready::pipeline
