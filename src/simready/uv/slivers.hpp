// Slivers left by the cut: the second cut_along_seams on a remeshed surface snaps vertices onto
// seams and splits the few triangles that straddle one again, and nothing remeshes after it, so
// a handful of needles (a tiny edge) and caps (an angle near 180 degrees) stay; a finite element
// solver feels every one. They are removed by the two local operations of a remesher that leave
// the UV map alone: flipping an edge inside a chart (the four corners keep their UVs),
// collapsing a tiny edge into an endpoint that stays where it is, and moving a vertex over its
// own triangles (inside a chart) or along its seam (Botsch and Kobbelt, "A Remeshing Approach to
// Multiresolution Modeling", SGP 2004), with the UV of the point it lands on; only where no
// triangle folds, in space or in UV, and the worst angle involved grows.
#pragma once

#include "simready/uv/transfer.hpp"

#include <cstddef>
#include <functional>

namespace simready::uv {

struct SliverOptions {
  /// Triangles with a smaller angle are worked on.
  double min_angle_degrees = 15;
  /// A collapse or flip is refused when it turns a triangle's normal by more than this.
  double max_normal_turn_degrees = 20;
  /// A seam vertex may be collapsed along its seam only when it lies this close (UV units, on
  /// each side) to the chord that replaces its two seam edges, so the seam keeps its place in
  /// the atlas. 0: seam vertices are never removed.
  double seam_uv_tolerance = 0;
  /// Only edges shorter than this are collapsed (a needle's tiny edge; the surface moves by no
  /// more). 0: no collapses.
  double max_collapse_length = 0;
  int max_passes = 8;
  /// Whether a point of the surface (with the surface's normal there) lies outside a chart of the
  /// source: farther from it than the source's closest surface by more than a tolerance. When
  /// set, no flip, collapse or move may make a triangle with a point of its inside (its centroid
  /// or a point halfway from there to a corner) outside its chart: the cut's seam points lie on
  /// a chord of the source's seam where it bends between them, and a triangle reaching over the
  /// bend takes the other chart's surface with its own UVs (hundreds of texels off).
  std::function<bool(const Vec3&, const Vec3&, Index)> outside_chart;
};

struct SliverStats {
  std::size_t flips = 0, collapses = 0, seam_collapses = 0, moves = 0;
  std::size_t slivers_before = 0, slivers_after = 0;  ///< triangles under min_angle_degrees
};

/// Flips and collapses away slivers of \p surface in place, keeping every chart, every corner
/// UV of the triangles that remain, the seams (a seam vertex is removed only along its seam,
/// within options.seam_uv_tolerance) and the created flags.
/// \pre surface is a closed, oriented 2-manifold triangle mesh (as cut_along_seams returns);
///      seam_edges lists its chart borders.
SliverStats remove_slivers(UVSurface& surface, const SliverOptions& options);

}  // namespace simready::uv
