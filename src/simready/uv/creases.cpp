#include "simready/uv/creases.hpp"

#include "simready/mesh/triangle_bvh.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <utility>
#include <vector>

namespace simready::uv {

namespace {

constexpr double kPi = 3.14159265358979323846;

/// A face is judged at the points of a barycentric grid of fifths over it (21, its corners
/// included), as relabel_seam_triangles' callers judge one: ten points miss a worsening the
/// figures' random samples find.
constexpr int kParts = 5;

/// A split leaves no part under this many texels^2 of UV: on a face of a texel or two, the half
/// texel its corners may be off by turns it over or doubles its density (noise the figures count).
constexpr double kSmallestPartTexels2 = 4;

using Edge = std::pair<Index, Index>;
Edge edge_key(Index a, Index b) { return {std::min(a, b), std::max(a, b)}; }

double cosine_of_smallest_angle(const std::array<Vec3, 3>& c) {
  auto cosine = [](const Vec3& o, const Vec3& p, const Vec3& q) {
    const double l = (p - o).norm() * (q - o).norm();
    return l > 0 ? (p - o).dot(q - o) / l : 1.0;
  };
  return std::max({cosine(c[0], c[1], c[2]), cosine(c[1], c[2], c[0]), cosine(c[2], c[0], c[1])});
}

/// The source's creases inside charts: edges of two host triangles of one chart whose UVs agree
/// at both ends (slits are the cut's), turning by at least min_degrees; and a search over them.
class SourceCreases {
 public:
  struct Crease {
    Index a, b, chart, t1, t2;  ///< its points, its chart and its two triangles
  };
  struct Nearest {
    double distance = std::numeric_limits<double>::infinity();  ///< infinite: none
    Vec3 point = Vec3::Zero();
    Index crease = kNone;
  };

  SourceCreases(const SourceAtlas& atlas, double min_degrees) : atlas_(atlas) {
    const auto& T = atlas.triangles();
    std::map<Edge, std::vector<Index>> edges;
    for (Index t = 0; t < T.size(); ++t)
      if (atlas.has_uv(t) && atlas.is_host(t))
        for (int k = 0; k < 3; ++k) edges[edge_key(T[t][k], T[t][(k + 1) % 3])].push_back(t);
    const double cos_min = std::cos(min_degrees * kPi / 180.0);
    auto uv_at_point = [&](Index t, Index p) {
      for (int k = 0; k < 3; ++k)
        if (T[t][k] == p) return atlas.corner_uvs(t)[k];
      return Vec2(Vec2::Constant(std::nan("")));
    };
    for (const auto& [e, around] : edges) {
      if (around.size() != 2) continue;
      const Index t1 = around[0], t2 = around[1];
      if (atlas.chart(t1) != atlas.chart(t2) || atlas.normal(t1).dot(atlas.normal(t2)) > cos_min) continue;
      if ((uv_at_point(t1, e.first) - uv_at_point(t2, e.first)).norm() > 1e-9 ||
          (uv_at_point(t1, e.second) - uv_at_point(t2, e.second)).norm() > 1e-9)
        continue;
      creases_.push_back({e.first, e.second, atlas.chart(t1), t1, t2});
    }
    if (creases_.empty()) return;
    std::vector<Triangle> segments;
    segments.reserve(creases_.size());
    for (const Crease& c : creases_) segments.push_back({c.a, c.b, c.b});
    tree_ = std::make_unique<TriangleBVH>(atlas.points(), std::move(segments));
  }

  std::size_t size() const { return creases_.size(); }
  const Crease& operator[](Index i) const { return creases_[i]; }
  /// Creases within \p radius of \p x (indices, unsorted).
  void within(const Vec3& x, double radius, std::vector<Index>& out) const {
    out.clear();
    if (tree_) tree_->triangles_within(x, radius, out);
  }
  /// The closest point of a crease of \p chart within \p reach of x.
  Nearest closest(const Vec3& x, Index chart, double reach, std::vector<Index>& near) const {
    within(x, reach, near);
    Nearest best;
    for (const Index i : near) {
      if (creases_[i].chart != chart) continue;
      const Vec3 &a = atlas_.points()[creases_[i].a], &b = atlas_.points()[creases_[i].b];
      const double len2 = (b - a).squaredNorm();
      const Vec3 q = a + (len2 > 0 ? std::clamp((x - a).dot(b - a) / len2, 0.0, 1.0) : 0.0) * (b - a);
      if (const double d = (q - x).norm(); d <= reach && d < best.distance) best = {d, q, i};
    }
    return best;
  }
  /// The chart's UV at a point of crease i (on its first triangle's edge; the UVs agree there).
  Vec2 uv_at(Index i, const Vec3& q) const { return atlas_.uv_at(atlas_.closest_on(creases_[i].t1, q)); }

 private:
  const SourceAtlas& atlas_;
  std::vector<Crease> creases_;
  std::unique_ptr<TriangleBVH> tree_;
};

/// The three passes over one surface and the rules they share.
class CreaseAligner {
 public:
  CreaseAligner(const SourceAtlas& atlas, UVSurface& s, const metrics::UVFidelityOptions& fidelity,
                const CreaseOptions& options, const SourceCreases& creases)
      : atlas_(atlas), s_(s), fidelity_(fidelity), options_(options), creases_(creases),
        selected_(s.triangles.size(), 1), broken_(s.triangles.size(), 0), changed_(s.triangles.size(), 0),
        replaced_(s.triangles.size()) {
    for (Index t = 0; t < s.triangles.size(); ++t) {
      replaced_[t] = t;
      if (options.only_around) selected_[t] = options.only_around(t) ? 1 : 0;
      if (options.broken) broken_[t] = options.broken(t) ? 1 : 0;
    }
  }

  /// Splits the edges that cross a crease at it, or snaps their near end onto it.
  void split_crossing_edges(CreaseStats& stats);
  /// Moves points near a crease onto it, closest first.
  std::size_t move_points_onto_creases();
  /// Flips edges whose two opposite points lie on a crease so they run along it.
  /// \pre move_points_onto_creases ran (it finds the points on creases)
  std::size_t flip_edges_onto_creases();
  /// Per triangle: changed by a pass; the input triangle it is or is a part of.
  std::vector<char>& changed() { return changed_; }
  std::vector<Index>& replaced() { return replaced_; }

 private:
  /// How a triangle of the output would fare with these corners and UVs.
  struct Judged {
    double error = 0;      ///< worst sampled UV error, texels
    double departure = 0;  ///< |log| of the UV density ratio against the hosts; infinite: undefined
    bool outside = false;  ///< the ratio outside the figures' band
  };
  Judged judge(const std::array<Vec3, 3>& c, const std::array<Vec2, 3>& u, Index chart) const;
  /// Whether the UV triangle turns against the host under its centroid as seen from it (the
  /// figures' flip, but for folds of the source's own map): a move that turns a triangle's
  /// normal across its host's can flip it so without turning its UVs.
  bool turned_against_host(const std::array<Vec3, 3>& c, const std::array<Vec2, 3>& u, Index chart) const {
    const Vec3 n = (c[1] - c[0]).cross(c[2] - c[0]).normalized();
    const Host h = atlas_.locate((c[0] + c[1] + c[2]) / 3.0, n, chart);
    if (!h.found() || !atlas_.has_uv(h.triangle) || atlas_.folded(h.triangle)) return false;
    const bool host_turn = (atlas_.uv_area2(h.triangle) > 0) == (atlas_.normal(h.triangle).dot(n) > 0);
    return (signed_area2(u[0], u[1], u[2]) > 0) != host_turn;
  }

  /// Triangles (old corners and UVs) replaced by others (new ones).
  struct Change {
    std::array<Vec3, 3> old_c, new_c;
    std::array<Vec2, 3> old_uv, new_uv;
    Index chart;
    Index triangle;  ///< the one replaced
  };
  /// The rules of a move or flip (see align_with_creases); a flip's pair is judged against
  /// \p flip_normal, the pair's mean normal.
  bool acceptable(const std::vector<Change>& changes, bool flip, const Vec3& flip_normal = Vec3::Zero()) const;

  /// The rules of a part of triangle t (corners \p parent) after splits: t's UV turn (and not
  /// turned against its host unless t is), at least kSmallestPartTexels2 of UV, turned by under
  /// 90 degrees from t (a part of a chord over a crease lies on one of its faces, turned from the
  /// chord by up to half the crease's turn: 70 degrees at 140) and not degenerate, no angle under
  /// 10 degrees (or under t's smallest), no UV error over the larger of t's and half a texel
  /// (over half a texel if t is broken).
  bool part_passes(Index t, const std::array<Vec3, 3>& parent, const std::array<Vec3, 3>& corners,
                   const std::array<Vec2, 3>& uvs);

  /// Moves point v (inside one chart; its triangles in \p rows) to \p to on crease \p crease,
  /// its corners taking the chart's UV there, where that passes (acceptable).
  bool try_move(const PointTriangles& rows, Index v, const Vec3& to, Index crease);

  /// The UV of point p in triangle t.
  Vec2 uv_of(Index t, Index p) const {
    for (int k = 0; k < 3; ++k)
      if (s_.triangles[t][k] == p) return s_.uvs[t][k];
    return Vec2(Vec2::Constant(std::nan("")));
  }
  /// Both triangles of an edge in one chart, with UVs, not created, and one UV at each end.
  bool inside_one_chart(const Edge& e, Index f1, Index f2) const {
    const Index chart = s_.chart[f1];
    return chart != kNone && s_.chart[f2] == chart && s_.has_uv(f1) && s_.has_uv(f2) && !s_.created[f1] &&
           !s_.created[f2] && (uv_of(f1, e.first) - uv_of(f2, e.first)).norm() <= 1e-12 &&
           (uv_of(f1, e.second) - uv_of(f2, e.second)).norm() <= 1e-12;
  }
  std::map<Edge, std::vector<Index>> edge_faces() const {
    std::map<Edge, std::vector<Index>> faces;
    for (Index t = 0; t < s_.triangles.size(); ++t)
      for (int k = 0; k < 3; ++k) faces[edge_key(s_.triangles[t][k], s_.triangles[t][(k + 1) % 3])].push_back(t);
    return faces;
  }
  void add_triangle(Index like, const Triangle& t, const std::array<Vec2, 3>& uvs) {
    s_.triangles.push_back(t);
    s_.uvs.push_back(uvs);
    s_.chart.push_back(s_.chart[like]);
    s_.created.push_back(s_.created[like]);
    selected_.push_back(selected_[like]);
    broken_.push_back(broken_[like]);
    changed_.push_back(1);
    replaced_.push_back(replaced_[like]);
  }

  const SourceAtlas& atlas_;
  UVSurface& s_;
  const metrics::UVFidelityOptions& fidelity_;
  const CreaseOptions& options_;
  const SourceCreases& creases_;
  std::vector<char> selected_, broken_;  ///< per triangle (parts inherit their triangle's)
  std::vector<char> changed_;            ///< per triangle: changed by a pass
  std::vector<Index> replaced_;          ///< per triangle: the input triangle it is or is a part of
  std::vector<char> on_crease_;  ///< per point: on a crease (move_points_onto_creases)
  std::map<Index, double> parent_error_;
  const double cos_60_ = std::cos(60.0 * kPi / 180.0), cos_10_ = std::cos(10.0 * kPi / 180.0);
};

CreaseAligner::Judged CreaseAligner::judge(const std::array<Vec3, 3>& c, const std::array<Vec2, 3>& u, Index chart) const {
  Judged j;
  const auto& SP = atlas_.points();
  const Vec3 cross = (c[1] - c[0]).cross(c[2] - c[0]);
  const double area2 = cross.norm();
  const Vec3 n = area2 > 0 ? Vec3(cross / area2) : Vec3::Zero();
  double host_density = 0;
  int hosts = 0;
  for (int i = 0; i <= kParts; ++i)
    for (int k = 0; i + k <= kParts; ++k) {
      const double w[3] = {double(i) / kParts, double(k) / kParts, double(kParts - i - k) / kParts};
      const Vec3 p = w[0] * c[0] + w[1] * c[1] + w[2] * c[2];
      const double e = metrics::sample_error(atlas_, p, n, w[0] * u[0] + w[1] * u[1] + w[2] * u[2], fidelity_);
      if (std::isfinite(e)) j.error = std::max(j.error, e);
      const Host h = atlas_.locate(p, n, chart);
      if (!h.found() || !atlas_.has_uv(h.triangle)) continue;
      const Triangle& g = atlas_.triangles()[h.triangle];
      const double host_area2 = (SP[g[1]] - SP[g[0]]).cross(SP[g[2]] - SP[g[0]]).norm();
      if (host_area2 > 0) host_density += std::abs(atlas_.uv_area2(h.triangle)) / host_area2, ++hosts;
    }
  const double uv_area2 = std::abs(signed_area2(u[0], u[1], u[2]));
  if (hosts == 0 || area2 <= 0 || uv_area2 <= 0 || host_density <= 0) {
    j.departure = std::numeric_limits<double>::infinity();
    return j;
  }
  const double ratio = (uv_area2 / area2) / (host_density / hosts);
  j.departure = std::abs(std::log(ratio));
  j.outside = ratio < 1 / fidelity_.density_limit || ratio > fidelity_.density_limit;
  return j;
}

bool CreaseAligner::acceptable(const std::vector<Change>& changes, bool flip, const Vec3& flip_normal) const {
  double worst_old_cos = -1;
  for (const Change& c : changes) worst_old_cos = std::max(worst_old_cos, cosine_of_smallest_angle(c.old_c));
  for (const Change& c : changes) {
    const Vec3 n0 = (c.old_c[1] - c.old_c[0]).cross(c.old_c[2] - c.old_c[0]);
    const Vec3 n1 = (c.new_c[1] - c.new_c[0]).cross(c.new_c[2] - c.new_c[0]);
    const double longest2 = std::max({(c.new_c[1] - c.new_c[0]).squaredNorm(), (c.new_c[2] - c.new_c[1]).squaredNorm(),
                                      (c.new_c[0] - c.new_c[2]).squaredNorm()});
    if (n1.norm() < 0.01 * longest2) return false;
    const Vec3 reference = flip ? flip_normal : Vec3(n0.normalized());
    if (reference.dot(n1) < cos_60_ * n1.norm()) return false;
    const double limit = std::max(cos_10_, flip ? worst_old_cos : cosine_of_smallest_angle(c.old_c));
    if (cosine_of_smallest_angle(c.new_c) > limit) return false;
    if (signed_area2(c.new_uv[0], c.new_uv[1], c.new_uv[2]) * signed_area2(c.old_uv[0], c.old_uv[1], c.old_uv[2]) <= 0)
      return false;
    if (turned_against_host(c.new_c, c.new_uv, c.chart) && !turned_against_host(c.old_c, c.old_uv, c.chart)) return false;
  }
  // Each face's error no higher than its own (a flip's two: their larger) or half a texel; the
  // largest density departure down, no more faces outside the band.
  double before = 0, after = 0, pair_limit = 0;
  int outside_before = 0, outside_after = 0;
  std::vector<double> limits;
  for (const Change& c : changes) {
    const Judged j0 = judge(c.old_c, c.old_uv, c.chart);
    // A broken face is left as it is: the figures' random samples can find it worse where the
    // grid does not.
    if (broken_[c.triangle] || j0.error > fidelity_.broken_texels) return false;
    before = std::max(before, j0.departure);
    outside_before += j0.outside;
    limits.push_back(std::max(j0.error, 0.5));
    pair_limit = std::max(pair_limit, limits.back());
  }
  for (std::size_t i = 0; i < changes.size(); ++i) {
    const Judged j1 = judge(changes[i].new_c, changes[i].new_uv, changes[i].chart);
    if (!std::isfinite(j1.departure) || j1.error > (flip ? pair_limit : limits[i]) + 0.01) return false;
    after = std::max(after, j1.departure);
    outside_after += j1.outside;
  }
  return after < before - 1e-3 && outside_after <= outside_before;
}

bool CreaseAligner::try_move(const PointTriangles& rows, Index v, const Vec3& to, Index crease) {
  if (options_.keep_out_of && options_.keep_out_of(to)) return false;
  auto& P = s_.points;
  const auto& T = s_.triangles;
  const Index chart = s_.chart[rows.triangles[rows.start[v]]];
  const Vec2 uv = creases_.uv_at(crease, to);
  std::vector<Change> changes;
  for (std::uint32_t i = rows.start[v]; i < rows.start[v + 1]; ++i) {
    const Index t = rows.triangles[i];
    Change ch{{P[T[t][0]], P[T[t][1]], P[T[t][2]]}, {}, s_.uvs[t], s_.uvs[t], chart, t};
    ch.new_c = ch.old_c;
    for (int k = 0; k < 3; ++k)
      if (T[t][k] == v) ch.new_c[k] = to, ch.new_uv[k] = uv;
    changes.push_back(ch);
  }
  if (!acceptable(changes, false)) return false;
  P[v] = to;
  for (std::uint32_t i = rows.start[v]; i < rows.start[v + 1]; ++i) {
    const Index t = rows.triangles[i];
    changed_[t] = 1;
    for (int k = 0; k < 3; ++k)
      if (T[t][k] == v) s_.uvs[t][k] = uv;
  }
  return true;
}

bool CreaseAligner::part_passes(Index t, const std::array<Vec3, 3>& parent, const std::array<Vec3, 3>& corners,
                                const std::array<Vec2, 3>& uvs) {
  const double turn = signed_area2(s_.uvs[t][0], s_.uvs[t][1], s_.uvs[t][2]);
  const double uv2 = signed_area2(uvs[0], uvs[1], uvs[2]);
  const Vec3 n0 = (parent[1] - parent[0]).cross(parent[2] - parent[0]);
  const Vec3 n1 = (corners[1] - corners[0]).cross(corners[2] - corners[0]);
  const double longest2 = std::max({(corners[1] - corners[0]).squaredNorm(), (corners[2] - corners[1]).squaredNorm(),
                                    (corners[0] - corners[2]).squaredNorm()});
  if (!(uv2 * turn > 0) || std::abs(uv2) * fidelity_.texture_width * fidelity_.texture_height < 2 * kSmallestPartTexels2 ||
      n1.norm() < 0.01 * longest2 || !(n0.dot(n1) > 0) ||
      cosine_of_smallest_angle(corners) > std::max(cos_10_, cosine_of_smallest_angle(parent)) ||
      (turned_against_host(corners, uvs, s_.chart[t]) && !turned_against_host(parent, s_.uvs[t], s_.chart[t])))
    return false;
  auto known = parent_error_.find(t);
  if (known == parent_error_.end()) known = parent_error_.emplace(t, judge(parent, s_.uvs[t], s_.chart[t]).error).first;
  // A broken triangle is split only where that mends it: the figures' random samples find its
  // parts worse where the grid does not (sofa_frog_body: 13.4 -> 17.1 texels).
  const double limit = broken_[t] || known->second > fidelity_.broken_texels ? 0.5 : std::max(known->second, 0.5);
  return judge(corners, uvs, s_.chart[t]).error <= limit + 0.01;
}

void CreaseAligner::split_crossing_edges(CreaseStats& stats) {
  auto& P = s_.points;
  auto& T = s_.triangles;
  std::vector<char> snapped(P.size(), 0);
  std::set<Edge> seams;
  std::vector<char> on_seam(P.size(), 0);
  for (const auto& [a, b] : s_.seam_edges) seams.insert(edge_key(a, b)), on_seam[a] = on_seam[b] = 1;
  const std::map<Edge, std::vector<Index>> faces_of = edge_faces();
  // Crossings: an edge inside one chart whose ends lie on either side of the plane through a
  // crease and its faces' mean normal, crossing it within the crease's extent and within twice
  // the edge's length of it (a chord over a crease turning by 140 degrees runs 1.4 times its
  // length inside it); the crease's point closest to the crossing is where it is cut.
  struct Crossing {
    Vec3 point;    // on the crease
    double t = 0;  // along the edge from its first point
    Index crease = kNone;
  };
  std::map<Edge, Crossing> crossings;
  std::vector<Index> near;
  for (const auto& [e, faces] : faces_of) {
    // Inner edges, and open boundaries (a part of a surface, as in the tests) all the same.
    const Index f2 = faces.size() == 2 ? faces[1] : faces[0];
    if (faces.size() > 2 || seams.count(e) || !(selected_[faces[0]] || selected_[f2]) || !inside_one_chart(e, faces[0], f2))
      continue;
    const Vec3 &x = P[e.first], &y = P[e.second];
    const double length = (y - x).norm();
    if (!(length > 0)) continue;
    creases_.within((x + y) / 2, 2.5 * length, near);
    double best = 2 * length;
    Crossing found;
    for (const Index i : near) {
      const SourceCreases::Crease& c = creases_[i];
      if (c.chart != s_.chart[faces[0]]) continue;
      const Vec3 &a = atlas_.points()[c.a], d = atlas_.points()[c.b] - a;
      const double len2 = d.squaredNorm();
      Vec3 m = d.cross(atlas_.normal(c.t1) + atlas_.normal(c.t2));
      if (!(len2 > 0) || !(m.norm() > 0)) continue;
      m.normalize();
      const double sx = (x - a).dot(m), sy = (y - a).dot(m);
      if (!(sx * sy < 0)) continue;
      const double t = sx / (sx - sy);
      const Vec3 p = x + t * (y - x);
      const double along = (p - a).dot(d) / len2;
      if (along < -0.05 || along > 1.05) continue;
      const Vec3 q = a + std::clamp(along, 0.0, 1.0) * d;
      if (const double dist = (p - q).norm(); dist < best) best = dist, found = {q, t, i};
    }
    if (found.crease != kNone) crossings[e] = found;
  }
  // Snaps: a crossing within snap_ratio of an end moves that end there (shortest moves first),
  // where the point lies inside one chart and the move passes as one of move_points_onto_creases.
  const PointTriangles rows = triangles_around_points(T, P.size());
  auto movable = [&](Index v) {
    if (on_seam[v] || snapped[v] || rows.start[v] == rows.start[v + 1]) return false;
    const Index first = rows.triangles[rows.start[v]];
    for (std::uint32_t i = rows.start[v]; i < rows.start[v + 1]; ++i) {
      const Index t = rows.triangles[i];
      if (s_.chart[t] != s_.chart[first] || !s_.has_uv(t) || s_.created[t] || (uv_of(t, v) - uv_of(first, v)).norm() > 1e-12)
        return false;
    }
    return true;
  };
  struct Snap {
    double move;
    Index point;
    Vec3 to;
    Index crease;
  };
  std::vector<Snap> snaps;
  for (const auto& [e, c] : crossings) {
    const double length = (P[e.second] - P[e.first]).norm();
    if (c.t < options_.snap_ratio) snaps.push_back({c.t * length, e.first, c.point, c.crease});
    else if (c.t > 1 - options_.snap_ratio) snaps.push_back({(1 - c.t) * length, e.second, c.point, c.crease});
  }
  std::sort(snaps.begin(), snaps.end(), [](const Snap& a, const Snap& b) { return a.move < b.move; });
  for (const Snap& snap : snaps) {
    if (!movable(snap.point) || !try_move(rows, snap.point, snap.to, snap.crease)) continue;
    snapped[snap.point] = 1;
    ++stats.snapped_points;
  }
  // Splits of the crossings left (neither end moved, not within snap_ratio of one), first
  // tentative: their points take indices from `base` on. A crease crosses two edges of most
  // triangles it passes through, whose halves with one of them split can be worse than the
  // triangle: every part of every split triangle is judged (part_passes), and a triangle with a
  // part that fails loses all its splits, until none fails.
  struct SplitPoint {
    Vec3 position;
    Vec2 uv;
  };
  const Index base = static_cast<Index>(P.size());
  std::vector<SplitPoint> split_points;
  std::map<Edge, Index> splits;
  for (const auto& [e, c] : crossings) {
    if (snapped[e.first] || snapped[e.second] || c.t < options_.snap_ratio || c.t > 1 - options_.snap_ratio) continue;
    if (options_.keep_out_of && options_.keep_out_of(c.point)) continue;
    splits[e] = base + static_cast<Index>(split_points.size());
    split_points.push_back({c.point, creases_.uv_at(c.crease, c.point)});
  }
  auto position = [&](Index p) -> const Vec3& { return p < base ? P[p] : split_points[p - base].position; };
  auto uv_at = [&](Index t, Index p) { return p < base ? uv_of(t, p) : split_points[p - base].uv; };
  auto split_of = [&](const Edge& e) {
    const auto it = splits.find(e);
    return it == splits.end() ? kNone : it->second;
  };
  // The parts of triangle t with its edges split (none: not split).
  auto parts_of = [&](Index t) {
    const Triangle f = T[t];
    std::array<Index, 3> m;
    int count = 0;
    for (int k = 0; k < 3; ++k) count += (m[k] = split_of(edge_key(f[k], f[(k + 1) % 3]))) != kNone;
    std::vector<Triangle> parts;
    if (count == 1) {
      const int k = m[0] != kNone ? 0 : m[1] != kNone ? 1 : 2;
      parts = {{f[k], m[k], f[(k + 2) % 3]}, {m[k], f[(k + 1) % 3], f[(k + 2) % 3]}};
    } else if (count == 2) {
      // The corner between the two split edges keeps a triangle (along the crease between the
      // two new points); the quad left is split by the diagonal with the larger smallest angle.
      const int j = m[0] == kNone ? 0 : m[1] == kNone ? 1 : 2;  // the edge not split
      const Index a = f[(j + 1) % 3], b = f[(j + 2) % 3], c = f[j];
      const Index mab = m[(j + 1) % 3], mbc = m[(j + 2) % 3];
      const std::array<Triangle, 2> one = {Triangle{a, mab, mbc}, Triangle{a, mbc, c}};
      const std::array<Triangle, 2> other = {Triangle{a, mab, c}, Triangle{mab, mbc, c}};
      auto worst = [&](const std::array<Triangle, 2>& q) {
        return std::max(cosine_of_smallest_angle({position(q[0][0]), position(q[0][1]), position(q[0][2])}),
                        cosine_of_smallest_angle({position(q[1][0]), position(q[1][1]), position(q[1][2])}));
      };
      const auto& pick = worst(one) <= worst(other) ? one : other;
      parts = {{mab, b, mbc}, pick[0], pick[1]};
    } else if (count == 3) {
      parts = {{f[0], m[0], m[2]}, {m[0], f[1], m[1]}, {m[2], m[1], f[2]}, {m[0], m[1], m[2]}};
    }
    return parts;
  };
  while (!splits.empty()) {
    std::set<Index> touched;
    for (const auto& [e, point] : splits)
      for (const Index t : faces_of.at(e)) touched.insert(t);
    std::vector<Edge> refused;
    for (const Index t : touched) {
      const std::array<Vec3, 3> parent{P[T[t][0]], P[T[t][1]], P[T[t][2]]};
      bool ok = true;
      for (const Triangle& part : parts_of(t)) {
        ok = part_passes(t, parent, {position(part[0]), position(part[1]), position(part[2])},
                         {uv_at(t, part[0]), uv_at(t, part[1]), uv_at(t, part[2])});
        if (!ok) break;
      }
      if (ok) continue;
      for (int k = 0; k < 3; ++k)
        if (const Edge e = edge_key(T[t][k], T[t][(k + 1) % 3]); splits.count(e)) refused.push_back(e);
    }
    if (refused.empty()) break;
    for (const Edge& e : refused) splits.erase(e);
  }
  stats.split_edges = splits.size();
  if (splits.empty()) return;
  // The points that stay, in order, are appended to the surface, and the split triangles
  // replaced by their parts (the first in place, the others appended).
  std::map<Index, Index> appended;
  for (const auto& [e, point] : splits) appended[point] = kNone;
  for (auto& [point, index] : appended) {
    index = static_cast<Index>(P.size());
    P.push_back(split_points[point - base].position);
  }
  auto final_index = [&](Index p) { return p < base ? p : appended.at(p); };
  const std::size_t old_triangles = T.size();
  for (Index t = 0; t < old_triangles; ++t) {
    const std::vector<Triangle> parts = parts_of(t);  // before T[t] changes: the diagonals and UVs read it
    std::vector<std::pair<Triangle, std::array<Vec2, 3>>> replaced;
    for (const Triangle& q : parts)
      replaced.push_back({{final_index(q[0]), final_index(q[1]), final_index(q[2])}, {uv_at(t, q[0]), uv_at(t, q[1]), uv_at(t, q[2])}});
    for (std::size_t i = 1; i < replaced.size(); ++i) add_triangle(t, replaced[i].first, replaced[i].second);
    if (!replaced.empty()) T[t] = replaced[0].first, s_.uvs[t] = replaced[0].second, changed_[t] = 1;
  }
}

std::size_t CreaseAligner::move_points_onto_creases() {
  auto& P = s_.points;
  const auto& T = s_.triangles;
  const std::size_t nv = P.size();
  const PointTriangles rows = triangles_around_points(T, nv);
  const std::vector<std::uint32_t>& start = rows.start;
  const std::vector<Index>& around = rows.triangles;
  std::vector<char> on_seam(nv, 0);
  for (const auto& [a, b] : s_.seam_edges) on_seam[a] = on_seam[b] = 1;
  // Candidates: points inside one chart (one UV) next to a selected triangle, within
  // reach_fraction of their shortest edge of a crease of that chart.
  struct Candidate {
    double distance = std::numeric_limits<double>::infinity();
    Index point = kNone;
    Vec3 to = Vec3::Zero();
    Index crease = kNone;
  };
  std::vector<Candidate> candidates(nv);
  on_crease_.assign(nv, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nv, 256), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<Index> near;
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      if (start[v] == start[v + 1] || on_seam[v]) continue;
      bool wanted = false;
      for (std::uint32_t i = start[v]; i < start[v + 1]; ++i) wanted = wanted || selected_[around[i]];
      if (!wanted) continue;
      const Index chart = s_.chart[around[start[v]]];
      bool usable = chart != kNone;
      double shortest = std::numeric_limits<double>::infinity();
      const Vec2 uv = uv_of(around[start[v]], static_cast<Index>(v));
      for (std::uint32_t i = start[v]; i < start[v + 1] && usable; ++i) {
        const Index t = around[i];
        usable = s_.has_uv(t) && !s_.created[t] && s_.chart[t] == chart && (uv_of(t, static_cast<Index>(v)) - uv).norm() <= 1e-12;
        for (int k = 0; k < 3; ++k)
          if (T[t][k] != v) shortest = std::min(shortest, (P[T[t][k]] - P[v]).norm());
      }
      if (!usable || !std::isfinite(shortest)) continue;
      const SourceCreases::Nearest n = creases_.closest(P[v], chart, options_.reach_fraction * shortest, near);
      if (!std::isfinite(n.distance)) continue;
      if (n.distance <= 1e-6 * shortest) on_crease_[v] = 1;  // there already (split or snapped there)
      else candidates[v] = {n.distance, static_cast<Index>(v), n.point, n.crease};
    }
  });
  candidates.erase(std::remove_if(candidates.begin(), candidates.end(), [](const Candidate& c) { return c.point == kNone; }),
                   candidates.end());
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) { return a.distance < b.distance; });
  std::size_t moved = 0;
  for (const Candidate& c : candidates) {
    if (!try_move(rows, c.point, c.to, c.crease)) continue;
    on_crease_[c.point] = 1;
    ++moved;
  }
  return moved;
}

std::size_t CreaseAligner::flip_edges_onto_creases() {
  const auto& P = s_.points;
  auto& T = s_.triangles;
  const std::vector<char>& on_crease = on_crease_;  // \pre move_points_onto_creases ran
  std::map<Edge, std::vector<Index>> faces_of = edge_faces();
  std::vector<Edge> flippable;
  for (const auto& [e, faces] : faces_of)
    if (faces.size() == 2 && !on_crease[e.first] && !on_crease[e.second]) flippable.push_back(e);
  std::size_t flipped = 0;
  std::vector<Index> near;
  for (const Edge& e : flippable) {
    const auto it = faces_of.find(e);
    if (it == faces_of.end() || it->second.size() != 2) continue;
    const Index f1 = it->second[0], f2 = it->second[1];
    if (!(selected_[f1] || selected_[f2]) || !inside_one_chart(e, f1, f2)) continue;
    // f1 = (x, y, u), f2 = (y, x, w).
    int k1 = 0;
    while (k1 < 3 && edge_key(T[f1][k1], T[f1][(k1 + 1) % 3]) != e) ++k1;
    const Index x = T[f1][k1], y = T[f1][(k1 + 1) % 3], u = T[f1][(k1 + 2) % 3];
    int k2 = 0;
    while (k2 < 3 && !(T[f2][k2] == y && T[f2][(k2 + 1) % 3] == x)) ++k2;
    if (k2 == 3) continue;  // not consistently oriented
    const Index w = T[f2][(k2 + 2) % 3];
    if (!on_crease[u] || !on_crease[w] || u == w || faces_of.count(edge_key(u, w))) continue;
    // The new edge along a crease: its middle on one.
    const double length = (P[u] - P[w]).norm();
    if (!std::isfinite(creases_.closest((P[u] + P[w]) / 2, s_.chart[f1], 0.05 * length, near).distance)) continue;
    const Vec2 ux = uv_of(f1, x), uy = uv_of(f1, y), uu = uv_of(f1, u), uw = uv_of(f2, w);
    const Vec3 n1 = (P[y] - P[x]).cross(P[u] - P[x]), n2 = (P[x] - P[y]).cross(P[w] - P[y]);
    const Vec3 pair_normal = (n1.normalized() + n2.normalized()).normalized();
    const std::vector<Change> changes = {Change{{P[x], P[y], P[u]}, {P[u], P[x], P[w]}, {ux, uy, uu}, {uu, ux, uw}, s_.chart[f1], f1},
                                         Change{{P[y], P[x], P[w]}, {P[w], P[y], P[u]}, {uy, ux, uw}, {uw, uy, uu}, s_.chart[f1], f2}};
    if (!acceptable(changes, true, pair_normal)) continue;
    T[f1] = {u, x, w};
    s_.uvs[f1] = {uu, ux, uw};
    T[f2] = {w, y, u};
    s_.uvs[f2] = {uw, uy, uu};
    changed_[f1] = changed_[f2] = 1;
    faces_of.erase(e);
    faces_of[edge_key(u, w)] = {f1, f2};
    for (auto& f : faces_of[edge_key(x, w)]) f = f == f2 ? f1 : f;
    for (auto& f : faces_of[edge_key(y, u)]) f = f == f1 ? f2 : f;
    ++flipped;
  }
  return flipped;
}

}  // namespace

CreaseStats align_with_creases(const SourceAtlas& atlas, UVSurface& s, const metrics::UVFidelityOptions& fidelity,
                               const CreaseOptions& options) {
  CreaseStats stats;
  const SourceCreases creases(atlas, options.min_degrees);
  stats.crease_edges = creases.size();
  if (creases.size() == 0) return stats;
  CreaseAligner aligner(atlas, s, fidelity, options, creases);
  aligner.split_crossing_edges(stats);
  stats.moved_points = aligner.move_points_onto_creases();
  stats.flipped_edges = aligner.flip_edges_onto_creases();
  stats.changed = std::move(aligner.changed());
  stats.replaced = std::move(aligner.replaced());
  return stats;
}

}  // namespace simready::uv
