// The last touch of a cut surface: its points that lie off the source move onto it where that
// lowers the UV error of the faces around them.
//
// The cut puts its crossings on the target's edges, chords that run inside a curved or creased
// surface; the second cut snaps points along edges; bisection puts midpoints on chords; and the
// remesh never moves its hard (seam) vertices. Near a sharp crease (spot's muzzle) such a point
// lies a fifth of a voxel or more off the source, and the closest-point map from its flat faces
// bends away from their linear UVs by a few texels on a dense map. Moving the point onto the
// source (the projection of the intermediate mesh in the paper's terms) straightens that map.
#pragma once

#include "simready/metrics/uv_fidelity.hpp"
#include "simready/uv/transfer.hpp"

#include <cstddef>
#include <functional>

namespace simready::uv {

struct OntoSourceOptions {
  /// Points farther than this from where they would go stay. Required (> 0).
  double reach = 0;
  /// Junctions (points where three or more charts meet) farther than this from the source's
  /// point where those charts meet stay (under reach: reach).
  double junction_reach = 0;
  /// Points closer than this to the source (a junction: to the point where its charts meet) stay.
  double min_offset = 0;
  /// Where no point may go (the clearance of a neighbouring part). Empty: anywhere.
  std::function<bool(const Vec3&)> keep_out_of;
};

/// Moves points of \p s that lie off the source onto it. A point inside one chart goes to the
/// closest point of that chart, a point on a seam between two charts to the closest point of the
/// source's seam edges between them (where the source there faces the surface's side: within 90
/// degrees, so not the far side of a thin sheet), a junction of three or more charts to the
/// closest source point where all of them meet (a seam snapped or collapsed past a corner of a
/// chart leaves the junction off it, and the faces there stretch across the chart's neighbours);
/// points of faces without UVs or on created surface stay. One point at a time, a move is
/// kept (whole, else halfway or a quarter of the way) only when the largest error at ten samples
/// (as metrics::sample_error counts it) of the faces around the point goes down and no face's
/// goes up, no face turns by more than 60 degrees (the remesh's limit), degenerates or gets an
/// angle under 10 degrees (or under its smallest before), and no UV triangle turns over. The
/// moved point's corners take the UVs of their charts there.
/// \pre s is a cut surface (chart per triangle, UVs per corner), \p atlas the one that cut it
/// \return the number of points moved; the caller verifies the surface again (a move changes
/// positions, which could in principle bring two far parts of the surface together).
std::size_t move_onto_source(const SourceAtlas& atlas, UVSurface& s, const metrics::UVFidelityOptions& fidelity,
                             const OntoSourceOptions& options);

}  // namespace simready::uv
