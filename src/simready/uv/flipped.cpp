#include "simready/uv/flipped.hpp"

#include <algorithm>

namespace simready::uv {

std::vector<Index> take_source_face_maps(const SourceAtlas& atlas, UVSurface& s,
                                         const std::vector<std::pair<Index, Index>>& faces, double max_move) {
  std::vector<Index> changed;
  for (const auto& [t, source] : faces) {
    if (!s.has_uv(t) || !atlas.has_uv(source) || atlas.chart(source) != s.chart[t]) continue;
    std::array<Vec2, 3> mapped;
    double moved = 0;
    for (int k = 0; k < 3; ++k) {
      mapped[k] = atlas.uv_extended(source, s.points[s.triangles[t][k]]);
      moved = std::max(moved, (mapped[k] - s.uvs[t][k]).norm());
    }
    if (moved > max_move) continue;
    s.uvs[t] = mapped;
    changed.push_back(t);
  }
  return changed;
}

}  // namespace simready::uv
