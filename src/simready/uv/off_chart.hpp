// Faces of a cut surface that reach off their chart at one corner (or two).
//
// Where seams converge (a source whose charts are single triangles, sofa_teeth, has a junction at
// every vertex), the cut's snaps and the remesh's seam collapses can leave a seam point on a
// neighbouring chart: a face of chart X then has two corners in X and one on the far side of
// X's seam with a chart Y, and the UVs over that corner come from X's map extended past its
// border (hundreds of texels off on an atlas of small charts). Cutting the face along the seam
// (Algorithm 1 of the paper, done once more on that face alone) mends it: the edge from the
// stray corner to the corner inside X only is split where it crosses the seam, the half on the stray
// corner's side takes chart Y, the other half keeps X (where the seam cuts the stray corner
// off, both its edges are split).
#pragma once

#include "simready/uv/transfer.hpp"

#include <cstddef>
#include <vector>

namespace simready::uv {

struct OffChartOptions {
  /// A point lies in a chart when the chart's closest point is at most this much farther than
  /// the source's closest point. Required (> 0); about a twentieth of a voxel.
  double tolerance = 0;
  /// A corner strays off a chart when the chart's closest point is this much farther than the
  /// source's (> tolerance; corners between the two leave their face alone, unless the face is
  /// known broken: kBrokenCandidate). About a quarter of a voxel.
  double stray_distance = 0;
  /// Splits closer than this fraction of the edge to one of its ends are not made (a sliver).
  double min_edge_fraction = 0.05;
};

struct OffChartResult {
  std::size_t faces = 0;   ///< faces split (the stray faces; their neighbours across the split edge too)
  std::size_t relabelled = 0;  ///< stray faces that lay wholly in another chart and took it
  /// Per face of the surface on return: the candidate whose change made or changed it (its own
  /// index for a relabelled face or a split one's first half; kNone: as it was).
  std::vector<Index> origin;
};

/// candidates[t] for a face known broken (its measured UVs miss the source's): a corner of it
/// off its chart by more than the tolerance counts as stray. Other candidates are flagged 1:
/// the faces at seam points, most of which are right, whose corners count as stray only
/// beyond stray_distance. (sofa_teeth: a face of one tooth, 43 texels off, with one corner 0.19
/// and one 0.296 voxel off its chart, neither beyond stray_distance.)
constexpr char kBrokenCandidate = 2;

/// Splits the faces of \p s flagged in \p candidates that reach off their chart X at a corner: when
/// a corner lies clearly off X (the stray corner) and it and one other corner lie in a chart Y (the
/// far side of X's seam) while the third corner q lies in X and not in Y, the edge from q to the
/// stray corner is split where it crosses the seam (the point as near X as Y, by bisection along
/// the edge; kept when it lies in both within the tolerance and not within min_edge_fraction of an
/// end), the half with the stray corner takes Y and the UVs of Y's map, the other keeps X; the face
/// across that edge is split at the same point and keeps its chart, its new corner taking its
/// chart's UV there. A stray face wholly inside another chart takes that chart instead. Positions
/// do not change (the new points lie on the edges), so neither do the surface's intersections,
/// distance or volume; seam_edges are rebuilt. With two corners off X (the second one in Y) the
/// half on q's side keeps the second one off X, with the split point on the seam: called again, it
/// is cut the same way. With the other two corners in X only (the seam cuts the stray corner
/// off), both edges to the stray corner are split so, and the triangle at the stray corner takes
/// Y. Faces without UVs, on created surface or next to a face already changed stay.
/// \pre s is a closed cut surface (two faces per edge, chart per face), \p atlas the one that cut it,
///      candidates.size() == s.triangles.size()
OffChartResult split_off_chart_corners(const SourceAtlas& atlas, UVSurface& s, const std::vector<char>& candidates,
                                       const OffChartOptions& options);

}  // namespace simready::uv
