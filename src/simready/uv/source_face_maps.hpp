// Faces of a cut surface given one source face's own UV map, extended to their corners (the
// "same host primitive" rule of the paper, §4.4), where the UVs their corners took disagree.
//
// - Flipped faces: a triangle of a few texels over a crease or a fold of the source can carry
//   corners whose UVs are each within a texel or two of the source's, yet turn the wrong way: its
//   corners' closest points on the source crossed over each other. One source face's map turns it
//   the way that face turns as seen from the triangle (mirrored over the back of a sheet, as it
//   must be there) and moves its corners by about what they were off.
// - Broken faces over a jump of the closest-point map inside one chart: where the level set
//   rounded a part thinner than a voxel, a face can span its rim, its corners projected onto
//   opposite sides that one chart maps far apart (a plate whose chart wraps it, a fin folded back
//   on itself); interpolated between them, its inside runs tens of texels off. Its corners lie
//   about as close to either side, so one side's map serves all of them.
#pragma once

#include "simready/uv/transfer.hpp"

#include <array>
#include <functional>
#include <utility>
#include <vector>

namespace simready::uv {

/// Gives each face of \p faces (a face of \p s and the source face it lies over, of its chart)
/// a source face's UV map extended to its corners (SourceAtlas::uv_extended): of that source face
/// and the chart's faces closest to its corners and centroid (a face over a crease of a coarse
/// source lies over several, whose maps differ), the one that turns it as the given one does and
/// moves its corners least, where that is no more than \p max_move (UV units). Only the face's own
/// corners change (its neighbours keep theirs: a step of at most max_move between them).
/// \pre every face index is one of s.triangles and has UVs, every source face one of atlas's
/// \return the faces changed, in the order given
std::vector<Index> take_source_face_maps(const SourceAtlas& atlas, UVSurface& s,
                                         const std::vector<std::pair<Index, Index>>& faces, double max_move);

/// The error of face t of a surface were its corners to take the UVs \p uvs (the caller's
/// measure: the largest error of samples over the face, say).
using FaceUVError = std::function<double(Index t, const std::array<Vec2, 3>& uvs)>;

/// Gives each face of \p faces the map of the one source face of its chart that \p error finds
/// best, among the chart's faces closest to its corners, its edges' midpoints and its centroid,
/// where that map makes the error smaller than the face's own UVs do; only source faces facing
/// the face's way count (the far side of a sheet would turn it over). Only the face's own corners change: its edges become seams of the output where its
/// neighbours' UVs differ, and s.seam_edges are rebuilt (see seam_edges_of).
/// \pre every face index is one of s.triangles
/// \return the faces changed, in the order given
std::vector<Index> take_best_source_face_maps(const SourceAtlas& atlas, UVSurface& s, const std::vector<Index>& faces,
                                              const FaceUVError& error);

/// The seams of a cut surface: its edges between two triangles of different charts, or whose
/// ends the two triangles give different UVs (sorted, each as (smaller point, larger point)).
std::vector<std::pair<Index, Index>> seam_edges_of(const UVSurface& s);

}  // namespace simready::uv
