#include "simready/uv/slivers.hpp"

#include "simready/mesh/triangle_bvh.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <limits>
#include <numeric>

namespace simready::uv {
namespace {

constexpr double kDegrees = 180.0 / 3.14159265358979323846;

std::array<double, 3> angles(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3* p[3] = {&a, &b, &c};
  std::array<double, 3> out{};
  for (int k = 0; k < 3; ++k) {
    const Vec3 u = *p[(k + 1) % 3] - *p[k], v = *p[(k + 2) % 3] - *p[k];
    const double nu = u.norm(), nv = v.norm();
    out[k] = nu > 0 && nv > 0 ? std::acos(std::clamp(u.dot(v) / (nu * nv), -1.0, 1.0)) * kDegrees : 0.0;
  }
  return out;
}

bool same_uv(const Vec2& a, const Vec2& b) {
  return (std::isnan(a.x()) && std::isnan(b.x())) || (a - b).squaredNorm() == 0.0;
}

/// The working state of one pass: triangles (some deleted), each vertex's triangles.
class Cleaner {
 public:
  Cleaner(UVSurface& s, const SliverOptions& o) : s_(s), o_(o), cos_turn_(std::cos(o.max_normal_turn_degrees / kDegrees)) {}

  double min_angle(std::size_t t) const {
    const Triangle& f = s_.triangles[t];
    const auto a = angles(s_.points[f[0]], s_.points[f[1]], s_.points[f[2]]);
    return std::min({a[0], a[1], a[2]});
  }

  /// One pass over the slivers; returns the operations done.
  std::size_t pass(SliverStats& stats) {
    const std::size_t nt = s_.triangles.size();
    deleted_.assign(nt, 0);
    touched_.assign(s_.points.size(), 0);
    around_.assign(s_.points.size(), {});
    for (std::size_t t = 0; t < nt; ++t)
      for (Index v : s_.triangles[t]) around_[v].push_back(static_cast<Index>(t));
    std::vector<std::pair<double, Index>> slivers;
    for (std::size_t t = 0; t < nt; ++t) {
      const double m = min_angle(t);
      if (m < o_.min_angle_degrees) slivers.emplace_back(m, static_cast<Index>(t));
    }
    std::sort(slivers.begin(), slivers.end());
    std::size_t done = 0;
    for (const auto& [angle, t] : slivers) {
      if (deleted_[t] || any_touched(s_.triangles[t])) continue;
      const Triangle f = s_.triangles[t];
      const auto a = angles(s_.points[f[0]], s_.points[f[1]], s_.points[f[2]]);
      const int smallest = static_cast<int>(std::min_element(a.begin(), a.end()) - a.begin());
      const int largest = static_cast<int>(std::max_element(a.begin(), a.end()) - a.begin());
      // A cap loses its long edge by a flip; a needle its short edge by a collapse.
      const Index l0 = f[(largest + 1) % 3], l1 = f[(largest + 2) % 3];
      const Index s0 = f[(smallest + 1) % 3], s1 = f[(smallest + 2) % 3];
      bool ok = false;
      if (a[largest] > 120) ok = flip(t, l0, l1, stats);
      if (!ok) ok = collapse(s1, s0, stats) || collapse(s0, s1, stats);
      if (!ok && a[largest] <= 120) ok = flip(t, l0, l1, stats);
      for (int c = 0; c < 3 && !ok; ++c) ok = relocate(f[(smallest + c) % 3], stats);
      done += ok;
    }
    compact();
    return done;
  }

 private:
  bool any_touched(const Triangle& f) const { return touched_[f[0]] || touched_[f[1]] || touched_[f[2]]; }
  int corner(std::size_t t, Index v) const {
    const Triangle& f = s_.triangles[t];
    return f[0] == v ? 0 : f[1] == v ? 1 : f[2] == v ? 2 : -1;
  }
  const Vec2& uv(std::size_t t, Index v) const { return s_.uvs[t][corner(t, v)]; }
  Vec3 normal(const Vec3& a, const Vec3& b, const Vec3& c) const { return (b - a).cross(c - a); }
  bool faces_alike(const Vec3& n, const Vec3& m) const {
    const double nn = n.norm(), mm = m.norm();
    return nn > 0 && mm > 0 && n.dot(m) >= cos_turn_ * nn * mm;
  }
  /// The live triangles holding both a and b (the edge's two, on a manifold).
  std::vector<Index> edge_triangles(Index a, Index b) const {
    std::vector<Index> out;
    for (Index t : around_[a])
      if (!deleted_[t] && corner(t, b) >= 0) out.push_back(t);
    return out;
  }
  /// The edge (a, b) separates charts, created flags or UVs.
  bool seam(Index a, Index b, Index t1, Index t2) const {
    return s_.chart[t1] != s_.chart[t2] || s_.created[t1] != s_.created[t2] || !same_uv(uv(t1, a), uv(t2, a)) ||
           !same_uv(uv(t1, b), uv(t2, b));
  }
  /// How many of the triangle (x, y, z)'s centroid and points halfway from there to its corners
  /// lie outside \p chart by the source (options.outside_chart; 0 when not set). No operation may
  /// make a triangle with any.
  int off_chart(const Vec3& x, const Vec3& y, const Vec3& z, Index chart) const {
    if (!o_.outside_chart || chart == kNone) return 0;
    const Vec3 n = normal(x, y, z).normalized();
    const Vec3 g = (x + y + z) / 3.0;
    int off = 0;
    for (const Vec3& p : {g, Vec3(0.5 * (g + x)), Vec3(0.5 * (g + y)), Vec3(0.5 * (g + z))}) off += o_.outside_chart(p, n, chart);
    return off;
  }
  int off_chart(const Triangle& t, Index chart) const {
    const auto& P = s_.points;
    return off_chart(P[t[0]], P[t[1]], P[t[2]], chart);
  }
  bool uv_turn_kept(const std::array<Vec2, 3>& before, const std::array<Vec2, 3>& after) const {
    if (std::isnan(before[0].x())) return true;
    const double b = signed_area2(before[0], before[1], before[2]), a = signed_area2(after[0], after[1], after[2]);
    return a != 0 && (a > 0) == (b > 0);
  }

  /// The live neighbours of v, sorted.
  std::vector<Index> neighbours(Index v) const {
    std::vector<Index> n;
    for (Index t : around_[v])
      if (!deleted_[t])
        for (Index w : s_.triangles[t])
          if (w != v) n.push_back(w);
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
    return n;
  }
  /// The star of a vertex: its live triangles, its neighbours (sorted) and those it shares a
  /// seam edge with.
  struct Star {
    std::vector<Index> fan, ring, seam_neighbours;
  };
  /// False when a triangle of r's star was touched this pass or an edge at r does not lie
  /// between two triangles.
  bool star_of(Index r, Star& star) const {
    for (Index t : around_[r])
      if (!deleted_[t]) star.fan.push_back(t);
    for (Index t : star.fan)
      if (any_touched(s_.triangles[t])) return false;
    star.ring = neighbours(r);
    for (Index w : star.ring) {
      const std::vector<Index> e = edge_triangles(r, w);
      if (e.size() != 2) return false;
      if (seam(r, w, e[0], e[1])) star.seam_neighbours.push_back(w);
    }
    return true;
  }

  /// Flips the edge (a, b) of triangle t when the quad it diagonalizes is flat, inside one chart,
  /// and the flip raises the pair's smallest angle without turning a triangle over.
  bool flip(Index t, Index a, Index b, SliverStats& stats) {
    const std::vector<Index> pair = edge_triangles(a, b);
    if (pair.size() != 2) return false;
    Index t1 = pair[0] == t ? pair[0] : pair[1], t2 = pair[0] == t ? pair[1] : pair[0];
    // Orient: t1 = (a, b, c) with a -> b, t2 = (b, a, d).
    {
      const int k = corner(t1, a);
      if (s_.triangles[t1][(k + 1) % 3] != b) std::swap(a, b);
    }
    if (seam(a, b, t1, t2) || any_touched(s_.triangles[t1]) || any_touched(s_.triangles[t2])) return false;
    const Index c = s_.triangles[t1][(corner(t1, b) + 1) % 3];
    const Index d = s_.triangles[t2][(corner(t2, a) + 1) % 3];
    if (c == d || !edge_triangles(c, d).empty()) return false;
    const auto& P = s_.points;
    const Vec3 n1 = normal(P[a], P[b], P[c]), n2 = normal(P[b], P[a], P[d]);
    if (!faces_alike(n1, n2)) return false;
    const Vec3 m1 = normal(P[a], P[d], P[c]), m2 = normal(P[d], P[b], P[c]);
    if (!faces_alike(m1, n1 + n2) || !faces_alike(m2, n1 + n2)) return false;
    const auto before = std::min(min_angle(t1), min_angle(t2));
    const auto x1 = angles(P[a], P[d], P[c]), x2 = angles(P[d], P[b], P[c]);
    if (std::min({x1[0], x1[1], x1[2], x2[0], x2[1], x2[2]}) <= before) return false;
    const std::array<Vec2, 3> old1 = s_.uvs[t1], old2 = s_.uvs[t2];
    const std::array<Vec2, 3> u1 = {uv(t1, a), uv(t2, d), uv(t1, c)}, u2 = {uv(t2, d), uv(t1, b), uv(t1, c)};
    if (!uv_turn_kept(old1, u1) || !uv_turn_kept(old2, u2)) return false;
    if (off_chart(P[a], P[d], P[c], s_.chart[t1]) + off_chart(P[d], P[b], P[c], s_.chart[t1]) > 0) return false;
    s_.triangles[t1] = {a, d, c};
    s_.triangles[t2] = {d, b, c};
    s_.uvs[t1] = u1;
    s_.uvs[t2] = u2;
    for (Index v : {a, b, c, d}) touched_[v] = 1;
    ++stats.flips;
    return true;
  }

  /// Collapses the edge (r, k) by removing r: its triangles take k instead, with k's UV on their
  /// side. r must lie inside one chart, or on a seam it follows through exactly two seam edges,
  /// staying within seam_uv_tolerance of the chord on each side.
  bool collapse(Index r, Index k, SliverStats& stats) {
    if (!((s_.points[r] - s_.points[k]).norm() < o_.max_collapse_length)) return false;
    const std::vector<Index> pair = edge_triangles(r, k);
    if (pair.size() != 2) return false;
    Star star;
    if (!star_of(r, star)) return false;
    const std::vector<Index>& fan = star.fan;
    const std::vector<Index>& seam_neighbours = star.seam_neighbours;
    // Link condition: r and k share exactly the two opposite vertices as neighbours.
    const std::vector<Index> nk = neighbours(k);
    std::vector<Index> common;
    std::set_intersection(star.ring.begin(), star.ring.end(), nk.begin(), nk.end(), std::back_inserter(common));
    if (common.size() != 2) return false;
    // Seam edges at r: none (inside a chart) or two, (r, k) and (r, m).
    const bool on_seam = !seam_neighbours.empty();
    if (on_seam) {
      if (!(o_.seam_uv_tolerance > 0) || seam_neighbours.size() != 2) return false;
      if (seam_neighbours[0] != k && seam_neighbours[1] != k) return false;
    }
    const Index m = on_seam ? (seam_neighbours[0] == k ? seam_neighbours[1] : seam_neighbours[0]) : kNone;
    // k's UV on each side: from the edge's triangle whose UV at r matches.
    auto new_uv_of_k = [&](Index t, Vec2* out) {
      for (Index e : pair)
        if (s_.chart[e] == s_.chart[t] && same_uv(uv(e, r), uv(t, r))) {
          *out = uv(e, k);
          return true;
        }
      return false;
    };
    if (on_seam) {
      // On each side r stays near the chord k-m in UV.
      for (Index e : pair) {
        const std::vector<Index> em = edge_triangles(r, m);
        const Index side_m = s_.chart[em[0]] == s_.chart[e] && same_uv(uv(em[0], r), uv(e, r)) ? em[0] : em[1];
        if (s_.chart[side_m] != s_.chart[e] || !same_uv(uv(side_m, r), uv(e, r))) return false;
        const Vec2 p = uv(e, r), q0 = uv(e, k), q1 = uv(side_m, m);
        const Vec2 d = q1 - q0;
        const double len2 = d.squaredNorm();
        const double along = len2 > 0 ? std::clamp((p - q0).dot(d) / len2, 0.0, 1.0) : 0.0;
        if ((p - (q0 + along * d)).norm() > o_.seam_uv_tolerance) return false;
      }
    }
    const auto& P = s_.points;
    double before = 180;
    for (Index t : fan) before = std::min(before, min_angle(t));
    std::vector<std::pair<Index, std::array<Vec2, 3>>> changed;
    double after = 180;
    int off_after = 0;
    for (Index t : fan) {
      if (t == pair[0] || t == pair[1]) continue;
      Triangle f = s_.triangles[t];
      const int c = corner(t, r);
      const Vec3 old_normal = normal(P[f[0]], P[f[1]], P[f[2]]);
      f[c] = k;
      const Vec3 new_normal = normal(P[f[0]], P[f[1]], P[f[2]]);
      if (!faces_alike(old_normal, new_normal)) return false;
      std::array<Vec2, 3> u = s_.uvs[t];
      if (!std::isnan(u[0].x()) && !new_uv_of_k(t, &u[c])) return false;
      if (!uv_turn_kept(s_.uvs[t], u)) return false;
      off_after += off_chart(f, s_.chart[t]);
      const auto x = angles(P[f[0]], P[f[1]], P[f[2]]);
      after = std::min({after, x[0], x[1], x[2]});
      changed.emplace_back(t, u);
    }
    if (after <= before || off_after > 0) return false;
    for (const auto& [t, u] : changed) {
      s_.triangles[t][corner(t, r)] = k;
      s_.uvs[t] = u;
    }
    for (Index e : pair) deleted_[e] = 1;
    for (Index t : fan)
      for (Index v : s_.triangles[t]) touched_[v] = 1;
    touched_[r] = 1;
    ++(on_seam ? stats.seam_collapses : stats.collapses);
    return true;
  }

  /// Moves r where its triangles' smallest angle is largest, without leaving the surface or
  /// changing the UV map: a vertex inside a chart towards the centroid of its neighbours,
  /// projected onto its own triangles and given the UV of the point it lands on; a seam vertex
  /// (exactly two seam edges) along one of its seam edges, its UV on each side interpolated
  /// along that edge, while its old place stays within seam_uv_tolerance of the new seam.
  bool relocate(Index r, SliverStats& stats) {
    Star star;
    if (!star_of(r, star) || star.fan.size() < 3) return false;
    const std::vector<Index>& fan = star.fan;
    const std::vector<Index>& ring = star.ring;
    const std::vector<Index>& seam_neighbours = star.seam_neighbours;
    if (!seam_neighbours.empty() && (seam_neighbours.size() != 2 || !(o_.seam_uv_tolerance > 0))) return false;
    const auto& P = s_.points;
    double before = 180;
    for (Index t : fan) before = std::min(before, min_angle(t));
    // A candidate: r's new position and its UV in every triangle of the fan.
    struct Candidate {
      Vec3 position;
      std::vector<Vec2> uvs;  // per fan triangle
    };
    std::vector<Candidate> candidates;
    if (seam_neighbours.empty()) {
      Vec3 centroid = Vec3::Zero();
      for (Index w : ring) centroid += P[w];
      centroid /= static_cast<double>(ring.size());
      for (double step : {1.0, 0.5, 0.25}) {
        const Vec3 q = P[r] + step * (centroid - P[r]);
        double best = std::numeric_limits<double>::infinity();
        Candidate c;
        for (Index t : fan) {
          const Triangle& f = s_.triangles[t];
          Vec3 bary;
          const Vec3 x = closest_point_on_triangle(q, P[f[0]], P[f[1]], P[f[2]], &bary);
          if ((x - q).squaredNorm() < best) {
            best = (x - q).squaredNorm();
            c.position = x;
            const auto& u = s_.uvs[t];
            c.uvs.assign(fan.size(), bary[0] * u[0] + bary[1] * u[1] + bary[2] * u[2]);
          }
        }
        candidates.push_back(std::move(c));
      }
    } else {
      for (int side = 0; side < 2; ++side) {
        const Index w = seam_neighbours[side], other = seam_neighbours[1 - side];
        const std::vector<Index> along = edge_triangles(r, w), beyond = edge_triangles(r, other);
        for (double step : {0.5, 0.35, 0.2, 0.1}) {
          Candidate c;
          c.position = P[r] + step * (P[w] - P[r]);
          bool ok = true;
          for (Index t : fan) {
            // The side of t: the triangle along (r, w) with t's UV at r.
            Index e = kNone, b = kNone;
            for (Index x : along)
              if (s_.chart[x] == s_.chart[t] && same_uv(uv(x, r), uv(t, r))) e = x;
            for (Index x : beyond)
              if (s_.chart[x] == s_.chart[t] && same_uv(uv(x, r), uv(t, r))) b = x;
            if (e == kNone || b == kNone) {
              ok = false;
              break;
            }
            const Vec2 moved = uv(e, r) + step * (uv(e, w) - uv(e, r));
            // The old place of r stays near the new seam piece other -> moved on this side.
            const Vec2 q0 = uv(b, other), d = moved - q0;
            const double len2 = d.squaredNorm();
            const double at = len2 > 0 ? std::clamp((uv(t, r) - q0).dot(d) / len2, 0.0, 1.0) : 0.0;
            if (!std::isnan(moved.x()) && (uv(t, r) - (q0 + at * d)).norm() > o_.seam_uv_tolerance) {
              ok = false;
              break;
            }
            c.uvs.push_back(moved);
          }
          if (ok) candidates.push_back(std::move(c));
        }
      }
    }
    double best_angle = before + 0.5;  // worth a move
    const Candidate* best = nullptr;
    for (const Candidate& c : candidates) {
      double worst = 180;
      bool ok = true;
      int off_after = 0;
      for (std::size_t i = 0; i < fan.size() && ok; ++i) {
        const Triangle& f = s_.triangles[fan[i]];
        std::array<Vec3, 3> x = {P[f[0]], P[f[1]], P[f[2]]};
        const int k = corner(fan[i], r);
        const Vec3 old_normal = normal(x[0], x[1], x[2]);
        x[k] = c.position;
        if (!faces_alike(old_normal, normal(x[0], x[1], x[2]))) ok = false;
        std::array<Vec2, 3> u = s_.uvs[fan[i]];
        u[k] = c.uvs[i];
        if (!uv_turn_kept(s_.uvs[fan[i]], u)) ok = false;
        off_after += off_chart(x[0], x[1], x[2], s_.chart[fan[i]]);
        const auto a = angles(x[0], x[1], x[2]);
        worst = std::min({worst, a[0], a[1], a[2]});
      }
      if (ok && off_after == 0 && worst > best_angle) best_angle = worst, best = &c;
    }
    if (!best) return false;
    s_.points[r] = best->position;
    for (std::size_t i = 0; i < fan.size(); ++i) s_.uvs[fan[i]][corner(fan[i], r)] = best->uvs[i];
    for (Index t : fan)
      for (Index v : s_.triangles[t]) touched_[v] = 1;
    ++stats.moves;
    return true;
  }

  /// Drops deleted triangles and unreferenced points; seam edges anew from the charts.
  void compact() {
    std::vector<Index> remap(s_.points.size(), kNone);
    UVSurface out;
    out.snapped_vertices = s_.snapped_vertices;
    out.split_edges = s_.split_edges;
    out.inserted_junctions = s_.inserted_junctions;
    out.same_host_triangles = s_.same_host_triangles;
    out.jump_cuts = s_.jump_cuts;
    out.kink_cuts = s_.kink_cuts;
    out.folding_snaps = s_.folding_snaps;
    out.intersecting_pairs = s_.intersecting_pairs;
    for (std::size_t t = 0; t < s_.triangles.size(); ++t) {
      if (deleted_[t]) continue;
      Triangle f = s_.triangles[t];
      for (Index& v : f) {
        if (remap[v] == kNone) {
          remap[v] = static_cast<Index>(out.points.size());
          out.points.push_back(s_.points[v]);
        }
        v = remap[v];
      }
      out.triangles.push_back(f);
      out.uvs.push_back(s_.uvs[t]);
      out.chart.push_back(s_.chart[t]);
      out.created.push_back(s_.created[t]);
    }
    std::map<std::pair<Index, Index>, Index> first;
    for (std::size_t t = 0; t < out.triangles.size(); ++t)
      for (int c = 0; c < 3; ++c) {
        const Index a = out.triangles[t][c], b = out.triangles[t][(c + 1) % 3];
        const auto key = std::minmax(a, b);
        auto [it, fresh] = first.emplace(key, static_cast<Index>(t));
        if (!fresh && out.chart[it->second] != out.chart[t]) out.seam_edges.push_back(key);
      }
    s_ = std::move(out);
  }

  UVSurface& s_;
  const SliverOptions& o_;
  double cos_turn_;
  std::vector<char> deleted_, touched_;
  std::vector<std::vector<Index>> around_;
};

}  // namespace

SliverStats remove_slivers(UVSurface& surface, const SliverOptions& options) {
  SliverStats stats;
  Cleaner cleaner(surface, options);
  auto count = [&] {
    std::size_t n = 0;
    for (std::size_t t = 0; t < surface.triangles.size(); ++t) n += cleaner.min_angle(t) < options.min_angle_degrees;
    return n;
  };
  stats.slivers_before = count();
  for (int pass = 0; pass < options.max_passes; ++pass)
    if (cleaner.pass(stats) == 0) break;
  stats.slivers_after = count();
  return stats;
}

}  // namespace simready::uv
