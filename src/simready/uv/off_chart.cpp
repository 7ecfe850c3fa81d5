#include "simready/uv/off_chart.hpp"

#include "simready/uv/source_atlas.hpp"

#include <algorithm>
#include <array>
#include <map>
#include <stdexcept>
#include <utility>

namespace simready::uv {

OffChartResult split_off_chart_corners(const SourceAtlas& atlas, UVSurface& s, const std::vector<char>& candidates,
                                       const OffChartOptions& options) {
  if (!(options.tolerance > 0) || !(options.stray_distance > options.tolerance))
    throw std::invalid_argument("split_off_chart_corners: need 0 < tolerance < stray_distance");
  if (candidates.size() != s.triangles.size())
    throw std::invalid_argument("split_off_chart_corners: one candidate flag per triangle expected");
  OffChartResult result;
  auto& P = s.points;
  auto& T = s.triangles;
  const std::size_t nt = T.size();
  auto key = [](Index a, Index b) { return std::make_pair(std::min(a, b), std::max(a, b)); };
  // Edge -> (triangle, corner of the edge's start) on both sides.
  std::map<std::pair<Index, Index>, std::array<std::pair<Index, int>, 2>> edges;
  for (Index t = 0; t < nt; ++t) {
    if (!candidates[t]) continue;
    for (int k = 0; k < 3; ++k) edges.try_emplace(key(T[t][k], T[t][(k + 1) % 3]), std::array<std::pair<Index, int>, 2>{{{kNone, 0}, {kNone, 0}}});
  }
  for (Index t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k)
      if (auto it = edges.find(key(T[t][k], T[t][(k + 1) % 3])); it != edges.end())
        it->second[it->second[0].first == kNone ? 0 : 1] = {t, k};
  const std::vector<Vec3> normals = vertex_normals(P, T);
  auto in_chart = [&](const Vec3& x, const Vec3& n, Index chart) {
    const Host h = atlas.locate(x, n, chart);
    return h.found() && atlas.chart(h.triangle) == chart && h.distance <= atlas.locate(x, n).distance + options.tolerance;
  };
  auto chart_uv = [&](const Vec3& x, const Vec3& n, Index chart) { return atlas.uv_at(atlas.locate(x, n, chart)); };
  auto usable = [&](Index t) { return s.has_uv(t) && !s.created[t] && s.chart[t] != kNone; };
  std::vector<char> touched(nt, 0);
  result.origin.assign(nt, kNone);
  std::vector<Index> near;
  // Faces with one corner off their chart first: a face with two, cut first, would take the
  // edge a neighbour's one-corner cut needs and leave its own q side for a later call.
  // Pass 0's findings: 1 a face off at two corners (for pass 1), 2 a face whose stray corner the
  // seam cuts off (for pass 2: its two cuts would take the edges of two neighbours).
  std::vector<char> later(nt, 0);
  for (int pass = 0; pass < 3; ++pass) {
    for (Index t = 0; t < nt; ++t) {
      if (!candidates[t] || touched[t] || !usable(t) || (pass > 0 && later[t] != pass)) continue;
      const Index X = s.chart[t];
      const Triangle f = T[t];
      const Vec3 face_normal = (P[f[1]] - P[f[0]]).cross(P[f[2]] - P[f[0]]).normalized();
      // Per corner: in X, and clearly off X (off it at all, for a face known broken); the stray
      // corner is the first off it.
      const double stray_distance = candidates[t] == kBrokenCandidate ? options.tolerance : options.stray_distance;
      std::array<bool, 3> in_x;
      int kb = -1;
      for (int k = 0; k < 3; ++k) {
        const Host h = atlas.locate(P[f[k]], normals[f[k]], X);
        const double source = atlas.locate(P[f[k]], normals[f[k]]).distance;
        in_x[k] = h.found() && atlas.chart(h.triangle) == X && h.distance <= source + options.tolerance;
        if (!in_x[k] && kb < 0 && (!h.found() || h.distance > source + stray_distance)) kb = k;
      }
      const int out = 3 - static_cast<int>(std::count(in_x.begin(), in_x.end(), true));
      if (kb < 0) continue;
      if (pass == 0 && out == 2) later[t] = 1;
      const Vec3& c = P[f[kb]];
      near.clear();
      atlas.hosts_within(c, atlas.locate(c, normals[f[kb]]).distance + options.tolerance, near);
      std::vector<Index> charts;
      for (Index h : near)
        if (atlas.chart(h) != kNone && atlas.chart(h) != X) charts.push_back(atlas.chart(h));
      std::sort(charts.begin(), charts.end());
      charts.erase(std::unique(charts.begin(), charts.end()), charts.end());
      for (const Index Y : charts) {
        if (!in_chart(c, normals[f[kb]], Y)) continue;
        const int ka = (kb + 1) % 3, kc = (kb + 2) % 3;
        const bool a_in_y = in_chart(P[f[ka]], normals[f[ka]], Y), b_in_y = in_chart(P[f[kc]], normals[f[kc]], Y);
        if (a_in_y && b_in_y) {  // the whole face lies in Y
          s.chart[t] = Y;
          for (int k = 0; k < 3; ++k) s.uvs[t][k] = chart_uv(P[f[k]], normals[f[k]], Y);
          touched[t] = 1;
          result.origin[t] = t;
          ++result.relabelled;
          break;
        }
        // Where the seam cuts the stray corner off (the other two in X only), both its edges
        // cross the seam: the first cut leaves the half with the stray corner in X, a face off X
        // at one corner with the new point on the seam, and the second cuts that half.
        const bool corner_cut = !a_in_y && !b_in_y && out == 1;
        if ((a_in_y == b_in_y && !corner_cut) || (pass == 0 && out == 2)) continue;
        if (corner_cut && pass == 0) {
          later[t] = 2;
          continue;
        }
        // Where the edge crosses the seam: the points as close to X as to Y (the seam's own
        // projection, not the tolerance's edge).
        auto nearer_x = [&](const Vec3& x) {
          const Host hx = atlas.locate(x, face_normal, X), hy = atlas.locate(x, face_normal, Y);
          return hx.found() && (!hy.found() || hx.distance <= hy.distance);
        };
        // Face (x, y, z) with the split edge x-y at corner k: (x, m, z) and (m, y, z).
        auto split_face = [&](Index face, int k, Index mi, Index chart_x, Index chart_y) {
          const Triangle old = T[face];
          const std::array<Vec2, 3> old_uv = s.uvs[face];
          Triangle first = old, second = old;
          first[(k + 1) % 3] = mi;
          second[k] = mi;
          auto uvs_in = [&](const Triangle& g, Index chart) {
            std::array<Vec2, 3> uv;
            for (int i = 0; i < 3; ++i) {
              const Index v = g[i];
              const int was = static_cast<int>(std::find(old.begin(), old.end(), v) - old.begin());
              if (was < 3 && (chart == s.chart[face] || chart == kNone)) {
                uv[i] = old_uv[was];
              } else if (chart != kNone) {
                uv[i] = chart_uv(P[v], v == mi ? face_normal : normals[v], chart);
              } else {  // the new point of a face without a chart: along the edge
                const Index x = old[k], y = old[(k + 1) % 3];
                const double w = (P[mi] - P[x]).norm() / std::max((P[y] - P[x]).norm(), 1e-300);
                uv[i] = (1 - w) * old_uv[k] + w * old_uv[(k + 1) % 3];
              }
            }
            return uv;
          };
          const std::array<Vec2, 3> first_uv = uvs_in(first, chart_x), second_uv = uvs_in(second, chart_y);
          T[face] = first;
          s.uvs[face] = first_uv;
          const char created = s.created[face];
          s.chart[face] = chart_x;
          T.push_back(second);
          s.uvs.push_back(second_uv);
          s.chart.push_back(chart_y);
          s.created.push_back(created);
          touched[face] = 1;
          touched.push_back(1);
          result.origin[face] = t;
          result.origin.push_back(t);
        };
        // Splits the edge q -> stray of \p face (t or a half of it) where it crosses the seam, and
        // the face across it; the half of \p face with the stray corner takes Y when
        // \p stray_half_in_y, else X. \return that half, or kNone when the edge is not cut.
        auto cut_edge = [&](Index face, Index q, Index stray, bool stray_half_in_y) -> Index {
          const auto& sides = edges.at(key(q, stray));  // filled with t's edges, before any split
          const auto [u, ku] = sides[0].first == t ? sides[1] : sides[0];
          if (u == kNone || touched[u]) return kNone;
          if (!nearer_x(P[q]) || nearer_x(P[stray])) return kNone;
          double inside = 0, outside = 1;
          for (int i = 0; i < 40; ++i) {
            const double mid = 0.5 * (inside + outside);
            (nearer_x(P[q] + mid * (P[stray] - P[q])) ? inside : outside) = mid;
          }
          const double at = 0.5 * (inside + outside);
          if (at < options.min_edge_fraction || at > 1 - options.min_edge_fraction) return kNone;
          const Vec3 m = P[q] + at * (P[stray] - P[q]);
          if (!in_chart(m, face_normal, X) || !in_chart(m, face_normal, Y)) return kNone;
          const Index mi = static_cast<Index>(P.size());
          P.push_back(m);
          // In the face the edge runs q -> stray or stray -> q.
          int kt = 0;
          while (key(T[face][kt], T[face][(kt + 1) % 3]) != key(q, stray)) ++kt;
          const bool from_q = T[face][kt] == q;
          const Index stray_chart = stray_half_in_y ? Y : X;
          split_face(face, kt, mi, from_q ? X : stray_chart, from_q ? stray_chart : X);
          const Index stray_half = from_q ? static_cast<Index>(T.size() - 1) : face;
          const Index cu = s.chart[u];
          if (usable(u) && cu == X) {
            // The face across reaches the stray corner from X too: its half there takes Y when
            // its third corner lies in Y as well.
            const Index w = T[u][(ku + 2) % 3];
            const bool w_in_y = in_chart(P[w], normals[w], Y);
            const bool starts_at_stray = T[u][ku] == stray;
            split_face(u, ku, mi, starts_at_stray && w_in_y ? Y : X, !starts_at_stray && w_in_y ? Y : X);
          } else if (usable(u)) {
            split_face(u, ku, mi, cu, cu);
          } else {
            split_face(u, ku, mi, kNone, kNone);
            s.chart[u] = s.chart.back() = cu;
          }
          result.faces += 2;
          return stray_half;
        };
        const Index stray = f[kb];
        if (corner_cut) {
          const Index half = cut_edge(t, f[ka], stray, false);
          if (half == kNone) continue;
          cut_edge(half, f[kc], stray, true);
          break;
        }
        // q: the corner in X only; the edge from it to the stray corner leaves X somewhere. With
        // two corners off X the other one lies in Y: the half on q's side keeps one of them, and
        // the next round cuts it (a stray corner, the other two in X and on the seam).
        const int kq = a_in_y ? kc : ka;
        if (!in_x[kq] || out > 2) continue;
        if (cut_edge(t, f[kq], stray, true) == kNone) continue;
        break;
      }
    }
  }
  if (result.faces + result.relabelled > 0) {
    // The seams where the charts now meet.
    std::map<std::pair<Index, Index>, std::array<Index, 2>> charts_at;
    for (Index t = 0; t < T.size(); ++t)
      for (int k = 0; k < 3; ++k) {
        auto& slot = charts_at.try_emplace(key(T[t][k], T[t][(k + 1) % 3]), std::array<Index, 2>{kNone, kNone}).first->second;
        slot[slot[0] == kNone ? 0 : 1] = s.chart[t] == kNone ? kNone - 1 : s.chart[t];
      }
    s.seam_edges.clear();
    for (const auto& [e, c] : charts_at)
      if (c[1] != kNone && c[0] != c[1]) s.seam_edges.push_back(e);
  }
  return result;
}

}  // namespace simready::uv
