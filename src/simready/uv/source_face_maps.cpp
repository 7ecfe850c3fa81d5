#include "simready/uv/source_face_maps.hpp"

#include <algorithm>
#include <limits>
#include <map>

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

std::vector<Index> take_best_source_face_maps(const SourceAtlas& atlas, UVSurface& s, const std::vector<Index>& faces,
                                              const FaceUVError& error) {
  std::vector<Index> changed;
  for (const Index t : faces) {
    if (t >= s.triangles.size() || !s.has_uv(t) || s.chart[t] == kNone) continue;
    const Triangle& f = s.triangles[t];
    const Vec3 &a = s.points[f[0]], &b = s.points[f[1]], &c = s.points[f[2]];
    const Vec3 n = (b - a).cross(c - a).normalized();
    if (!n.allFinite()) continue;
    std::array<Index, 7> candidates;
    const std::array<Vec3, 7> at = {a, b, c, 0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a), (a + b + c) / 3.0};
    for (int k = 0; k < 7; ++k) candidates[k] = atlas.locate(at[k], n, s.chart[t]).triangle;
    std::sort(candidates.begin(), candidates.end());
    double least = error(t, s.uvs[t]);
    std::array<Vec2, 3> best;
    bool found = false;
    for (int i = 0; i < 7; ++i) {
      const Index g = candidates[i];
      if ((i > 0 && g == candidates[i - 1]) || g == kNone || !atlas.has_uv(g) || atlas.chart(g) != s.chart[t]) continue;
      if (!(atlas.normal(g).dot(n) > 0)) continue;  // seen from its back, its map would turn the face over
      std::array<Vec2, 3> mapped;
      for (int k = 0; k < 3; ++k) mapped[k] = atlas.uv_extended(g, s.points[f[k]]);
      if (signed_area2(mapped[0], mapped[1], mapped[2]) == 0) continue;
      const double e = error(t, mapped);
      if (e < least) least = e, best = mapped, found = true;
    }
    if (!found) continue;
    s.uvs[t] = best;
    changed.push_back(t);
  }
  if (!changed.empty()) s.seam_edges = seam_edges_of(s);
  return changed;
}

std::vector<std::pair<Index, Index>> seam_edges_of(const UVSurface& s) {
  std::map<std::pair<Index, Index>, std::array<Index, 3>> two;  // the triangles at each edge (a third: not manifold)
  for (Index t = 0; t < s.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const Index a = s.triangles[t][k], b = s.triangles[t][(k + 1) % 3];
      auto& slot = two.try_emplace({std::min(a, b), std::max(a, b)}, std::array<Index, 3>{kNone, kNone, kNone}).first->second;
      slot[slot[0] == kNone ? 0 : slot[1] == kNone ? 1 : 2] = t;
    }
  auto uv_of = [&](Index t, Index v) {
    for (int k = 0; k < 3; ++k)
      if (s.triangles[t][k] == v) return s.uvs[t][k];
    return s.uvs[t][0];
  };
  std::vector<std::pair<Index, Index>> seams;
  for (const auto& [e, tt] : two) {
    if (tt[1] == kNone || tt[2] != kNone) continue;
    bool seam = s.chart[tt[0]] != s.chart[tt[1]];
    for (const Index v : {e.first, e.second}) seam = seam || (uv_of(tt[0], v) - uv_of(tt[1], v)).norm() > 1e-9;
    if (seam) seams.push_back(e);
  }
  return seams;
}

}  // namespace simready::uv
