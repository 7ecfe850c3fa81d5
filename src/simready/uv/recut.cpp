#include "simready/uv/recut.hpp"

#include "simready/uv/source_atlas.hpp"
#include "simready/uv/source_face_maps.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <stdexcept>
#include <utility>

namespace simready::uv {
namespace {

constexpr double kPi = 3.14159265358979323846;

double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

/// A corner of a clipped piece in the face's plane: a face corner, a point on a face edge (edge k
/// runs from corner k to corner k + 1) or a point inside.
struct ClipVertex {
  Vec2 p;
  int corner = -1;
  int edge = -1;
};

/// A convex piece of the face; along[i] is the face edge the piece's edge i (from v[i] to
/// v[i + 1]) runs along, -1 inside the face.
struct ClipPolygon {
  std::vector<ClipVertex> v;
  std::vector<int> along;
};

/// The part of \p poly left of the directed line a -> b (one step of Sutherland-Hodgman).
ClipPolygon clip(const ClipPolygon& poly, const Vec2& a, const Vec2& b) {
  ClipPolygon out;
  const Vec2 d = b - a;
  const std::size_t n = poly.v.size();
  for (std::size_t i = 0; i < n; ++i) {
    const ClipVertex &c = poly.v[i], &next = poly.v[(i + 1) % n];
    const int along = poly.along[i];
    const double dc = cross2(d, c.p - a), dn = cross2(d, next.p - a);
    auto crossing = [&] {
      ClipVertex x;
      x.p = c.p + dc / (dc - dn) * (next.p - c.p);
      x.edge = along;
      return x;
    };
    if (dc >= 0) {
      out.v.push_back(c);
      out.along.push_back(along);
      if (dn < 0) {
        out.v.push_back(crossing());
        out.along.push_back(-1);
      }
    } else if (dn >= 0) {
      out.v.push_back(crossing());
      out.along.push_back(along);
    }
  }
  return out;
}

/// The part of \p poly where c0 + g . p >= 0.
ClipPolygon clip_half_plane(const ClipPolygon& poly, const Vec2& g, double c0) {
  const double gg = g.squaredNorm();
  if (!(gg > 0)) return c0 >= 0 ? poly : ClipPolygon{};
  const Vec2 a = -c0 / gg * g;
  return clip(poly, a, a + Vec2(g.y(), -g.x()));  // left of the line: g . (p - a) >= 0
}

double polygon_area(const std::vector<Vec2>& p) {
  double a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) a += cross2(p[i], p[(i + 1) % p.size()]);
  return 0.5 * a;
}

/// The area of a clipped piece (0 when clipped away).
double area_of(const ClipPolygon& poly) {
  if (poly.v.size() < 3) return 0.0;
  std::vector<Vec2> at;
  for (const auto& v : poly.v) at.push_back(v.p);
  return polygon_area(at);
}

double smallest_angle(const Vec2& a, const Vec2& b, const Vec2& c) {
  auto at = [](const Vec2& o, const Vec2& x, const Vec2& y) {
    return std::atan2(std::abs(cross2(x - o, y - o)), (x - o).dot(y - o));
  };
  return std::min({at(a, b, c), at(b, c, a), at(c, a, b)});
}

double smallest_angle3(const Vec3& a, const Vec3& b, const Vec3& c) {
  auto at = [](const Vec3& o, const Vec3& x, const Vec3& y) { return std::atan2((x - o).cross(y - o).norm(), (x - o).dot(y - o)); };
  return std::min({at(a, b, c), at(b, c, a), at(c, a, b)});
}

/// A point of the re-cut face: a corner, a point on edge `edge` at `param` from its start, or a
/// point inside.
struct FacePoint {
  Vec2 p;
  int corner = -1;
  int edge = -1;
  double param = 0;
};

/// The re-cut of one face, in its plane.
struct FaceCut {
  std::vector<FacePoint> points;             ///< the three corners first
  std::vector<std::array<int, 3>> triangles;  ///< into points, counter-clockwise
  std::vector<Index> host;                    ///< per triangle: its source triangle
  std::vector<std::size_t> piece;             ///< per triangle: the piece it tiles
};

/// Tiles the face (c2: its corners in its plane, counter-clockwise) by \p pieces (per source
/// triangle, its clipped polygon), a piece's edge taking the points of the others that lie on it
/// (a T-junction: at a T-vertex of the source, or where one piece is cut along a line the piece
/// beside it is not, as over blub's mouth, a triangle's part cut in two by its neighbour's prism).
/// \return false when they do not tile it cleanly.
bool triangulate_pieces(const std::array<Vec2, 3>& c2, const std::vector<std::pair<Index, ClipPolygon>>& pieces,
                        double weld, FaceCut& cut) {
  cut.points.clear();
  for (int k = 0; k < 3; ++k) cut.points.push_back({c2[k], k, -1, 0});
  auto place = [&](const ClipVertex& v) -> int {
    if (v.corner >= 0) return v.corner;
    int k = v.edge;
    if (k < 0) {  // inside: onto an edge it nearly lies on
      double best = weld;
      for (int e = 0; e < 3; ++e) {
        const Vec2 d = c2[(e + 1) % 3] - c2[e];
        const double dist = std::abs(cross2(d, v.p - c2[e])) / d.norm();
        if (dist < best) best = dist, k = e;
      }
    }
    if (k >= 0) {
      const Vec2 d = c2[(k + 1) % 3] - c2[k];
      const double len = d.norm();
      const double s = std::clamp((v.p - c2[k]).dot(d) / (len * len), 0.0, 1.0);
      if (s * len < weld) return k;
      if ((1 - s) * len < weld) return (k + 1) % 3;
      for (std::size_t i = 3; i < cut.points.size(); ++i)
        if (cut.points[i].edge == k && std::abs(cut.points[i].param - s) * len < weld) return static_cast<int>(i);
      cut.points.push_back({c2[k] + s * d, -1, k, s});
      return static_cast<int>(cut.points.size() - 1);
    }
    for (std::size_t i = 3; i < cut.points.size(); ++i)
      if (cut.points[i].edge < 0 && (cut.points[i].p - v.p).norm() < weld) return static_cast<int>(i);
    cut.points.push_back({v.p, -1, -1, 0});
    return static_cast<int>(cut.points.size() - 1);
  };
  const double face_area = 0.5 * cross2(c2[1] - c2[0], c2[2] - c2[0]);
  const double min_area = 1e-9 * face_area;
  cut.triangles.clear();
  cut.host.clear();
  cut.piece.clear();
  std::vector<std::pair<Index, std::vector<int>>> rings;
  std::vector<std::size_t> ring_piece;
  std::vector<char> used;
  for (std::size_t n = 0; n < pieces.size(); ++n) {
    const auto& [q, poly] = pieces[n];
    std::vector<int> ring;
    for (const ClipVertex& v : poly.v) {
      const int i = place(v);
      if (ring.empty() || ring.back() != i) ring.push_back(i);
    }
    while (ring.size() > 1 && ring.front() == ring.back()) ring.pop_back();
    if (ring.size() < 3) continue;
    std::vector<Vec2> at;
    for (int i : ring) at.push_back(cut.points[i].p);
    if (polygon_area(at) < min_area) continue;  // welded flat
    used.resize(cut.points.size(), 0);
    for (int i : ring) used[i] = 1;
    rings.emplace_back(q, std::move(ring));
    ring_piece.push_back(n);
  }
  used.resize(cut.points.size(), 0);
  for (auto& [q, ring] : rings) {
    // Where pieces meet along a line but are cut at different points on it (one ends where the
    // other runs on: a T-junction), the points of the others on this ring's edges join it, so
    // that neighbouring pieces share every point of their common edge.
    std::vector<int> joined;
    const std::size_t m = ring.size();
    for (std::size_t e = 0; e < m; ++e) {
      const int i = ring[e], j = ring[(e + 1) % m];
      joined.push_back(i);
      const Vec2 a = cut.points[i].p, d = cut.points[j].p - a;
      const double len2 = d.squaredNorm();
      if (!(len2 > 0)) continue;
      std::vector<std::pair<double, int>> on;
      for (std::size_t x = 0; x < cut.points.size(); ++x) {
        if (!used[x] || static_cast<int>(x) == i || static_cast<int>(x) == j) continue;
        const Vec2 r = cut.points[x].p - a;
        const double t = r.dot(d) / len2;
        // On the edge: within a millionth of its length of it, not merely near it. Lines of the
        // clip that meet at one point of the source meet there only nearly where they are walls
        // and bisectors of different triangles' prisms (sofa_raptor: around a sliver of the
        // source, a corner 2e-9 off the edge it ends on, 5e-8 of the edge's length).
        if (t > 0 && t < 1 && std::abs(cross2(d, r)) < 1e-6 * len2) on.emplace_back(t, static_cast<int>(x));
      }
      std::sort(on.begin(), on.end());
      for (const auto& [t, x] : on) joined.push_back(x);
    }
    ring = std::move(joined);
  }
  for (std::size_t r = 0; r < rings.size(); ++r) {
    const auto& [q, ring] = rings[r];
    std::vector<Vec2> at;
    for (int i : ring) at.push_back(cut.points[i].p);
    // A fan from the corner that gives its triangles the largest smallest angle.
    const std::size_t m = ring.size();
    int apex = -1;
    double best = -1;
    for (std::size_t a = 0; a < m; ++a) {
      double worst = kPi;
      for (std::size_t i = 1; i + 1 < m && worst > 0; ++i) {
        const Vec2 &x = at[a], &y = at[(a + i) % m], &z = at[(a + i + 1) % m];
        worst = cross2(y - x, z - x) > 2 * min_area ? std::min(worst, smallest_angle(x, y, z)) : -1;
      }
      if (worst > best) best = worst, apex = static_cast<int>(a);
    }
    if (best > 0) {
      for (std::size_t i = 1; i + 1 < m; ++i) {
        cut.triangles.push_back({ring[apex], ring[(apex + i) % m], ring[(apex + i + 1) % m]});
        cut.host.push_back(q);
        cut.piece.push_back(ring_piece[r]);
      }
      continue;
    }
    // Points joined on several of its edges leave no corner to fan from: a fan from its centroid.
    Vec2 g(0, 0);
    for (const Vec2& x : at) g += x;
    g /= static_cast<double>(m);
    const int c = static_cast<int>(cut.points.size());
    cut.points.push_back({g, -1, -1, 0});
    for (std::size_t i = 0; i < m; ++i) {
      if (!(cross2(at[i] - g, at[(i + 1) % m] - g) > 2 * min_area)) return false;
      cut.triangles.push_back({c, ring[i], ring[(i + 1) % m]});
      cut.host.push_back(q);
      cut.piece.push_back(ring_piece[r]);
    }
  }
  // A tiling: the triangles' area is the face's, every inner edge is met once each way, and the
  // boundary edges run from point to point along the face's edges.
  double area = 0;
  std::map<std::pair<int, int>, int> directed;
  for (const auto& g : cut.triangles) {
    area += 0.5 * cross2(cut.points[g[1]].p - cut.points[g[0]].p, cut.points[g[2]].p - cut.points[g[0]].p);
    for (int k = 0; k < 3; ++k) ++directed[{g[k], g[(k + 1) % 3]}];
  }
  if (std::abs(area - face_area) > 1e-6 * face_area) return false;
  auto on_edge = [&](int i, int k) {
    const FacePoint& p = cut.points[i];
    return p.corner == k || p.corner == (k + 1) % 3 || p.edge == k;
  };
  std::size_t boundary = 0;
  for (const auto& [e, count] : directed) {
    if (count != 1) return false;
    bool along = false;
    for (int k = 0; k < 3; ++k) along = along || (on_edge(e.first, k) && on_edge(e.second, k));
    const bool reverse = directed.count({e.second, e.first}) > 0;
    if (along == reverse) return false;
    boundary += along;
  }
  std::size_t expected = 0;
  for (int k = 0; k < 3; ++k) {
    std::vector<std::pair<double, int>> chain = {{0.0, k}, {1.0, (k + 1) % 3}};
    for (std::size_t i = 3; i < cut.points.size(); ++i)
      if (cut.points[i].edge == k) chain.emplace_back(cut.points[i].param, static_cast<int>(i));
    std::sort(chain.begin(), chain.end());
    for (std::size_t i = 0; i + 1 < chain.size(); ++i)
      if (!directed.count({chain[i].second, chain[i + 1].second})) return false;
    expected += chain.size() - 1;
  }
  return boundary == expected;
}

/// Barycentric coordinates of \p x in the triangle (a, b, c) of the plane.
Vec3 barycentric2(const Vec2& x, const Vec2& a, const Vec2& b, const Vec2& c) {
  const double whole = cross2(b - a, c - a);
  const double u = cross2(c - b, x - b) / whole, v = cross2(a - c, x - c) / whole;
  return {u, v, 1 - u - v};
}

/// The parts of the face (its corners \p c2, counter-clockwise) that none of the convex \p pieces
/// covers, as convex polygons (each piece subtracted in turn by the convex difference: the part
/// outside its edge k and inside its edges before k), those over min_area.
std::vector<ClipPolygon> uncovered_parts(const std::array<Vec2, 3>& c2, const std::vector<std::pair<Index, ClipPolygon>>& pieces,
                                         double min_area) {
  ClipPolygon face;
  for (int k = 0; k < 3; ++k) {
    face.v.push_back({c2[k], k, -1});
    face.along.push_back(k);
  }
  std::vector<ClipPolygon> rest = {std::move(face)};
  for (const auto& [q, piece] : pieces) {
    const std::size_t m = piece.v.size();
    std::vector<ClipPolygon> next;
    for (ClipPolygon& poly : rest) {
      ClipPolygon common = poly;  // clear of the piece: whole (no cuts along its lines)
      for (std::size_t i = 0; i < m && common.v.size() >= 3; ++i) {
        const Vec2 &a = piece.v[i].p, &b = piece.v[(i + 1) % m].p;
        if ((b - a).squaredNorm() > 0) common = clip(common, a, b);
      }
      if (!(area_of(common) > min_area)) {
        next.push_back(std::move(poly));
        continue;
      }
      ClipPolygon inside = std::move(poly);
      for (std::size_t i = 0; i < m && inside.v.size() >= 3; ++i) {
        const Vec2 &a = piece.v[i].p, &b = piece.v[(i + 1) % m].p;
        if (!((b - a).squaredNorm() > 0)) continue;
        ClipPolygon beyond = clip(inside, b, a);
        if (area_of(beyond) > min_area) next.push_back(std::move(beyond));
        inside = clip(inside, a, b);
      }
    }
    rest = std::move(next);
  }
  return rest;
}

/// The face (its corners \p c2 in its plane, whose origin is \p A and axes \p e1, \p e2) cut
/// into the parts closest to each of the source triangles \p near: of the prism over a triangle
/// (the points whose projection onto its plane falls inside it), the part nearer its plane than
/// the plane of any other triangle whose prism holds it. Each plane's side is taken at the face's
/// centroid, so that nearer is a linear test; triangles in one plane (within half a degree and a
/// thousandth of \p scale) are not compared, their prisms partition it. A part is cut along
/// another triangle's prism only where that triangle takes some of it (no cuts along lines
/// nothing is taken at, which would leave T-junctions).
std::vector<std::pair<Index, ClipPolygon>> closest_point_pieces(const SourceAtlas& atlas, const std::vector<Index>& near,
                                                                const Vec3& A, const Vec3& e1, const Vec3& e2,
                                                                const std::array<Vec2, 3>& c2, const Vec3& centroid,
                                                                double scale) {
  struct HalfPlane {
    Vec2 g;
    double c0;  ///< g . p + c0 >= 0 inside
  };
  struct Plane {
    Index q;
    Vec3 n;
    double depth_at_centroid;
    HalfPlane depth;                 ///< the distance from the plane on the centroid's side, over the face's plane
    std::array<HalfPlane, 3> prism;  ///< the prism over the triangle, in the face's plane
  };
  std::vector<Plane> planes;
  for (const Index q : near) {
    const Vec3& nq = atlas.normal(q);
    if (!(nq.squaredNorm() > 0)) continue;
    const Triangle& Q = atlas.triangles()[q];
    const double offset = nq.dot(atlas.points()[Q[0]]);
    const double side = nq.dot(centroid) - offset < 0 ? -1.0 : 1.0;
    Plane P{q, nq, side * (nq.dot(centroid) - offset), {side * Vec2(nq.dot(e1), nq.dot(e2)), side * (nq.dot(A) - offset)}, {}};
    for (int k = 0; k < 3; ++k) {
      const Vec3 &a = atlas.points()[Q[k]], &b = atlas.points()[Q[(k + 1) % 3]];
      const Vec3 m = nq.cross(b - a);  // into the triangle (counter-clockwise about its normal)
      P.prism[k] = {Vec2(m.dot(e1), m.dot(e2)), m.dot(A - a)};
    }
    planes.push_back(P);
  }
  const double same_turn = std::cos(0.5 * kPi / 180);
  const double face_area = 0.5 * cross2(c2[1] - c2[0], c2[2] - c2[0]);
  const double min_area = 1e-9 * face_area;
  std::vector<std::pair<Index, ClipPolygon>> out;
  for (const Plane& P : planes) {
    ClipPolygon face;
    for (int k = 0; k < 3; ++k) {
      face.v.push_back({c2[k], k, -1});
      face.along.push_back(k);
    }
    for (const HalfPlane& h : P.prism) face = clip_half_plane(face, h.g, h.c0);
    if (!(area_of(face) > min_area)) continue;
    std::vector<ClipPolygon> rest = {std::move(face)};
    for (const Plane& O : planes) {
      if (rest.empty()) break;
      if (O.q == P.q) continue;
      if (P.n.dot(O.n) > same_turn && std::abs(O.depth_at_centroid - P.depth_at_centroid) < 1e-3 * scale) continue;
      const HalfPlane nearer{P.depth.g - O.depth.g, P.depth.c0 - O.depth.c0};  // >= 0 where O's plane is the nearer
      std::vector<ClipPolygon> kept;
      for (ClipPolygon& poly : rest) {
        ClipPolygon inside = poly;
        for (const HalfPlane& h : O.prism) inside = clip_half_plane(inside, h.g, h.c0);
        const ClipPolygon taken = clip_half_plane(inside, nearer.g, nearer.c0);
        if (!(area_of(taken) > min_area)) {
          kept.push_back(std::move(poly));  // O takes none of it: whole
          continue;
        }
        // The part outside O's prism (the convex difference), and inside it the part P is nearer.
        ClipPolygon cur = std::move(poly);
        for (const HalfPlane& h : O.prism) {
          ClipPolygon beyond = clip_half_plane(cur, -h.g, -h.c0);
          if (area_of(beyond) > min_area) kept.push_back(std::move(beyond));
          cur = clip_half_plane(cur, h.g, h.c0);
        }
        ClipPolygon mine = clip_half_plane(cur, -nearer.g, -nearer.c0);
        if (area_of(mine) > min_area) kept.push_back(std::move(mine));
      }
      rest = std::move(kept);
    }
    for (ClipPolygon& poly : rest) out.emplace_back(P.q, std::move(poly));
  }
  return out;
}

}  // namespace

RecutResult recut_faces(const SourceAtlas& atlas, UVSurface& s, const std::vector<Index>& faces,
                        const RecutOptions& options, const std::vector<Index>& closest_points_first) {
  if (!(options.tolerance > 0)) throw std::invalid_argument("recut_faces: the tolerance must be positive");
  RecutResult result;
  auto& P = s.points;
  auto& T = s.triangles;
  const std::size_t nt = T.size();
  auto key = [](Index a, Index b) { return std::make_pair(std::min(a, b), std::max(a, b)); };
  // The triangles on both sides of every edge of a listed face.
  std::map<std::pair<Index, Index>, std::array<Index, 2>> sides;
  for (const Index t : faces)
    for (int k = 0; k < 3 && t < nt; ++k) sides.try_emplace(key(T[t][k], T[t][(k + 1) % 3]), std::array<Index, 2>{kNone, kNone});
  for (Index t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k)
      if (auto it = sides.find(key(T[t][k], T[t][(k + 1) % 3])); it != sides.end())
        it->second[it->second[0] == kNone ? 0 : 1] = t;
  std::vector<char> touched(nt, 0);
  result.origin.assign(nt, kNone);
  result.split_across.assign(nt, 0);
  const double min_cos = std::cos(options.max_turn_degrees * kPi / 180);
  std::vector<Index> near;
  for (const Index t : faces) {
    if (t >= nt || touched[t] || !s.has_uv(t) || s.created[t] || s.chart[t] == kNone) continue;
    const Triangle f = T[t];
    std::array<Index, 3> across{};
    bool free = true;
    for (int k = 0; k < 3; ++k) {
      const auto& two = sides.at(key(f[k], f[(k + 1) % 3]));
      across[k] = two[0] == t ? two[1] : two[0];
      free = free && (across[k] == kNone || !touched[across[k]]);
    }
    if (!free) continue;
    const Vec3 A = P[f[0]], B = P[f[1]], C = P[f[2]];  // copies: new points are appended to P
    if (!((B - A).cross(C - A).norm() > 0)) continue;
    const Vec3 n = (B - A).cross(C - A).normalized();
    const Vec3 e1 = (B - A).normalized(), e2 = n.cross(e1);
    auto to_plane = [&](const Vec3& x) { return Vec2((x - A).dot(e1), (x - A).dot(e2)); };
    const std::array<Vec2, 3> c2 = {Vec2(0, 0), to_plane(B), to_plane(C)};
    const double face_area = 0.5 * cross2(c2[1], c2[2]);
    const Vec3 centroid = (A + B + C) / 3;
    const double reach = std::max({(A - centroid).norm(), (B - centroid).norm(), (C - centroid).norm()});
    const double shortest = std::min({(B - A).norm(), (C - B).norm(), (A - C).norm()});
    near.clear();
    atlas.hosts_within(centroid, reach + options.tolerance, near);
    std::sort(near.begin(), near.end());
    struct Candidate {
      double lift;  ///< the source triangle's largest distance from the face's plane over its piece
      Index q;
      ClipPolygon poly;
      std::array<Vec2, 3> q2;
    };
    std::vector<Candidate> candidates;
    std::vector<std::pair<Index, ClipPolygon>> pieces;
    std::vector<std::array<Vec2, 3>> host_corners;
    for (const Index q : near) {
      const Vec3& nq = atlas.normal(q);
      if (nq.dot(n) < min_cos) continue;
      const Triangle& Q = atlas.triangles()[q];
      const std::array<Vec2, 3> q2 = {to_plane(atlas.points()[Q[0]]), to_plane(atlas.points()[Q[1]]),
                                      to_plane(atlas.points()[Q[2]])};
      if (!(cross2(q2[1] - q2[0], q2[2] - q2[0]) > 0)) continue;
      ClipPolygon poly;
      for (int k = 0; k < 3; ++k) {
        poly.v.push_back({c2[k], k, -1});
        poly.along.push_back(k);
      }
      for (int k = 0; k < 3 && !poly.v.empty(); ++k) poly = clip(poly, q2[k], q2[(k + 1) % 3]);
      if (poly.v.size() < 3) continue;
      std::vector<Vec2> at;
      for (const auto& v : poly.v) at.push_back(v.p);
      if (!(polygon_area(at) > 0)) continue;
      // Over its piece the source triangle lies near the face's plane (along the face's normal).
      double lift = 0;
      for (const Vec2& x : at) {
        const Vec3 X = A + x.x() * e1 + x.y() * e2;
        lift = std::max(lift, std::abs((atlas.points()[Q[0]] - X).dot(nq) / n.dot(nq)));
      }
      if (lift > options.tolerance) continue;
      candidates.push_back({lift, q, std::move(poly), q2});
    }
    // Where layers of the source overlap under the face (a pleat, a sheet doubled within the
    // tolerance), the nearer one is the face's: a farther triangle keeps only its piece outside
    // the nearer ones it overlaps (the convex difference: outside each nearer triangle's edge k
    // and inside its edges before k).
    std::sort(candidates.begin(), candidates.end(),
              [](const Candidate& a, const Candidate& b) { return a.lift != b.lift ? a.lift < b.lift : a.q < b.q; });
    std::vector<std::array<Vec2, 3>> nearer;
    for (Candidate& c : candidates) {
      std::vector<ClipPolygon> rest = {std::move(c.poly)};
      for (const auto& h : nearer) {
        std::vector<ClipPolygon> outside;
        for (ClipPolygon& poly : rest) {
          ClipPolygon common = poly;  // a piece clear of h stays whole (no cuts along h's lines)
          for (int k = 0; k < 3 && common.v.size() >= 3; ++k) common = clip(common, h[k], h[(k + 1) % 3]);
          if (!(area_of(common) > 1e-6 * face_area)) {
            outside.push_back(std::move(poly));
            continue;
          }
          ClipPolygon inside = poly;
          for (int k = 0; k < 3 && inside.v.size() >= 3; ++k) {
            ClipPolygon beyond = clip(inside, h[(k + 1) % 3], h[k]);
            if (area_of(beyond) > 1e-6 * face_area) outside.push_back(std::move(beyond));
            inside = clip(inside, h[k], h[(k + 1) % 3]);
          }
        }
        rest = std::move(outside);
      }
      for (ClipPolygon& poly : rest) {
        pieces.emplace_back(c.q, std::move(poly));
        host_corners.push_back(c.q2);
      }
      nearer.push_back(c.q2);
    }
    // Why the projected pieces do not tile the face (0: they do); a whole face over one source
    // triangle is a tiling of one piece.
    // (With \p slivers, 4 where a triangle of the tiling is sharper than the bound.)
    auto untiled_why = [&](const std::vector<std::pair<Index, ClipPolygon>>& by, FaceCut& cut, bool slivers) {
      if (by.empty()) return 1;
      if (by.size() == 1) {
        std::vector<Vec2> at;
        for (const auto& v : by[0].second.v) at.push_back(v.p);
        return std::abs(polygon_area(at) - face_area) > 1e-6 * face_area ? 2 : 0;
      }
      if (!triangulate_pieces(c2, by, options.weld_fraction * shortest, cut)) return 3;
      if (!slivers) return 0;
      // No slivers sharper than the bound (and than the face's own smallest angle).
      const double bound = std::min(options.min_angle_degrees * kPi / 180, smallest_angle(c2[0], c2[1], c2[2]));
      for (const auto& g : cut.triangles)
        if (smallest_angle(cut.points[g[0]].p, cut.points[g[1]].p, cut.points[g[2]].p) < bound) return 4;
      return 0;
    };
    // Where the source under the face does not tile it projected onto its plane (turned away from
    // it, over the rim of a part thinner than a voxel or a fold), or first where asked, the face
    // is cut by its closest points: each piece takes the source triangle closest to it, by the
    // orthogonal projection onto that triangle's plane (uv_extended), which is what the
    // closest-point map (the figures' measure) is there.
    const bool first = std::binary_search(closest_points_first.begin(), closest_points_first.end(), t);
    FaceCut cut;
    std::vector<char> past_rim(pieces.size(), 0);  // per piece: past a rim of the source (created)
    const int why = first ? -1 : untiled_why(pieces, cut, false);
    bool by_closest_point = false;
    if (why != 0 && options.closest_point_pieces) {
      std::vector<Index> facing;  // as the figures match: not turned away by more than 120 degrees
      for (const Index q : near)
        if (atlas.normal(q).dot(n) >= -0.5) facing.push_back(q);
      std::vector<std::pair<Index, ClipPolygon>> closest = closest_point_pieces(atlas, facing, A, e1, e2, c2, centroid, reach);
      std::vector<char> closest_past_rim(closest.size(), 0);
      if (options.rim_reach > 0) {
        // Parts of the face no source triangle is closest to inside its prism: past a rim of the
        // source (the face straddles a hole's rim, its part past it over the cap stage 1 made),
        // or over a convex crease (closest to the edge itself). Past a rim (its centroid's
        // closest source point on one) each is taken by the source triangle that point lies on,
        // by that triangle's map extended; those of its triangles the figures would flag created
        // (beyond_rim, wholly_past_rim) are created. Over a crease the face is refused as before.
        const std::vector<ClipPolygon> left = uncovered_parts(c2, closest, 1e-9 * face_area);
        std::vector<std::pair<Index, ClipPolygon>> past;
        bool all_past = !left.empty();
        for (const ClipPolygon& poly : left) {
          Vec2 g(0, 0);
          for (const auto& v : poly.v) g += v.p;
          g /= static_cast<double>(poly.v.size());
          const Vec3 x = A + g.x() * e1 + g.y() * e2;
          const Host h = atlas.locate(x, n);
          if (h.triangle == kNone || !atlas.has_uv(h.triangle) ||
              !(atlas.distance_to_rim(x, options.rim_reach) <= h.distance * (1 + 1e-6))) {
            all_past = false;
            break;
          }
          past.emplace_back(h.triangle, poly);
        }
        if (all_past)
          for (auto& piece : past) {
            closest.push_back(std::move(piece));
            closest_past_rim.push_back(1);
          }
      }
      FaceCut by_closest;
      if (untiled_why(closest, by_closest, true) == 0) {
        pieces = std::move(closest);
        past_rim = std::move(closest_past_rim);
        cut = std::move(by_closest);
        by_closest_point = true;
      }
    }
    const int refused_why = by_closest_point ? 0 : why >= 0 ? why : untiled_why(pieces, cut, false);
    if (refused_why != 0) {
      ++result.refused;
      ++(refused_why == 1   ? result.refused_no_source
         : refused_why == 2 ? result.refused_uncovered
         : refused_why == 3 ? result.refused_untiled
                            : result.refused_slivers);
      continue;
    }
    if (by_closest_point) ++result.closest_point;
    const bool over_rim = std::find(past_rim.begin(), past_rim.end(), 1) != past_rim.end();
    // A triangle of a part past a rim, as flag_created judges it for the figures.
    auto created_past_rim = [&](const Vec3& a, const Vec3& b, const Vec3& c) {
      const Vec3 x = (a + b + c) / 3;
      const Host h = atlas.locate(x, n);
      return h.triangle != kNone && (beyond_rim(atlas, x, h, options.rim_reach) || wholly_past_rim(atlas, a, b, c, n, options.rim_reach));
    };
    // A source triangle's UV at a point of the face's plane: by the projection that made its piece.
    auto uv_of = [&](Index q, std::size_t piece, const Vec2& x) {
      if (!atlas.has_uv(q)) return Vec2(std::nan(""), std::nan(""));
      if (by_closest_point) return atlas.uv_extended(q, Vec3(A + x.x() * e1 + x.y() * e2));
      const auto& q2 = host_corners[piece];
      const Vec3 w = barycentric2(x, q2[0], q2[1], q2[2]);
      return Vec2(w[0] * atlas.corner_uvs(q)[0] + w[1] * atlas.corner_uvs(q)[1] + w[2] * atlas.corner_uvs(q)[2]);
    };
    if (pieces.size() == 1) {  // wholly over one source triangle: its map
      const Index q = pieces[0].first;
      if (!atlas.has_uv(q)) continue;
      for (int k = 0; k < 3; ++k) s.uvs[t][k] = uv_of(q, 0, c2[k]);
      s.chart[t] = atlas.chart(q);
      if (past_rim[0] && created_past_rim(A, B, C)) s.created[t] = kCreatedRim;
      result.past_rim += over_rim;
      result.origin[t] = t;
      touched[t] = 1;
      ++result.relabelled;
      continue;
    }
    // Points on an edge split the face across it too, where it runs the edge the other way (an
    // open edge, or a face across turned the other way: left as it was).
    std::array<int, 3> across_corner = {-1, -1, -1};  // where the face across starts the edge
    for (int k = 0; k < 3; ++k)
      if (across[k] != kNone)
        for (int i = 0; i < 3; ++i)
          if (T[across[k]][i] == f[(k + 1) % 3] && T[across[k]][(i + 1) % 3] == f[k]) across_corner[k] = i;
    bool open = false;
    for (std::size_t i = 3; i < cut.points.size(); ++i)
      open = open || (cut.points[i].edge >= 0 && across_corner[cut.points[i].edge] < 0);
    if (open) {
      ++result.refused;
      ++result.refused_open_edge;
      continue;
    }
    // Nor, cut by its closest points, slivers in the faces across, split at the points on their edge.
    bool sliver_across = false;
    for (int k = 0; k < 3 && !sliver_across && by_closest_point && options.min_angle_degrees > 0; ++k) {
      if (across[k] == kNone) continue;
      const Vec3& w = P[T[across[k]][(across_corner[k] + 2) % 3]];
      const double bound = std::min(options.min_angle_degrees * kPi / 180, smallest_angle3(P[f[k]], P[f[(k + 1) % 3]], w));
      std::vector<double> at = {0.0, 1.0};
      for (std::size_t i = 3; i < cut.points.size(); ++i)
        if (cut.points[i].edge == k) at.push_back(cut.points[i].param);
      std::sort(at.begin(), at.end());
      for (std::size_t i = 0; i + 1 < at.size() && !sliver_across; ++i) {
        const Vec3 x = P[f[k]] + at[i] * (P[f[(k + 1) % 3]] - P[f[k]]), y = P[f[k]] + at[i + 1] * (P[f[(k + 1) % 3]] - P[f[k]]);
        sliver_across = smallest_angle3(x, y, w) < bound;
      }
    }
    if (sliver_across) {
      ++result.refused;
      ++result.refused_slivers;
      continue;
    }
    std::map<Index, std::size_t> piece_of;
    for (std::size_t i = 0; i < pieces.size(); ++i) piece_of[pieces[i].first] = i;
    // The new points: on an edge exactly on it, inside on the face's plane.
    std::vector<Index> point(cut.points.size());
    for (std::size_t i = 0; i < cut.points.size(); ++i) {
      const FacePoint& p = cut.points[i];
      if (p.corner >= 0) {
        point[i] = f[p.corner];
        continue;
      }
      point[i] = static_cast<Index>(P.size());
      P.push_back(p.edge >= 0 ? Vec3(P[f[p.edge]] + p.param * (P[f[(p.edge + 1) % 3]] - P[f[p.edge]]))
                              : Vec3(A + p.p.x() * e1 + p.p.y() * e2));
    }
    auto add = [&](Index at, const Triangle& g, const std::array<Vec2, 3>& uv, Index chart, char created, bool across_edge) {
      if (at == kNone) {
        at = static_cast<Index>(T.size());
        T.emplace_back();
        s.uvs.emplace_back();
        s.chart.emplace_back();
        s.created.emplace_back();
        result.origin.emplace_back();
        result.split_across.emplace_back();
        touched.emplace_back();
      }
      T[at] = g;
      s.uvs[at] = uv;
      s.chart[at] = chart;
      s.created[at] = created;
      result.origin[at] = t;
      result.split_across[at] = across_edge;
      touched[at] = 1;
    };
    // The face's pieces, each with its own source triangle's map.
    const char face_created = s.created[t];
    for (std::size_t i = 0; i < cut.triangles.size(); ++i) {
      const Index q = cut.host[i];
      std::array<Vec2, 3> uv;
      Triangle g;
      for (int k = 0; k < 3; ++k) {
        const int v = cut.triangles[i][k];
        g[k] = point[v];
        uv[k] = uv_of(q, piece_of.at(q), cut.points[v].p);
      }
      const bool created = past_rim[cut.piece[i]] && created_past_rim(P[g[0]], P[g[1]], P[g[2]]);
      add(i == 0 ? t : kNone, g, uv, atlas.chart(q), created ? kCreatedRim : face_created, false);
    }
    // The faces across: split at the points on their edge, their UVs linear along it as before.
    for (int k = 0; k < 3; ++k) {
      std::vector<std::pair<double, int>> on;
      for (std::size_t i = 3; i < cut.points.size(); ++i)
        if (cut.points[i].edge == k) on.emplace_back(cut.points[i].param, static_cast<int>(i));
      const Index u = across[k];
      if (u == kNone) continue;
      touched[u] = 1;
      if (on.empty()) continue;
      std::sort(on.begin(), on.end());
      const Triangle g = T[u];
      const std::array<Vec2, 3> guv = s.uvs[u];
      const int ku = across_corner[k];
      // u runs the edge from f[k + 1] to f[k]: its points in decreasing parameter.
      const Vec2 &uv_start = guv[(ku + 1) % 3], &uv_end = guv[ku];  // u's UVs at f[k] and f[k + 1]
      std::vector<std::pair<Index, Vec2>> chain = {{g[ku], guv[ku]}};
      for (auto it = on.rbegin(); it != on.rend(); ++it)
        chain.emplace_back(point[it->second], Vec2(uv_start + it->first * (uv_end - uv_start)));
      chain.emplace_back(g[(ku + 1) % 3], guv[(ku + 1) % 3]);
      const Index w = g[(ku + 2) % 3];
      const Vec2 w_uv = guv[(ku + 2) % 3];
      const Index chart = s.chart[u];
      const char u_created = s.created[u];
      for (std::size_t i = 0; i + 1 < chain.size(); ++i)
        add(i == 0 ? u : kNone, {chain[i].first, chain[i + 1].first, w}, {chain[i].second, chain[i + 1].second, w_uv}, chart,
            u_created, true);
      ++result.neighbours;
    }
    ++result.faces;
    result.past_rim += over_rim;
  }
  // Seams: edges between charts, and edges whose ends the two triangles give different UVs.
  if (result.faces + result.relabelled > 0) s.seam_edges = seam_edges_of(s);
  return result;
}

}  // namespace simready::uv
