// A local re-cut of single faces of a cut surface: each face tiled by the source triangles
// under it.
//
// The cut (Algorithm 1 of the paper, cut_along_seams) finds seams by bisection along the target's
// edges and the off-chart split mends a face that strays over one seam; where several charts
// meet under one face (a junction of three or more: on sofa_teeth, whose charts are single
// triangles, every source vertex is one) a face can still span three charts, its corners each in
// a different pair of them, and its UVs, from one chart's map, run hundreds of texels off over
// the others. Here such a face is cut by the source itself: the source triangles under it,
// projected onto its plane, clip it into convex pieces (Sutherland and Hodgman's polygon
// clipping, "Reentrant polygon clipping", CACM 17(1), 1974), each piece is triangulated and
// takes the affine map of its own source triangle (the same-host-primitive rule of the paper),
// and the faces across its edges are split at the points the pieces put there, keeping their
// own UVs (linear along the edge, so their map does not change). New points lie on the face, so
// the surface's positions, volume, distance and intersections do not change.
//
// Where the source under a face is turned away from it (over the rim of a part thinner than a
// voxel, a fold), so that projected onto its plane it does not tile it, the pieces are the
// face's parts closest to each source triangle near it instead (its closest-point partition, in
// the spirit of a Voronoi diagram of the source's triangles restricted to the face), each mapped
// by the orthogonal projection onto its triangle's plane: the UVs the closest-point map gives
// there.
#pragma once

#include "simready/uv/transfer.hpp"

#include <cstddef>
#include <vector>

namespace simready::uv {

struct RecutOptions {
  /// Source triangles count as under the face where they lie within this distance of its plane
  /// (along its normal) over their piece. Required (> 0); about half a voxel.
  double tolerance = 0;
  /// Piece corners closer than this fraction of the face's shortest edge to a face corner, to a
  /// face edge or to each other are one point (no needles from near-coincident seams).
  double weld_fraction = 0.05;
  /// Source triangles turned more than this from the face are not under it (the far wall of a
  /// thin part, a crease's other side).
  double max_turn_degrees = 60;
  /// Where the projected source does not tile a face, cut it by its closest points (see
  /// recut_faces).
  bool closest_point_pieces = true;
  /// A tiling by closest points with a triangle whose smallest angle is under this (and under the
  /// face's own), in the face or in a face across split by it, is not taken (degrees; 0: any).
  /// The projected source's tilings are taken as they come: over a junction of tiny charts they
  /// mend faces hundreds of texels off (sofa_teeth) with slivers of a tenth of a degree.
  double min_angle_degrees = 0;
  /// Cut by its closest points, the parts of a face no source triangle takes whose centroids'
  /// closest source points lie on a rim within this reach (the face straddles the rim of a hole
  /// stage 1 capped) are taken too, each by the source triangle that point lies on, that
  /// triangle's map extended; their triangles past the rim as the figures judge it (beyond_rim,
  /// wholly_past_rim) are created surface (kCreatedRim). 0: not taken (the face is refused, its
  /// pieces short of it).
  double rim_reach = 0;
};

struct RecutResult {
  std::size_t faces = 0;       ///< faces re-cut
  std::size_t neighbours = 0;  ///< faces split because a re-cut face put points on their edge
  std::size_t relabelled = 0;  ///< faces wholly over one source triangle, given its map (not split)
  std::size_t refused = 0;     ///< faces the source under them did not tile cleanly (left as they were)
  /// The refused by why: no source triangle near the face's plane and turned less than
  /// max_turn_degrees under it (`no_source`), one such triangle covering only part of it
  /// (`uncovered`), pieces that do not tile it (`untiled`), a tiling by closest points with
  /// triangles sharper than RecutOptions::min_angle_degrees and no other (`slivers`; counted
  /// when the face was tried by its closest points first), a point on an edge without a face across
  /// running it the other way (`open_edge`).
  std::size_t refused_no_source = 0, refused_uncovered = 0, refused_untiled = 0, refused_slivers = 0,
              refused_open_edge = 0;
  /// Of the faces re-cut or relabelled, those tiled by their closest points (see recut_faces).
  std::size_t closest_point = 0;
  /// Of those, the faces with parts past a rim of the source (RecutOptions::rim_reach).
  std::size_t past_rim = 0;
  /// Per triangle of the surface on return: the candidate face whose re-cut made or split it
  /// (kNone: as it was).
  std::vector<Index> origin;
  /// Per triangle on return: 1 for the parts of a face split across a re-cut face's edge (their
  /// UVs as before: an error found in them was there before, in a part the figures' samples of
  /// the whole face can miss).
  std::vector<char> split_across;
};

/// Re-cuts the faces listed in \p faces (triangle indices of \p s, worst first), each replaced by
/// the pieces the source triangles under it clip it into; a face wholly over one source triangle
/// takes that triangle's map instead. Where source triangles under the face overlap (layers of
/// the source within the tolerance of the face: a pleat, a doubled sheet), the nearer one's
/// piece stays and one overlapping it is dropped. A face is left as it was and counted refused
/// (by why, see RecutResult) when the pieces do not tile it: no source triangle under it, their
/// area short of or beyond its own by 1e-6 of it, a piece's triangle turned over, a T-junction
/// between pieces, a point on an edge that is open or whose face across runs it the same way.
/// Where those pieces do not tile a face, with options.closest_point_pieces, it is cut by its
/// closest points instead: each source triangle near it (turned from it by at most 120
/// degrees, as the figures match) takes the part of it over the triangle (projected
/// orthogonally onto the triangle's plane) that lies nearer its plane than any other such
/// triangle's, and gives it its map by that projection (SourceAtlas::uv_extended), which is what
/// the closest-point map is there: the faces that chord the rim of a part thinner than a voxel
/// or a fold, over source turned away from them. Refused (by the projection's why) when those
/// do not tile it either. With options.rim_reach, where the closest-point pieces fall short of the
/// face and every part left has its centroid's closest source point on a rim (the face across a
/// hole's rim), each part is taken by the source triangle that point lies on, its map extended;
/// its triangles wholly past the rim (wholly_past_rim, or beyond_rim at their centroids) are
/// created surface (kCreatedRim).
/// Faces without UVs or on created surface are skipped, and so is a face next to one changed
/// already (left for a later call). seam_edges are rebuilt: edges between charts and edges whose
/// ends their two triangles give different UVs.
/// The faces in \p closest_points_first (sorted) try their closest points first, the projected
/// source where those do not tile them (a face whose projected pieces came out broken).
/// \pre s is a cut surface (at most two triangles per edge, a chart per triangle with UVs) and
///      \p atlas the one that cut it
/// \throw std::invalid_argument when options.tolerance is not positive
RecutResult recut_faces(const SourceAtlas& atlas, UVSurface& s, const std::vector<Index>& faces,
                        const RecutOptions& options, const std::vector<Index>& closest_points_first = {});

}  // namespace simready::uv
