// `simready check`: simready's own verification and fidelity figures for any surface mesh, such
// as a peer tool's output (Blender's voxel remesh, CGAL's alpha wrap), so that every tool is
// measured by the same checker: per part, closed 2-manifold, self-intersections, intersections
// between parts, triangle quality, TetGen, and — against a source — the distance to it and the
// UV error in texels.
#pragma once

#include "simready/mesh/mesh.hpp"

#include <nlohmann/json.hpp>

namespace simready::pipeline {

struct CheckOptions {
  bool run_tetgen = true;
  double texture_size = 0;     ///< texels per UV unit; 0: the source material's texture, else 1024
  bool texture_clamps = false; ///< see metrics::UVFidelityOptions::texture_repeats
  /// Source faces this much farther than the closest still match a UV sample; 0: a quarter of
  /// the voxel simready's default resolution (256 along the longest side) would have.
  double match_tolerance = 0;
  /// Area-uniform UV samples per face on average (4 fixed ones besides); convert's default.
  double uv_samples = 4;
};

struct CheckResult {
  nlohmann::json report;  ///< parts[] and total, in the names convert's report uses
  bool simulation_ready = false;
};

/// Checks \p result (polygons are triangulated, coincident points welded). With \p source, also
/// the distance to it and, when both have UVs, the UV fidelity against its atlas.
/// \throw InputError when \p result has no faces
CheckResult check(const Mesh& result, const Mesh* source, const CheckOptions& options);

}  // namespace simready::pipeline
