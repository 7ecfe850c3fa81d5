#include "simready/uv/flipped.hpp"

#include <algorithm>
#include <limits>

namespace simready::uv {

std::vector<Index> take_source_face_maps(const SourceAtlas& atlas, UVSurface& s,
                                         const std::vector<std::pair<Index, Index>>& faces, double max_move) {
  std::vector<Index> changed;
  for (const auto& [t, source] : faces) {
    if (!s.has_uv(t) || !atlas.has_uv(source) || atlas.chart(source) != s.chart[t]) continue;
    const Triangle& f = s.triangles[t];
    const Vec3 &a = s.points[f[0]], &b = s.points[f[1]], &c = s.points[f[2]];
    const Vec3 n = (b - a).cross(c - a).normalized();
    // The way the source face's map turns the face, as seen from it (reversed over its back).
    const bool turn = (atlas.uv_area2(source) > 0) == (atlas.normal(source).dot(n) > 0);
    // Candidates: the source face, and the chart's faces closest to the face's corners and centroid
    // (a face reaching over a crease of a coarse source lies over several, whose maps differ).
    std::array<Index, 5> candidates = {source, kNone, kNone, kNone, kNone};
    const std::array<Vec3, 4> at = {a, b, c, (a + b + c) / 3.0};
    for (int k = 0; k < 4; ++k) candidates[k + 1] = atlas.locate(at[k], n, s.chart[t]).triangle;
    double least = std::numeric_limits<double>::infinity();
    std::array<Vec2, 3> best;
    for (const Index g : candidates) {
      if (g == kNone || !atlas.has_uv(g) || atlas.chart(g) != s.chart[t]) continue;
      if (((atlas.uv_area2(g) > 0) == (atlas.normal(g).dot(n) > 0)) != turn) continue;
      std::array<Vec2, 3> mapped;
      double moved = 0;
      for (int k = 0; k < 3; ++k) {
        mapped[k] = atlas.uv_extended(g, s.points[f[k]]);
        moved = std::max(moved, (mapped[k] - s.uvs[t][k]).norm());
      }
      if (moved < least && signed_area2(mapped[0], mapped[1], mapped[2]) != 0) least = moved, best = mapped;
    }
    if (least > max_move) continue;
    s.uvs[t] = best;
    changed.push_back(t);
  }
  return changed;
}

}  // namespace simready::uv
