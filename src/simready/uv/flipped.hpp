// UV triangles turned against the source face they lie over, given one source face's own map.
//
// A triangle of a few texels over a crease or a fold of the source can carry corners whose UVs
// are each within a texel or two of the source's, yet turn the wrong way: its corners' closest
// points on the source crossed over each other. One source face's affine map, extended to the
// triangle's corners (the "same host primitive" rule of the paper, §4.4), turns it the way that
// face turns as seen from the triangle (mirrored over the back of a sheet, as it must be there)
// and moves its corners by about what they were off.
#pragma once

#include "simready/uv/transfer.hpp"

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

}  // namespace simready::uv
