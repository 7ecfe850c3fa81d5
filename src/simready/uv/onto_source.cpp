#include "simready/uv/onto_source.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace simready::uv {

std::size_t move_onto_source(const SourceAtlas& atlas, UVSurface& s, const metrics::UVFidelityOptions& fidelity,
                             const OntoSourceOptions& options) {
  const double reach = options.reach, min_offset = options.min_offset;
  const double junction_reach = std::max(reach, options.junction_reach);
  auto& P = s.points;
  const auto& T = s.triangles;
  const std::size_t nv = P.size();
  const PointTriangles rows = triangles_around_points(T, nv);
  const std::vector<std::uint32_t>& start = rows.start;
  const std::vector<Index>& around = rows.triangles;
  const std::vector<Vec3> normals = vertex_normals(P, T);
  // Where each point would go (none: stays).
  std::vector<Vec3> target(nv, Vec3::Zero());
  std::vector<char> has_target(nv, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nv, 256), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<Index> charts, near;
    std::vector<std::pair<std::pair<Index, Index>, Index>> edges;
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      if (start[v] == start[v + 1]) continue;
      charts.clear();
      bool usable = true;
      for (std::uint32_t i = start[v]; i < start[v + 1] && usable; ++i) {
        const Index t = around[i];
        usable = s.has_uv(t) && !s.created[t] && s.chart[t] != kNone;
        charts.push_back(s.chart[t]);
      }
      if (!usable) continue;
      std::sort(charts.begin(), charts.end());
      charts.erase(std::unique(charts.begin(), charts.end()), charts.end());
      const Vec3& x = P[v];
      // A junction may lie on the source and still off the point where its charts meet.
      if (charts.size() <= 2 && atlas.locate(x, normals[v]).distance < min_offset) continue;
      if (charts.size() == 1) {
        const Host h = atlas.locate(x, normals[v], charts[0]);
        if (h.found() && h.distance <= reach && atlas.normal(h.triangle).dot(normals[v]) > 0) {
          target[v] = h.point;
          has_target[v] = 1;
        }
        continue;
      }
      if (charts.size() > 2) {
        // A junction: the source's points where all of its charts meet (a source vertex; the
        // atlas welds its points, so the charts around it share its index).
        near.clear();
        edges.clear();
        atlas.hosts_within(x, junction_reach, near);
        for (Index t : near) {
          const Index c = atlas.chart(t);
          if (!std::binary_search(charts.begin(), charts.end(), c) || atlas.normal(t).dot(normals[v]) <= 0) continue;
          for (Index p : atlas.triangles()[t]) edges.push_back({{p, p}, c});
        }
        std::sort(edges.begin(), edges.end());
        edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
        double best = junction_reach * junction_reach;
        for (std::size_t i = 0; i < edges.size();) {
          std::size_t k = i;
          while (k < edges.size() && edges[k].first == edges[i].first) ++k;
          const Vec3& q = atlas.points()[edges[i].first.first];
          if (k - i == charts.size())
            if (const double d2 = (q - x).squaredNorm(); d2 <= best && d2 >= min_offset * min_offset) {
              best = d2;
              target[v] = q;
              has_target[v] = 1;
            }
          i = k;
        }
        continue;
      }
      // The source's seam edges between the two charts near x (the atlas welds its points, so a
      // shared edge has the same point indices on both sides).
      near.clear();
      edges.clear();
      atlas.hosts_within(x, reach, near);
      for (Index t : near) {
        const Index c = atlas.chart(t);
        if ((c != charts[0] && c != charts[1]) || atlas.normal(t).dot(normals[v]) <= 0) continue;
        const Triangle& f = atlas.triangles()[t];
        for (int k = 0; k < 3; ++k) edges.push_back({{std::min(f[k], f[(k + 1) % 3]), std::max(f[k], f[(k + 1) % 3])}, c});
      }
      std::sort(edges.begin(), edges.end());
      double best = reach * reach;
      for (std::size_t i = 0; i + 1 < edges.size(); ++i) {
        if (edges[i].first != edges[i + 1].first || edges[i].second == edges[i + 1].second) continue;
        const Vec3& a = atlas.points()[edges[i].first.first];
        const Vec3& b = atlas.points()[edges[i].first.second];
        const double len2 = (b - a).squaredNorm();
        const Vec3 q = a + (len2 > 0 ? std::clamp((x - a).dot(b - a) / len2, 0.0, 1.0) : 0.0) * (b - a);
        if (const double d2 = (q - x).squaredNorm(); d2 <= best) {
          best = d2;
          target[v] = q;
          has_target[v] = 1;
        }
      }
    }
  });
  static const double kSamples[10][3] = {{1 / 3.0, 1 / 3.0, 1 / 3.0}, {2 / 3.0, 1 / 6.0, 1 / 6.0}, {1 / 6.0, 2 / 3.0, 1 / 6.0},
                                         {1 / 6.0, 1 / 6.0, 2 / 3.0}, {0.5, 0.5, 0},               {0, 0.5, 0.5},
                                         {0.5, 0, 0.5},               {0.9, 0.05, 0.05},           {0.05, 0.9, 0.05},
                                         {0.05, 0.05, 0.9}};
  auto face_error = [&](const std::array<Vec3, 3>& c, const std::array<Vec2, 3>& u) {
    const Vec3 n = (c[1] - c[0]).cross(c[2] - c[0]).normalized();
    double worst = 0;
    for (const auto& w : kSamples) {
      const double e = metrics::sample_error(atlas, w[0] * c[0] + w[1] * c[1] + w[2] * c[2], n,
                                             w[0] * u[0] + w[1] * u[1] + w[2] * u[2], fidelity);
      if (std::isfinite(e)) worst = std::max(worst, e);
    }
    return worst;
  };
  auto smallest_angle_cos = [](const Vec3& a, const Vec3& b, const Vec3& c) {
    auto cosine = [](const Vec3& o, const Vec3& p, const Vec3& q) {
      const double l = (p - o).norm() * (q - o).norm();
      return l > 0 ? (p - o).dot(q - o) / l : 1.0;
    };
    return std::max({cosine(a, b, c), cosine(b, c, a), cosine(c, a, b)});
  };
  constexpr double kPi = 3.14159265358979323846;
  const double cos_turn = std::cos(60.0 * kPi / 180.0), cos_10 = std::cos(10.0 * kPi / 180.0);
  // A move refused whole is tried halfway and a quarter of the way.
  auto try_move = [&](std::size_t v, const Vec3& to, std::vector<std::array<Vec2, 3>>& new_uvs) {
    if (options.keep_out_of && options.keep_out_of(to)) return false;
    double before = 0, after = 0;
    new_uvs.clear();
    for (std::uint32_t i = start[v]; i < start[v + 1]; ++i) {
      const Index t = around[i];
      const Triangle& f = T[t];
      std::array<Vec3, 3> old_c{P[f[0]], P[f[1]], P[f[2]]}, new_c = old_c;
      std::array<Vec2, 3> uv = s.uvs[t];
      const Host h = atlas.locate(to, normals[v], s.chart[t]);
      if (!h.found() || !atlas.has_uv(h.triangle)) return false;
      for (int k = 0; k < 3; ++k)
        if (f[k] == v) new_c[k] = to, uv[k] = atlas.uv_at(h);
      const Vec3 n0 = (old_c[1] - old_c[0]).cross(old_c[2] - old_c[0]), n1 = (new_c[1] - new_c[0]).cross(new_c[2] - new_c[0]);
      const double longest2 = std::max({(new_c[1] - new_c[0]).squaredNorm(), (new_c[2] - new_c[1]).squaredNorm(),
                                        (new_c[0] - new_c[2]).squaredNorm()});
      if (n1.norm() < 0.01 * longest2 || n0.dot(n1) < cos_turn * n0.norm() * n1.norm() ||
          smallest_angle_cos(new_c[0], new_c[1], new_c[2]) > std::max(cos_10, smallest_angle_cos(old_c[0], old_c[1], old_c[2])) ||
          signed_area2(uv[0], uv[1], uv[2]) * signed_area2(s.uvs[t][0], s.uvs[t][1], s.uvs[t][2]) <= 0)
        return false;
      const double e0 = face_error(old_c, s.uvs[t]), e1 = face_error(new_c, uv);
      if (e1 > e0 + 0.01) return false;  // no face worse
      before = std::max(before, e0);
      after = std::max(after, e1);
      new_uvs.push_back(uv);
    }
    return after < before - 0.01;
  };
  std::size_t moved = 0;
  std::vector<std::array<Vec2, 3>> new_uvs;
  for (std::size_t v = 0; v < nv; ++v) {
    if (!has_target[v]) continue;
    for (const double step : {1.0, 0.5, 0.25}) {
      const Vec3 to = P[v] + step * (target[v] - P[v]);
      if (!try_move(v, to, new_uvs)) continue;
      P[v] = to;
      for (std::uint32_t i = start[v]; i < start[v + 1]; ++i) s.uvs[around[i]] = new_uvs[i - start[v]];
      ++moved;
      break;
    }
  }
  return moved;
}

}  // namespace simready::uv
