// Output triangles that run as chords over a sharp crease of the source: the crease becomes
// their edge (edges split on it, points moved onto it, edges flipped along it).
//
// Stage 1's surface approximates the source's creases at the scale of its voxels: a triangle of
// the output whose corners lie on the two faces of a sharp crease (the rim of a part thinner than
// a voxel, a fold of a low-poly cage) cuts through the inside of the crease. Its corners' UVs are
// right, but its linear UVs span both faces' maps, unrolled, over a triangle a fraction of their
// size: its UV density (UV area over 3D area, against its hosts') is two to four times its
// hosts' (on sofa_man, 273 of the 578 faces the figures find outside [0.5, 2] are such chords
// with every corner on the source), and its middle misses the map. With the crease an edge of
// the output, each triangle lies over one face.
#pragma once

#include "simready/metrics/uv_fidelity.hpp"
#include "simready/uv/transfer.hpp"

#include <cstddef>
#include <functional>
#include <vector>

namespace simready::uv {

struct CreaseOptions {
  /// Source edges inside one chart (UVs continuous across them) whose faces turn by at least
  /// this much are creases.
  double min_degrees = 40;
  /// A point moves onto a crease within this fraction of its shortest edge.
  double reach_fraction = 0.5;
  /// An edge crossing a crease closer to an end than this fraction of its length moves that end
  /// onto the crease instead of being split (as the cut's snap ratio).
  double snap_ratio = 0.2;
  /// Only around the triangles this selects (their edges, points and pairs): empty, all.
  std::function<bool(Index)> only_around;
  /// Broken triangles (the figures' broken faces; empty: judged on the grid below): no snap,
  /// move or flip touches one, and one is split only where that mends it.
  std::function<bool(Index)> broken;
  /// Where no point may go (the clearance of a neighbouring part). Empty: anywhere.
  std::function<bool(const Vec3&)> keep_out_of;
};

struct CreaseStats {
  std::size_t crease_edges = 0;  ///< of the source
  std::size_t split_edges = 0;
  std::size_t snapped_points = 0;
  std::size_t moved_points = 0;
  std::size_t flipped_edges = 0;
  /// Per triangle of the result: whether a split, snap, move or flip changed it, and the
  /// triangle of the input it is (or is a part of), so that a caller can judge the changed
  /// triangles against those they replaced.
  std::vector<char> changed;
  std::vector<Index> replaced;
};

/// Puts the source's creases (inside charts) into \p s where its triangles run over them as
/// chords, in three passes over the edges and points inside one chart (one UV at each end, not
/// on a seam, not on created surface):
/// 1. an edge whose ends lie on either side of a crease is split at the crease's point closest
///    to the crossing, or, within snap_ratio of an end, that end moves there; the triangles are
///    split along the new points (two split edges: the edge between their points runs along the
///    crease). A triangle is split only when each of its parts keeps its UV turn (and does not
///    turn against its host unless it did), covers at least 4 texels^2 of UV (on smaller ones
///    the half texel a corner may be off turns a face over or doubles its density), turns by
///    under 90 degrees from it, gets no angle under 10 degrees (or under its smallest) and no UV
///    error over the larger of its own and half a texel (a broken one: over half a texel);
/// 2. points within reach of a crease move onto it, closest first;
/// 3. an edge whose two opposite points lie on a crease, the new edge along it, is flipped.
/// A snap, move or flip touches no broken triangle (options.broken, or a UV error over the
/// figures' broken threshold at one of the points below) and is kept only when the largest
/// departure of the UV density
/// of the triangles it changes from their hosts' (|log ratio|, the ratio as the figures count
/// it, hosts under a grid of 21 points of each triangle) goes down and no more of them lie outside the
/// figures' band, no triangle's UV error at those points (as metrics::sample_error counts it)
/// rises above the larger of its own and half a texel (a flip's pair: their larger), no triangle
/// turns by more than 60 degrees, degenerates, gets an angle under 10 degrees (or under its
/// smallest before), turns over in UV or against its host (the figures' flip). Moved and new
/// points take the chart's UVs on the crease.
/// \pre s is a cut surface (chart per triangle, UVs per corner), \p atlas the one that cut it
/// \return what was done; the caller verifies the surface again (positions changed) and judges
/// the whole by the figures.
CreaseStats align_with_creases(const SourceAtlas& atlas, UVSurface& s, const metrics::UVFidelityOptions& fidelity,
                               const CreaseOptions& options);

}  // namespace simready::uv
