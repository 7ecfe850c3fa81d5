#include "simready/uv/transfer.hpp"

#include "simready/error.hpp"
#include "simready/mesh/intersections.hpp"
#include "simready/mesh/triangle_bvh.hpp"
#include "simready/remesh/halfedge_mesh.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <unordered_map>

namespace simready::uv {
namespace {

const Vec2 kNoUV(std::nan(""), std::nan(""));

template <class F>
void parallel_for(std::size_t n, F&& f) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) f(i);
  });
}

Vec3 face_normal(const std::vector<Vec3>& p, const Triangle& t) {
  const Vec3 n = (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]);
  const double len = n.norm();
  return len > 0 ? Vec3(n / len) : Vec3::Zero();
}

Vec3 centroid(const std::vector<Vec3>& p, const Triangle& t) { return (p[t[0]] + p[t[1]] + p[t[2]]) / 3.0; }

UVSurface empty_surface(std::vector<Vec3> points, std::vector<Triangle> triangles) {
  UVSurface s;
  s.points = std::move(points);
  s.triangles = std::move(triangles);
  s.uvs.assign(s.triangles.size(), {kNoUV, kNoUV, kNoUV});
  s.chart.assign(s.triangles.size(), kNone);
  s.created.assign(s.triangles.size(), 0);
  return s;
}

/// Corner UVs of every triangle from its chart (s.chart set): each corner is projected inside
/// the chart; the slit rule, and a UV triangle that would turn against its host, replace a
/// triangle's corners by one host's affine map (the "same host primitive" rule).
void corner_uvs_from_charts(const SourceAtlas& atlas, UVSurface& s, const TransferOptions& options) {
  const std::size_t nv = s.points.size(), nt = s.triangles.size();
  const std::vector<Vec3> normals = vertex_normals(s.points, s.triangles);
  // The charts around each vertex, then one projection per (vertex, chart).
  std::vector<std::uint32_t> start(nv + 1, 0);
  for (std::size_t t = 0; t < nt; ++t)
    for (Index v : s.triangles[t]) ++start[v + 1];
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<Index> slot_chart(start[nv], kNone);
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  std::vector<std::array<std::uint32_t, 3>> slot_of(nt);
  for (std::size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const Index v = s.triangles[t][k];
      std::uint32_t found = fill[v];
      for (std::uint32_t i = start[v]; i < fill[v]; ++i)
        if (slot_chart[i] == s.chart[t]) found = i;
      if (found == fill[v]) slot_chart[fill[v]++] = s.chart[t];
      slot_of[t][k] = found;
    }
  std::vector<Vec2> slot_uv(start[nv], kNoUV);
  parallel_for(nv, [&](std::size_t v) {
    for (std::uint32_t i = start[v]; i < fill[v]; ++i) {
      if (slot_chart[i] == kNone) continue;
      slot_uv[i] = atlas.uv_at(atlas.locate(s.points[v], normals[v], slot_chart[i]));
    }
  });
  std::vector<char> same_host(nt, 0);
  parallel_for(nt, [&](std::size_t t) {
    if (s.chart[t] == kNone) {
      s.uvs[t] = {kNoUV, kNoUV, kNoUV};
      return;
    }
    for (int k = 0; k < 3; ++k) s.uvs[t][k] = slot_uv[slot_of[t][k]];
    const Triangle& tri = s.triangles[t];
    const Vec3 g = centroid(s.points, tri), n = face_normal(s.points, tri);
    if (options.jump > 0) {
      // A corner on a jump of the map (see TransferOptions::jump) may have been projected onto
      // the other side: the host of a point just inside the triangle from the corner tells the
      // triangle's own side, and the corner's closest point on it the UV on that side (the map
      // does not extend past a rim: there the closest point stays on it). The corner's own UV is
      // another side's when it is more than the jump tolerance from that UV and from the host's
      // affine map extended to the corner (which is what the UV is across a crease of the
      // source, where the corner's closest point lies on a neighbouring triangle).
      for (int k = 0; k < 3; ++k) {
        const Vec3& x = s.points[tri[k]];
        const Host inside = atlas.locate(x + 0.05 * (g - x), n, s.chart[t]);
        if (!inside.found() || atlas.chart(inside.triangle) != s.chart[t]) continue;
        const Host on_side = atlas.closest_on(inside.triangle, x);
        const Vec2 uv_side = atlas.uv_at(on_side);
        const double apart = (uv_side - s.uvs[t][k]).norm();
        if (apart <= options.jump) continue;
        if ((atlas.uv_extended(inside.triangle, x) - s.uvs[t][k]).norm() <= options.jump) continue;
        s.uvs[t][k] = uv_side;
      }
    }
    // The slit rule needs the chart's own host; the flip check only a host of the chart, and the
    // closest one mostly is (a search restricted to a chart is slow where charts are tiny).
    const Host hc = options.slit_jump > 0 ? atlas.locate(g, n, s.chart[t]) : atlas.locate(g, n);
    if (!atlas.has_uv(hc.triangle) || atlas.chart(hc.triangle) != s.chart[t]) return;
    // A triangle whose UVs turn the other way from its host's (a sliver beside a seam whose
    // corners were projected apart), unless the host is itself a fold of the source's map.
    const auto& u = s.uvs[t];
    const double turn = signed_area2(u[0], u[1], u[2]);
    const double host_turn = atlas.uv_area2(hc.triangle);
    const bool flipped = options.flip_repair > 0 && turn != 0 && host_turn != 0 && (turn > 0) != (host_turn > 0) &&
                         !atlas.folded(hc.triangle);
    if (options.slit_jump <= 0 && !flipped) return;
    std::array<Vec2, 3> extended;
    double moved = 0;
    for (int k = 0; k < 3; ++k) {
      extended[k] = atlas.uv_extended(hc.triangle, s.points[tri[k]]);
      moved = std::max(moved, (extended[k] - s.uvs[t][k]).norm());
    }
    bool repair = false;
    if (flipped) {
      // The host's map, unless it strays from the source inside the triangle more than the
      // corners' own UVs do (beyond flip_repair): the centroid and the points halfway to the corners.
      repair = moved <= options.flip_repair;
      if (!repair) {
        double own = 0, host = 0;
        for (int k = -1; k < 3; ++k) {
          const Vec3 w = k < 0 ? Vec3(1, 1, 1) / 3.0 : Vec3(Vec3(1, 1, 1) / 6.0 + 0.5 * Vec3::Unit(k));
          const Vec3 x = w[0] * s.points[tri[0]] + w[1] * s.points[tri[1]] + w[2] * s.points[tri[2]];
          const Vec2 source = atlas.uv_at(atlas.locate(x, n, s.chart[t]));
          own = std::max(own, (w[0] * u[0] + w[1] * u[1] + w[2] * u[2] - source).norm());
          host = std::max(host, (w[0] * extended[0] + w[1] * extended[1] + w[2] * extended[2] - source).norm());
        }
        repair = host <= std::max(own, options.flip_repair);
      }
    }
    if ((options.slit_jump > 0 && moved > options.slit_jump) || repair) {
      s.uvs[t] = extended;
      same_host[t] = 1;
    }
  });
  s.same_host_triangles = static_cast<std::size_t>(std::count(same_host.begin(), same_host.end(), 1));
}

/// The UV triangle t gives its corner at point v.
const Vec2& corner_uv(const UVSurface& s, Index t, Index v) {
  for (int k = 0; k < 3; ++k)
    if (s.triangles[t][k] == v) return s.uvs[t][k];
  return s.uvs[t][0];
}

/// Every triangle's edges as ((smaller point, larger point), triangle), sorted: the two
/// triangles of an interior edge of a manifold come next to each other.
using HalfEdge = std::pair<std::pair<Index, Index>, Index>;
std::vector<HalfEdge> sorted_half_edges(const std::vector<Triangle>& triangles) {
  std::vector<HalfEdge> half;
  half.reserve(3 * triangles.size());
  for (Index t = 0; t < triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const Index a = triangles[t][k], b = triangles[t][(k + 1) % 3];
      half.push_back({{std::min(a, b), std::max(a, b)}, t});
    }
  std::sort(half.begin(), half.end());
  return half;
}

/// Sorted small set of chart labels (a vertex on a seam belongs to every chart that meets there).
using Labels = std::vector<Index>;

bool intersects(const Labels& a, const Labels& b) {
  for (Index x : a)
    if (std::binary_search(b.begin(), b.end(), x)) return true;
  return false;
}

Labels common(const Labels& a, const Labels& b) {
  Labels out;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

Labels make_labels(Index a, Index b) {
  if (a == b) return {a};
  return a < b ? Labels{a, b} : Labels{b, a};
}

/// Adds chart c to l (kept sorted, once).
void add_label(Labels& l, Index c) {
  const auto at = std::lower_bound(l.begin(), l.end(), c);
  if (at == l.end() || *at != c) l.insert(at, c);
}

double corner_angle(const Vec3& at, const Vec3& a, const Vec3& b) {
  const Vec3 u = a - at, v = b - at;
  const double nu = u.norm(), nv = v.norm();
  if (nu == 0 || nv == 0) return 0;
  return std::acos(std::clamp(u.dot(v) / (nu * nv), -1.0, 1.0));
}

/// Halvings of an edge of length \p len that bring a bisection down to 1e-4 of \p min_len (at
/// least 8, at most 40).
int bisection_steps(double len, double min_len) {
  return std::min(40, std::max(8, static_cast<int>(std::ceil(std::log2(std::max(2.0, len / (1e-4 * min_len + 1e-300)))))));
}

double min_angle(const Vec3& a, const Vec3& b, const Vec3& c) {
  return std::min({corner_angle(a, b, c), corner_angle(b, c, a), corner_angle(c, a, b)});
}

/// Needles and caps the cut leaves where a seam grazes a triangle or several seams meet. First,
/// edges shorter than \p tiny (points the snaps put nearly on top of each other) are collapsed,
/// the kept point taking the charts of both. Then a needle's short edge is collapsed when the
/// charts of the point it removes are among those of the point it keeps (so every seam keeps its
/// course), and a cap's long edge is flipped when both new triangles keep a common chart. Nothing
/// may fold, and a change must raise the smallest angle. Nothing changes around a \p frozen
/// point (its triangles keep their shape).
void remove_needles(std::vector<Vec3>& P, std::vector<Triangle>& T, std::vector<Labels>& label,
                    const std::vector<char>& frozen, double below_degrees, double tiny) {
  // A surface the half-edge structure cannot hold (a triangle naming a point twice, a
  // non-manifold edge) is left as it is: the verification that follows refuses it.
  std::unique_ptr<HalfedgeMesh> structure;
  try {
    structure = std::make_unique<HalfedgeMesh>(P, T);
  } catch (const std::exception&) {
    return;
  }
  HalfedgeMesh& m = *structure;
  const double below = below_degrees * M_PI / 180.0;
  auto subset = [](const Labels& a, const Labels& b) { return std::includes(b.begin(), b.end(), a.begin(), a.end()); };
  auto normal = [](const Vec3& a, const Vec3& b, const Vec3& c) { return Vec3((b - a).cross(c - a)); };
  auto face_min_angle = [&](Index f) {
    const Index h = m.face_halfedge(f);
    return min_angle(m.point(m.from_vertex(h)), m.point(m.to_vertex(h)), m.point(m.to_vertex(m.next(h))));
  };
  // Collapsing h (from -> to): every other triangle of `from` moves its corner to `to`.
  auto collapse_keeps_shape = [&](Index h, double floor) {
    const Index from = m.from_vertex(h), to = m.to_vertex(h);
    if (frozen[from] || frozen[to]) return false;
    bool ok = true;
    m.for_each_outgoing(from, [&](Index g) {
      if (!ok || m.is_boundary_halfedge(g)) return;
      const Index a = m.to_vertex(g), b = m.to_vertex(m.next(g));
      if (a == to || b == to) return;  // one of the two triangles that go
      const Vec3 before = normal(m.point(from), m.point(a), m.point(b)), after = normal(m.point(to), m.point(a), m.point(b));
      if (!(after.dot(before) > 0.5 * before.norm() * after.norm()) || min_angle(m.point(to), m.point(a), m.point(b)) <= floor)
        ok = false;
    });
    return ok;
  };
  for (Index e = 0; e < m.num_edges(); ++e) {
    if (m.is_removed_edge(e)) continue;
    const Index h0 = HalfedgeMesh::halfedge(e, 0);
    if ((m.point(m.from_vertex(h0)) - m.point(m.to_vertex(h0))).norm() >= tiny) continue;
    for (Index h : {h0, HalfedgeMesh::opposite(h0)}) {
      const Index from = m.from_vertex(h), to = m.to_vertex(h);
      if (!m.is_collapse_ok(h) || !collapse_keeps_shape(h, 0.0)) continue;
      Labels joined;
      std::set_union(label[from].begin(), label[from].end(), label[to].begin(), label[to].end(), std::back_inserter(joined));
      label[to] = std::move(joined);
      m.collapse_edge(h);
      break;
    }
  }
  std::size_t changes = 1;
  for (int pass = 0; pass < 4 && changes > 0; ++pass) {
    changes = 0;
    for (Index f = 0; f < m.num_faces(); ++f) {
      if (m.is_removed_face(f)) continue;
      const double worst = face_min_angle(f);
      if (worst >= below) continue;
      // The halfedges of f by the angle facing them: h_short faces the smallest angle.
      Index hs = m.face_halfedge(f), hl = hs;
      double smallest = 10, largest = -1;
      for (Index h = m.face_halfedge(f), k = 0; k < 3; ++k, h = m.next(h)) {
        const Index opposite_corner = m.to_vertex(m.next(h));
        const double a = corner_angle(m.point(opposite_corner), m.point(m.from_vertex(h)), m.point(m.to_vertex(h)));
        if (a < smallest) smallest = a, hs = h;
        if (a > largest) largest = a, hl = h;
      }
      const double shortest_length = (m.point(m.from_vertex(hs)) - m.point(m.to_vertex(hs))).norm();
      const double longest_length = (m.point(m.from_vertex(hl)) - m.point(m.to_vertex(hl))).norm();
      if (shortest_length < 0.3 * longest_length) {
        // A needle (or a cap with its apex near an end): collapse the short edge, one way or the
        // other; first where the charts allow it as they are, else joining the two points' charts
        // (the point moves by less than a third of the triangle's size).
        bool done = false;
        for (int join = 0; join < 2 && !done; ++join)
          for (Index h : {hs, HalfedgeMesh::opposite(hs)}) {
            const Index from = m.from_vertex(h), to = m.to_vertex(h);
            if ((!join && !subset(label[from], label[to])) || !m.is_collapse_ok(h) || !collapse_keeps_shape(h, worst)) continue;
            if (join) {
              Labels joined;
              std::set_union(label[from].begin(), label[from].end(), label[to].begin(), label[to].end(), std::back_inserter(joined));
              label[to] = std::move(joined);
            }
            m.collapse_edge(h);
            ++changes;
            done = true;
            break;
          }
        if (done) continue;
      }
      if (largest > 150.0 * M_PI / 180.0) {
        // A cap: flip its long edge; when that edge is a seam (the flip would cross it), move
        // the apex, if it is on no seam, half way to the centre of its neighbours instead.
        const Index e = HalfedgeMesh::edge(hl);
        const Index a = m.from_vertex(hl), b = m.to_vertex(hl), c = m.to_vertex(m.next(hl));
        if (!m.is_boundary_edge(e) && m.is_flip_ok(e) &&
            !(frozen[a] || frozen[b] || frozen[c] || frozen[m.to_vertex(m.next(HalfedgeMesh::opposite(hl)))])) {
          const Index d = m.to_vertex(m.next(HalfedgeMesh::opposite(hl)));
          const double before = std::min(worst, min_angle(m.point(b), m.point(a), m.point(d)));
          const double after = std::min(min_angle(m.point(a), m.point(d), m.point(c)), min_angle(m.point(d), m.point(b), m.point(c)));
          const Vec3 n = normal(m.point(a), m.point(b), m.point(c)) + normal(m.point(b), m.point(a), m.point(d));
          if (after > before && normal(m.point(a), m.point(d), m.point(c)).dot(n) > 0 &&
              normal(m.point(d), m.point(b), m.point(c)).dot(n) > 0) {
            // An apex on the long edge itself lies on the chart across it too.
            Labels apex = label[c];
            if (largest > 179.0 * M_PI / 180.0) {
              const Labels across = common(common(label[a], label[b]), label[d]);
              Labels joined;
              std::set_union(apex.begin(), apex.end(), across.begin(), across.end(), std::back_inserter(joined));
              apex = std::move(joined);
            }
            if (!common(common(label[a], label[d]), apex).empty() && !common(common(label[d], label[b]), apex).empty()) {
              label[c] = std::move(apex);
              m.flip_edge(e);
              ++changes;
              continue;
            }
          }
        }
        if (label[c].size() != 1 || m.is_boundary_vertex(c) || frozen[c]) continue;
        Vec3 centre = Vec3::Zero();
        int ring = 0;
        m.for_each_outgoing(c, [&](Index g) {
          centre += m.point(m.to_vertex(g));
          ++ring;
        });
        const Vec3 old = m.point(c), moved = 0.5 * (old + centre / std::max(ring, 1));
        // Every triangle of c must keep its orientation and the worst of them get better.
        double worst_before = M_PI, worst_after = M_PI;
        bool folds = false;
        m.for_each_outgoing(c, [&](Index g) {
          if (m.is_boundary_halfedge(g)) return;
          const Vec3 &p1 = m.point(m.to_vertex(g)), &p2 = m.point(m.to_vertex(m.next(g)));
          const Vec3 n0 = normal(old, p1, p2), n1 = normal(moved, p1, p2);
          if (!(n1.dot(n0) > 0.5 * n0.norm() * n1.norm())) folds = true;
          worst_before = std::min(worst_before, min_angle(old, p1, p2));
          worst_after = std::min(worst_after, min_angle(moved, p1, p2));
        });
        if (folds || worst_after <= worst_before) continue;
        m.point(c) = moved;
        ++changes;
      }
    }
  }
  std::vector<Index> map;
  std::vector<Vec3> points;
  std::vector<Triangle> triangles;
  m.export_triangles(points, triangles, &map);
  std::vector<Labels> labels(points.size());
  for (std::size_t v = 0; v < map.size(); ++v)
    if (map[v] != kNone) labels[map[v]] = std::move(label[v]);
  P = std::move(points);
  T = std::move(triangles);
  label = std::move(labels);
}

}  // namespace

TransferMode parse_transfer_mode(const std::string& text) {
  if (text == "none") return TransferMode::none;
  if (text == "nearest") return TransferMode::nearest;
  if (text == "island") return TransferMode::island;
  if (text == "cut") return TransferMode::cut;
  throw InputError("--uv-transfer", "unknown mode '" + text + "' (expected cut, island, nearest or none)");
}

const char* to_string(TransferMode mode) {
  switch (mode) {
    case TransferMode::none: return "none";
    case TransferMode::nearest: return "nearest";
    case TransferMode::island: return "island";
    case TransferMode::cut: return "cut";
  }
  return "?";
}

namespace {

/// \p normal turned from its host's by more than \p degrees (kCreatedFacingDegrees, or
/// kRimFacingDegrees near a rim) and less than kSheetBackDegrees. A zero normal (a degenerate
/// triangle) has no facing to judge.
bool turned_away(const SourceAtlas& atlas, const Vec3& normal, const Host& host,
                 double degrees = kCreatedFacingDegrees) {
  const double turned = std::cos(degrees * M_PI / 180.0), back = std::cos(kSheetBackDegrees * M_PI / 180.0);
  if (!(normal.squaredNorm() > 0)) return false;
  const double facing = normal.dot(atlas.normal(host.triangle));
  return facing < turned && facing > back;
}

}  // namespace

bool beyond_rim(const SourceAtlas& atlas, const Vec3& c, const Host& h, double reach) {
  const Vec3& n = atlas.normal(h.triangle);
  const Vec3 d = c - h.point;
  const double off = std::abs(d.dot(n)), along = (d - d.dot(n) * n).norm();
  if (!(along > off)) return false;
  return atlas.distance_to_rim(c, reach) <= h.distance * (1 + 1e-6);
}

bool wholly_past_rim(const SourceAtlas& atlas, const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& n, double reach) {
  for (const Vec3& x : {Vec3((a + b + c) / 3), a, b, c}) {
    const Host h = atlas.locate(x, n);
    if (h.triangle == kNone || !(atlas.distance_to_rim(x, reach) <= h.distance * (1 + 1e-6))) return false;
  }
  return true;
}

void flag_created(const SourceAtlas& atlas, UVSurface& s, double created_distance, bool turned,
                  const std::function<bool(const Vec3&)>& cut_against) {
  s.created.resize(s.triangles.size());
  // Judged by the triangle's normal and by the surface's around it (the mean of its corners'
  // vertex normals), created only when both turn away: an isosurface left unremeshed over a
  // sheet thinner than a voxel is a staircase whose steps face every way, but the surface they
  // make faces the sheet.
  const std::vector<Vec3> normals = turned ? vertex_normals(s.points, s.triangles) : std::vector<Vec3>();
  const double rim_reach = kRimReach * created_distance;
  parallel_for(s.triangles.size(), [&](std::size_t t) {
    const Triangle& tri = s.triangles[t];
    const Vec3 c = centroid(s.points, tri), own = face_normal(s.points, tri);
    const Host h = atlas.locate(c, own);
    if (h.triangle == kNone || h.distance > created_distance) {
      s.created[t] = kCreatedFar;
      return;
    }
    s.created[t] = 0;
    if (cut_against && cut_against(c)) {
      s.created[t] = kCreatedContact;
      return;
    }
    if (turned && beyond_rim(atlas, c, h, rim_reach)) {
      s.created[t] = kCreatedRim;
      return;
    }
    // Wholly past a rim, whichever way it turns; turned past kCreatedFacingDegrees it spans a gap
    // (below), as the faces of a rim's wall do. Its corners are looked at only where the
    // centroid's closest point is on a rim.
    const bool past = turned && atlas.distance_to_rim(c, rim_reach) <= h.distance * (1 + 1e-6) &&
                      wholly_past_rim(atlas, s.points[tri[0]], s.points[tri[1]], s.points[tri[2]], own, rim_reach);
    if (!turned || !turned_away(atlas, own, h, kRimFacingDegrees)) {
      if (past) s.created[t] = kCreatedRim;
      return;
    }
    if (turned_away(atlas, own, h)) {
      Vec3 around = normals[tri[0]] + normals[tri[1]] + normals[tri[2]];
      around = around.squaredNorm() > 0 ? Vec3(around.normalized()) : own;
      if (around == own || on_created_surface(atlas, c, around, created_distance)) {
        s.created[t] = kCreatedTurned;
        return;
      }
    }
    if (past || atlas.distance_to_rim(c, rim_reach) <= rim_reach) s.created[t] = kCreatedRim;
  });
}

bool on_created_surface(const SourceAtlas& atlas, const Vec3& centroid, const Vec3& normal, double created_distance) {
  const Host h = atlas.locate(centroid, normal);
  return h.triangle == kNone || h.distance > created_distance || turned_away(atlas, normal, h);
}

std::vector<Vec3> vertex_normals(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles) {
  std::vector<Vec3> n(points.size(), Vec3::Zero());
  for (const Triangle& t : triangles) {
    const Vec3 a = (points[t[1]] - points[t[0]]).cross(points[t[2]] - points[t[0]]);
    for (Index v : t) n[v] += a;
  }
  for (Vec3& x : n) {
    const double len = x.norm();
    x = len > 0 ? Vec3(x / len) : Vec3::Zero();
  }
  return n;
}

UVSurface transfer_nearest(const SourceAtlas& atlas, const std::vector<Vec3>& points,
                           const std::vector<Triangle>& triangles, const TransferOptions& options) {
  UVSurface s = empty_surface(points, triangles);
  const std::vector<Vec3> normals = vertex_normals(points, triangles);
  std::vector<Host> host(points.size());
  parallel_for(points.size(), [&](std::size_t v) { host[v] = atlas.locate(points[v], normals[v]); });
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    bool all = true;
    for (Index v : triangles[t]) all = all && atlas.has_uv(host[v].triangle);
    if (!all) continue;
    for (int k = 0; k < 3; ++k) s.uvs[t][k] = atlas.uv_at(host[triangles[t][k]]);
    s.chart[t] = atlas.chart(host[triangles[t][0]].triangle);
  }
  flag_created(atlas, s, options.created_distance, false);
  return s;
}

UVSurface transfer_island(const SourceAtlas& atlas, const std::vector<Vec3>& points,
                          const std::vector<Triangle>& triangles, const TransferOptions& options) {
  UVSurface s = empty_surface(points, triangles);
  // Seven points per triangle vote for its chart: the centroid and the three points halfway to
  // the corners count twice, the edge midpoints once, approximating the area of each chart's share.
  static const double w[7][3] = {{1 / 3.0, 1 / 3.0, 1 / 3.0}, {2 / 3.0, 1 / 6.0, 1 / 6.0}, {1 / 6.0, 2 / 3.0, 1 / 6.0},
                                 {1 / 6.0, 1 / 6.0, 2 / 3.0}, {0.5, 0.5, 0}, {0, 0.5, 0.5}, {0.5, 0, 0.5}};
  static const int weight[7] = {2, 2, 2, 2, 1, 1, 1};
  parallel_for(triangles.size(), [&](std::size_t t) {
    const Triangle& tri = triangles[t];
    const Vec3 n = face_normal(points, tri);
    std::array<Index, 7> chart;
    std::array<int, 7> votes{};
    int kinds = 0;
    for (int i = 0; i < 7; ++i) {
      const Vec3 x = w[i][0] * points[tri[0]] + w[i][1] * points[tri[1]] + w[i][2] * points[tri[2]];
      const Index c = atlas.chart(atlas.locate(x, n).triangle);
      int j = 0;
      while (j < kinds && chart[j] != c) ++j;
      if (j == kinds) chart[kinds++] = c;
      votes[j] += weight[i];
    }
    const int best = static_cast<int>(std::max_element(votes.begin(), votes.begin() + kinds) - votes.begin());
    s.chart[t] = chart[best];
  });
  corner_uvs_from_charts(atlas, s, options);
  flag_created(atlas, s, options.created_distance, false);
  return s;
}

std::size_t relabel_seam_triangles(const SourceAtlas& atlas, UVSurface& s, const std::function<bool(Index)>& misfit,
                                   const std::function<double(Index, const std::array<Vec2, 3>&)>& error) {
  const std::size_t nt = s.triangles.size();
  std::vector<Index> candidates;
  for (Index t = 0; t < nt; ++t)
    if (s.has_uv(t) && misfit(t)) candidates.push_back(t);
  if (candidates.empty()) return 0;
  // The charts at every point (of the triangles around it).
  std::vector<Labels> charts_at(s.points.size());
  for (Index t = 0; t < nt; ++t)
    if (s.chart[t] != kNone)
      for (Index v : s.triangles[t]) add_label(charts_at[v], s.chart[t]);
  const std::vector<Vec3> normals = vertex_normals(s.points, s.triangles);
  std::vector<Index> new_chart(candidates.size(), kNone);
  std::vector<std::array<Vec2, 3>> new_uvs(candidates.size());
  parallel_for(candidates.size(), [&](std::size_t i) {
    const Index t = candidates[i];
    const Triangle& tri = s.triangles[t];
    double best = error(t, s.uvs[t]);
    if (!(best > 0)) return;
    const double now = best;
    // The charts of an edge of the triangle (the seam may run along one edge while the third
    // corner lies just across it).
    Labels shared = common(charts_at[tri[0]], charts_at[tri[1]]);
    for (const Labels& more : {common(charts_at[tri[1]], charts_at[tri[2]]), common(charts_at[tri[2]], charts_at[tri[0]])})
      for (const Index c : more) add_label(shared, c);
    const Vec3 g = centroid(s.points, tri), n = face_normal(s.points, tri);
    for (const Index c : shared) {
      if (c == s.chart[t]) continue;
      // Each corner projected inside the chart, or (a corner off the chart lands on its border)
      // the affine map of the chart's host at the centroid extended to every corner.
      const Host h = atlas.locate(g, n, c);
      if (!h.found() || atlas.chart(h.triangle) != c) continue;
      std::array<Vec2, 3> projected, extended;
      for (int k = 0; k < 3; ++k) {
        projected[k] = atlas.uv_at(atlas.locate(s.points[tri[k]], normals[tri[k]], c));
        extended[k] = atlas.uv_extended(h.triangle, s.points[tri[k]]);
      }
      // UVs that would turn against the chart's host (unless the host is a fold of the source's
      // map, or the triangle faces away from it) are no candidates: a flip is a defect of its own.
      const double host_turn = atlas.uv_area2(h.triangle);
      const bool facing = n.dot(atlas.normal(h.triangle)) >= 0;
      for (const auto& uvs : {projected, extended}) {
        const double turn = signed_area2(uvs[0], uvs[1], uvs[2]);
        const bool against = turn != 0 && host_turn != 0 && ((turn > 0) != (host_turn > 0)) == facing;
        if (against && !atlas.folded(h.triangle)) continue;
        const double e = error(t, uvs);
        if (e < best && e <= 0.5 * now) best = e, new_chart[i] = c, new_uvs[i] = uvs;
      }
    }
  });
  std::size_t changed = 0;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (new_chart[i] == kNone) continue;
    const Index t = candidates[i];
    s.chart[t] = new_chart[i];
    s.uvs[t] = new_uvs[i];
    // Its edges are listed, so that those across which its UVs differ from a neighbour's of the
    // same chart stay seams below.
    for (int k = 0; k < 3; ++k) {
      const Index a = s.triangles[t][k], b = s.triangles[t][(k + 1) % 3];
      s.seam_edges.emplace_back(std::min(a, b), std::max(a, b));
    }
    ++changed;
  }
  if (changed > 0) {
    // Seam edges again: between triangles of different charts, and the listed ones inside one
    // chart whose two triangles still give a shared corner different UVs (the jumps).
    const std::vector<HalfEdge> half = sorted_half_edges(s.triangles);
    std::vector<std::pair<Index, Index>> listed;
    for (const auto& [a, b] : s.seam_edges) listed.emplace_back(std::min(a, b), std::max(a, b));
    std::sort(listed.begin(), listed.end());
    std::vector<std::pair<Index, Index>> seams;
    for (std::size_t i = 0; i + 1 < half.size(); ++i) {
      if (half[i].first != half[i + 1].first) continue;
      const Index f = half[i].second, h = half[i + 1].second;
      bool seam = s.chart[f] != s.chart[h];
      if (!seam && std::binary_search(listed.begin(), listed.end(), half[i].first))
        for (const Index v : {half[i].first.first, half[i].first.second})
          seam = seam || (corner_uv(s, f, v) - corner_uv(s, h, v)).norm() > 1e-9;
      if (seam) seams.push_back(half[i].first);
    }
    s.seam_edges = std::move(seams);
  }
  return changed;
}

UVSurface cut_along_seams(const SourceAtlas& atlas, const std::vector<Vec3>& points_in,
                          const std::vector<Triangle>& triangles_in, const TransferOptions& options) {
  std::vector<Vec3> P = points_in;
  std::vector<Triangle> T = triangles_in;
  auto chart_at = [&](const Vec3& x, const Vec3& n) { return atlas.chart(atlas.locate(x, n).triangle); };
  std::vector<Labels> label(P.size());
  {
    const std::vector<Vec3> normals = vertex_normals(P, T);
    parallel_for(P.size(), [&](std::size_t v) { label[v] = {chart_at(P[v], normals[v])}; });
  }
  UVSurface s;
  const double min_len = options.min_edge_length;
  // Whether a snap may move point v; one that may not takes the seam where it is (the seam, not
  // the point, moves by up to the snap ratio).
  auto may_move = [&](Index v) { return !options.keep_positions_at || !options.keep_positions_at(P[v]); };

  struct Edge {
    Index a, b;   // a < b
    Index face;   // one triangle with the edge (for its normal)
  };
  // What a round does to an edge: nothing, split at a point, or move one end onto the seam.
  struct Decision {
    enum Kind : std::uint8_t { keep, split, snap_a, snap_b } kind = keep;
    Vec3 at = Vec3::Zero();
    Labels labels;
    bool jump = false;  // the point is on a jump of the closest-point map inside one chart
    bool kink = false;  // the point is on a bend of the map inside one chart
    bool in_place = false;  // a snap that leaves the point where it is and adds the chart across
  };
  // Every point by a grid of min_len cells, so that no new point is put on top of an existing
  // one: around points that may not move, the rounds can come back to a crossing they split
  // already, and two points a rounding error apart make TetGen refuse the surface.
  std::unordered_map<std::uint64_t, std::vector<Index>> grid;
  auto cell_key = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return (static_cast<std::uint64_t>(i & 0x1FFFFF) << 42) | (static_cast<std::uint64_t>(j & 0x1FFFFF) << 21) |
           static_cast<std::uint64_t>(k & 0x1FFFFF);
  };
  auto cell_of = [&](const Vec3& x) {
    return std::array<std::int64_t, 3>{static_cast<std::int64_t>(std::floor(x.x() / min_len)),
                                       static_cast<std::int64_t>(std::floor(x.y() / min_len)),
                                       static_cast<std::int64_t>(std::floor(x.z() / min_len))};
  };
  auto register_point = [&](Index v) {
    const auto c = cell_of(P[v]);
    grid[cell_key(c[0], c[1], c[2])].push_back(v);
  };
  auto taken = [&](const Vec3& x) {
    const auto c = cell_of(x);
    for (int i = -1; i <= 1; ++i)
      for (int j = -1; j <= 1; ++j)
        for (int k = -1; k <= 1; ++k) {
          const auto it = grid.find(cell_key(c[0] + i, c[1] + j, c[2] + k));
          if (it == grid.end()) continue;
          for (Index v : it->second)
            if ((P[v] - x).norm() < 1e-3 * min_len) return true;
        }
    return false;
  };
  for (Index v = 0; v < P.size(); ++v) register_point(v);
  // Vertices on a jump: their own projection may land on either side, so jump tests at an edge's
  // end start a little inside the edge there.
  std::vector<char> on_jump(P.size(), 0);
  // Points on a bend (a kink cut's splits and snaps): a kink snap moves no point off its bend,
  // or points would hop from one bend to the next where bends cross.
  std::vector<char> on_kink(P.size(), 0);
  const double jump = options.jump;
  // Bisection along p0 -> p1 (normal n) for the point where the chart leaves the labels \p in,
  // from the parameter lo (in them) to 1: c_lo and c_hi are updated to the charts on either side
  // as they are found. \return the parameter.
  auto leave_labels = [&](const Vec3& p0, const Vec3& p1, const Vec3& n, double lo, const Labels& in, Index& c_lo,
                          Index& c_hi) {
    double hi = 1;
    for (int it = 0, steps = bisection_steps((p1 - p0).norm(), min_len); it < steps; ++it) {
      const double u = 0.5 * (lo + hi);
      const Index c = chart_at(p0 + u * (p1 - p0), n);
      if (std::binary_search(in.begin(), in.end(), c)) {
        lo = u;
        c_lo = c;
      } else {
        hi = u;
        c_hi = c;
      }
    }
    return 0.5 * (lo + hi);
  };
  // Whether the UV map along the edge a -> b (both ends in chart c) jumps, and where: the hosts
  // near the ends each predict the other's UV by their affine map; when both predictions miss by
  // more than the jump tolerance, a bisection finds the parameter where the host changes side
  // (the side whose bracket end's map predicts the UV there better). Where the two sides agree
  // there, the map bends instead of jumping; with \p kink_tolerance > 0, *kink tells whether the
  // edge's linear UVs miss the map there by more than that. \return the parameter, or a negative
  // value when the map is continuous (and does not bend beyond the kink tolerance).
  auto find_jump = [&](Index a, Index b, Index c, const Vec3& n, double tolerance, double kink_tolerance,
                       bool* kink) -> double {
    constexpr double kInset = 0.05;
    *kink = false;
    const Vec3 &pa = P[a], &pb = P[b];
    double lo = on_jump[a] ? kInset : 0.0, hi = on_jump[b] ? 1.0 - kInset : 1.0;
    const double lo0 = lo, hi0 = hi;
    auto at = [&](double t) { return Vec3(pa + t * (pb - pa)); };
    Host h_lo = atlas.locate(at(lo), n, c), h_hi = atlas.locate(at(hi), n, c);
    if (!h_lo.found() || !h_hi.found() || atlas.chart(h_lo.triangle) != c || atlas.chart(h_hi.triangle) != c) return -1;
    if (h_lo.triangle == h_hi.triangle) return -1;
    const Vec2 uv_lo = atlas.uv_at(h_lo), uv_hi = atlas.uv_at(h_hi);
    // Both miss at a jump, and at a bend that is not near an end (one near an end leaves little
    // to interpolate wrongly).
    if ((atlas.uv_extended(h_lo.triangle, h_hi.point) - uv_hi).norm() <= tolerance ||
        (atlas.uv_extended(h_hi.triangle, h_lo.point) - uv_lo).norm() <= tolerance)
      return -1;
    // Each side's map is that of the last host found on it, unless both predicted the host there
    // equally (a point where the two sides meet: on a crease, both faces hold it).
    Index map_lo = h_lo.triangle, map_hi = h_hi.triangle;
    const double len = (pb - pa).norm();
    for (int it = 0, steps = bisection_steps(len, min_len); it < steps; ++it) {
      const double t = 0.5 * (lo + hi);
      const Host h = atlas.locate(at(t), n, c);
      if (!h.found()) return -1;
      const Vec2 uv = atlas.uv_at(h);
      const double miss_lo = (atlas.uv_extended(map_lo, h.point) - uv).norm();
      const double miss_hi = (atlas.uv_extended(map_hi, h.point) - uv).norm();
      if (miss_lo <= miss_hi) {
        lo = t;
        h_lo = h;
        if (miss_lo < miss_hi) map_lo = h.triangle;
      } else {
        hi = t;
        h_hi = h;
        map_hi = h.triangle;
      }
    }
    // A jump, not a steep but continuous stretch: the two sides still disagree at the end.
    const double t = 0.5 * (lo + hi);
    if ((atlas.uv_extended(map_lo, h_hi.point) - atlas.uv_at(h_hi)).norm() > 0.5 * jump) return t;
    if (!(kink_tolerance > 0)) return -1;
    // Either side's UV there (under a crease the two sides' closest points lie apart).
    const Vec2 linear = uv_lo + (t - lo0) / (hi0 - lo0) * (uv_hi - uv_lo);
    if (std::max((atlas.uv_at(h_lo) - linear).norm(), (atlas.uv_at(h_hi) - linear).norm()) <= kink_tolerance) return -1;
    *kink = true;
    return t;
  };
  // A round decides again only where the round before changed something. An edge it kept, or a
  // triangle it left as it was, whose points neither moved nor were added (nor a point of a
  // triangle around them, which turns their normals), gets the same decision: it is kept again
  // without its host searches, which dominate the cut of a dense atlas.
  std::vector<char> dirty(P.size(), 1);
  std::vector<std::pair<Index, Index>> kept_edges;   // sorted
  std::vector<std::array<Index, 3>> kept_triangles;  // each one's corners sorted, and sorted
  auto sorted_corners = [](const Triangle& t) {
    std::array<Index, 3> c{t[0], t[1], t[2]};
    std::sort(c.begin(), c.end());
    return c;
  };
  for (int round = 0; round < options.max_rounds; ++round) {
    std::vector<Edge> edges;
    edges.reserve(3 * T.size());
    // Every edge once, with the triangle in which it runs from a to b when there is one (an open
    // target's boundary edges run one way only).
    for (int forward = 1; forward >= 0; --forward)
      for (Index f = 0; f < T.size(); ++f)
        for (int k = 0; k < 3; ++k) {
          const Index a = T[f][k], b = T[f][(k + 1) % 3];
          if (forward ? a < b : a > b) edges.push_back({std::min(a, b), std::max(a, b), f});
        }
    std::stable_sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
    edges.erase(std::unique(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) { return x.a == y.a && x.b == y.b; }),
                edges.end());
    std::vector<Decision> decision(edges.size());
    parallel_for(edges.size(), [&](std::size_t i) {
      const Edge& e = edges[i];
      if (!dirty[e.a] && !dirty[e.b] && std::binary_search(kept_edges.begin(), kept_edges.end(), std::make_pair(e.a, e.b)))
        return;
      const Vec3 &pa = P[e.a], &pb = P[e.b];
      const double len = (pb - pa).norm();
      if (len < min_len) return;
      const Vec3 n = face_normal(P, T[e.face]);
      const Labels &la = label[e.a], &lb = label[e.b];
      Decision& d = decision[i];
      if (intersects(la, lb)) {
        // Ends that share a chart: the edge itself may still run through another chart (a chord
        // between seam vertices, or an edge that reaches past a junction into a third chart).
        const Vec3 mid = 0.5 * (pa + pb);
        const Index c = chart_at(mid, n);
        if (!std::binary_search(la.begin(), la.end(), c) || !std::binary_search(lb.begin(), lb.end(), c)) {
          d.kind = Decision::split;
          d.at = mid;
          d.labels = {c};
          return;
        }
        // A chord between two points of a seam that bends away from it: its middle lies inside
        // one of their charts, farther than TransferOptions::seam_chord from the other, whose
        // triangle along the chord would reach over that chart's surface. Split there, so that
        // the next rounds bring the cut back onto the seam.
        if (options.seam_chord > 0 && la.size() > 1 && lb.size() > 1) {
          const Host closest = atlas.locate(mid, n);
          const double d0 = (closest.point - mid).norm();
          for (const Index other : common(la, lb)) {
            if (other == c) continue;
            const Host h = atlas.locate(mid, n, other);
            if (h.found() && (h.point - mid).norm() <= d0 + options.seam_chord) continue;
            d.kind = Decision::split;
            d.at = mid;
            d.labels = {c};
            return;
          }
        }
        // Inside one chart the closest-point map may still jump: between the two sides of a thin
        // sheet, or of a gap that stage 1 closed (toes, lips). The jump is cut like a seam. So is
        // one where an end lies on a seam (TransferOptions::seam_end_jump): a chart that borders a
        // narrow strip of another on both sides gives the two ends of an edge over the strip the
        // same charts, but the shared chart's map jumps across the strip.
        const bool seam_end = la.size() > 1 || lb.size() > 1;
        const double tolerance = seam_end ? options.seam_end_jump : jump;
        if (jump <= 0 || tolerance <= 0 || (on_jump[e.a] && on_jump[e.b])) return;
        bool kink = false;
        const double t = find_jump(e.a, e.b, c, n, tolerance, seam_end ? 0.0 : options.kink, &kink);
        if (t < 0) return;
        if (kink) {
          // The bend becomes an edge of the target: split there, or move an end onto it (one
          // that may move, inside the chart and off any jump).
          d.at = pa + t * (pb - pa);
          d.labels = {c};
          d.kink = true;
          if (t < options.snap_ratio && !on_jump[e.a] && !on_kink[e.a] && may_move(e.a)) {
            d.kind = Decision::snap_a;
          } else if (t > 1 - options.snap_ratio && !on_jump[e.b] && !on_kink[e.b] && may_move(e.b)) {
            d.kind = Decision::snap_b;
          } else if (t >= options.snap_ratio && t <= 1 - options.snap_ratio) {
            d.kind = Decision::split;
          }
          return;
        }
        if (seam_end) {
          // The strip: from an end on a seam the edge runs first through another of that end's
          // charts. It is split where it leaves that chart (the end stays: it carries its seam),
          // so that the strip gets triangles of its own, unless that leaves a sliver.
          for (const bool from_a : {true, false}) {
            const Labels& l = from_a ? la : lb;
            if (l.size() < 2) continue;
            const Vec3 &p0 = from_a ? pa : pb, &p1 = from_a ? pb : pa;
            constexpr double kInset = 0.05;
            const Index c_in = chart_at(p0 + kInset * (p1 - p0), n);
            if (c_in == c || c_in == kNone || !std::binary_search(l.begin(), l.end(), c_in)) continue;
            Index c_lo = c_in, c_hi = c;
            const double u = leave_labels(p0, p1, n, kInset, {c_in}, c_lo, c_hi);
            if (u < options.snap_ratio) continue;  // a sliver
            d.at = p0 + u * (p1 - p0);
            d.labels = make_labels(c_in, c_hi);
            const Labels& other = from_a ? lb : la;
            const Index other_end = from_a ? e.b : e.a;
            if (u > 1 - options.snap_ratio && other.size() == 1 && may_move(other_end)) {
              d.kind = from_a ? Decision::snap_b : Decision::snap_a;
            } else {
              d.kind = Decision::split;
            }
            return;
          }
        }
        d.at = pa + t * (pb - pa);
        d.labels = {c};
        d.jump = true;
        // An end on a seam stays where it is (its other charts are there).
        if (t < options.snap_ratio) {
          if (!on_jump[e.a]) d.kind = Decision::snap_a;
          if (!may_move(e.a) || la.size() > 1) d.at = pa;
        } else if (t > 1 - options.snap_ratio) {
          if (!on_jump[e.b]) d.kind = Decision::snap_b;
          if (!may_move(e.b) || lb.size() > 1) d.at = pb;
        } else {
          d.kind = Decision::split;
        }
        return;
      }
      // Bisection for the point where the chart leaves a's labels.
      Index c_lo = la.front(), c_hi = chart_at(pb, n);
      if (std::binary_search(la.begin(), la.end(), c_hi)) return;  // b itself reads as a's chart: ambiguous, leave it
      const double t = leave_labels(pa, pb, n, 0.0, la, c_lo, c_hi);
      d.at = pa + t * (pb - pa);
      d.labels = make_labels(c_lo, c_hi);
      // Near an end: move it onto the seam, or, when it is on a seam already (a junction of
      // this seam with that one is near) or may not move, let it join the chart across in place.
      if (t < options.snap_ratio) {
        d.kind = Decision::snap_a;
        d.in_place = la.size() > 1 || !may_move(e.a);
        if (d.in_place) d.at = pa;
      } else if (t > 1 - options.snap_ratio) {
        d.kind = Decision::snap_b;
        d.in_place = lb.size() > 1 || !may_move(e.b);
        if (d.in_place) d.at = pb;
      } else {
        d.kind = Decision::split;
      }
    });
    kept_edges.clear();
    for (std::size_t i = 0; i < edges.size(); ++i)
      if (decision[i].kind == Decision::keep) kept_edges.emplace_back(edges[i].a, edges[i].b);
    // Snaps first, at most one per vertex; edges at a snapped vertex wait for the next round
    // (their split points were found on the edge before the move).
    const std::size_t points_before = P.size();
    std::vector<char> moved(P.size(), 0);
    std::size_t changes = 0;
    // The triangles at every point, for the fold test of the snaps (built at the round's first snap).
    std::vector<Index> around_start, around;
    auto build_around = [&] {
      around_start.assign(P.size() + 1, 0);
      for (const Triangle& t : T)
        for (Index v : t) ++around_start[v + 1];
      for (std::size_t v = 0; v < P.size(); ++v) around_start[v + 1] += around_start[v];
      around.resize(around_start.back());
      std::vector<Index> fill(around_start.begin(), around_start.end() - 1);
      for (Index f = 0; f < T.size(); ++f)
        for (Index v : T[f]) around[fill[v]++] = f;
    };
    // Whether moving v to x keeps every triangle at v facing within 60 degrees of where it faced
    // (see avoid_intersections; makehuman's body at resolution 512 got a tangle of 873
    // intersecting pairs at one junction of seams from its folding snaps).
    auto snap_keeps_triangles = [&](Index v, const Vec3& x) {
      if (around_start.empty()) build_around();
      for (Index k = around_start[v]; k < around_start[v + 1]; ++k) {
        const Triangle& t = T[around[k]];
        const Vec3 before = (P[t[1]] - P[t[0]]).cross(P[t[2]] - P[t[0]]);
        auto at = [&](int i) -> const Vec3& { return t[i] == v ? x : P[t[i]]; };
        const Vec3 after = (at(1) - at(0)).cross(at(2) - at(0));
        if (before.squaredNorm() == 0) continue;  // no facing to keep
        if (!(before.dot(after) > 0.5 * before.norm() * after.norm())) return false;
      }
      return true;
    };
    for (std::size_t i = 0; i < edges.size(); ++i) {
      Decision& d = decision[i];
      if (d.kind != Decision::snap_a && d.kind != Decision::snap_b) continue;
      const Index v = d.kind == Decision::snap_a ? edges[i].a : edges[i].b;
      const Index other = d.kind == Decision::snap_a ? edges[i].b : edges[i].a;
      if (moved[v] || moved[other]) {
        d.kind = Decision::keep;
        continue;
      }
      if (!d.in_place && d.at != P[v] && !snap_keeps_triangles(v, d.at)) {
        ++s.folding_snaps;
        if (options.avoid_intersections) {
          // Take the seam where the point is instead, as for a point that may not move.
          if (d.jump) {
            d.at = P[v];
          } else {
            d.in_place = true;
          }
        }
      }
      if (d.jump) {
        P[v] = d.at;
        register_point(v);
        on_jump[v] = 1;
      } else if (d.in_place) {  // joins the chart across, keeping its own
        Labels joined;
        std::set_union(label[v].begin(), label[v].end(), d.labels.begin(), d.labels.end(), std::back_inserter(joined));
        label[v] = std::move(joined);
      } else {
        P[v] = d.at;
        register_point(v);
        label[v] = d.labels;
        if (d.kink) on_kink[v] = 1;
      }
      moved[v] = 1;
      ++s.snapped_vertices;
      s.jump_cuts += d.jump ? 1 : 0;
      s.kink_cuts += d.kink ? 1 : 0;
      ++changes;
      d.kind = Decision::keep;
    }
    // Splits: new points, then every triangle re-triangulated by the pattern of its split edges.
    auto edge_index = [&](Index a, Index b) -> std::size_t {
      if (a > b) std::swap(a, b);
      const auto it = std::lower_bound(edges.begin(), edges.end(), Edge{a, b, 0},
                                       [](const Edge& x, const Edge& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
      return static_cast<std::size_t>(it - edges.begin());
    };
    std::vector<Index> split_point(edges.size(), kNone);
    for (std::size_t i = 0; i < edges.size(); ++i) {
      const Decision& d = decision[i];
      if (d.kind != Decision::split || moved[edges[i].a] || moved[edges[i].b] || taken(d.at)) continue;
      split_point[i] = static_cast<Index>(P.size());
      P.push_back(d.at);
      register_point(split_point[i]);
      label.push_back(d.labels);
      on_jump.push_back(d.jump ? 1 : 0);
      on_kink.push_back(d.kink ? 1 : 0);
      ++s.split_edges;
      s.jump_cuts += d.jump ? 1 : 0;
      s.kink_cuts += d.kink ? 1 : 0;
      ++changes;
    }
    std::vector<Triangle> next;
    next.reserve(T.size() + 2 * changes);
    // A new point inside triangle t, which becomes three triangles around it.
    auto insert_point = [&](const Triangle& t, const Vec3& x, Labels labels) {
      if (taken(x)) {
        next.push_back(t);
        return false;
      }
      const Index m = static_cast<Index>(P.size());
      P.push_back(x);
      register_point(m);
      label.push_back(std::move(labels));
      on_jump.push_back(0);
      on_kink.push_back(0);
      next.push_back({t[0], t[1], m});
      next.push_back({t[1], t[2], m});
      next.push_back({t[2], t[0], m});
      ++changes;
      return true;
    };
    std::vector<std::array<Index, 3>> left_as_they_were;
    for (const Triangle& t : T) {
      std::array<Index, 3> mid;
      int count = 0;
      for (int k = 0; k < 3; ++k) {
        mid[k] = split_point[edge_index(t[k], t[(k + 1) % 3])];
        count += mid[k] != kNone;
      }
      if (count == 0) {
        const bool clean = !dirty[t[0]] && !dirty[t[1]] && !dirty[t[2]] && !moved[t[0]] && !moved[t[1]] && !moved[t[2]];
        if (clean) {
          const std::array<Index, 3> corners = sorted_corners(t);
          if (std::binary_search(kept_triangles.begin(), kept_triangles.end(), corners)) {
            next.push_back(t);
            left_as_they_were.push_back(corners);
            continue;
          }
        }
        // All edges agree pairwise but the corners share no chart: three charts meet inside.
        Labels c = common(common(label[t[0]], label[t[1]]), label[t[2]]);
        const double area = 0.5 * (P[t[1]] - P[t[0]]).cross(P[t[2]] - P[t[0]]).norm();
        const bool splittable = !moved[t[0]] && !moved[t[1]] && !moved[t[2]] && area > min_len * min_len;
        if (!c.empty() && splittable) {
          // The corners share a chart, but another chart may reach inside (past a junction, or
          // a seam that enters and leaves through one corner): probe the centroid and the points
          // halfway to the corners, and start splits at the first probe in another chart.
          const Vec3 g = centroid(P, t), n = face_normal(P, t);
          Index probe_chart = kNone;
          Vec3 probe = g;
          for (int k = -1; k < 3 && probe_chart == kNone; ++k) {
            const Vec3 x = k < 0 ? g : Vec3(0.5 * (g + P[t[k]]));
            const Index chart = chart_at(x, n);
            if (!std::binary_search(c.begin(), c.end(), chart)) probe_chart = chart, probe = x;
          }
          if (probe_chart != kNone) {
            if (insert_point(t, probe, {probe_chart})) ++s.split_edges;
            continue;
          }
        }
        if (c.empty() && splittable) {
          // The source's junction, where it lies inside the triangle (well inside: a point near
          // an edge would leave a sliver), carries all its charts; else the centroid, whose chart
          // starts another round of splits towards the junction.
          Vec3 x = centroid(P, t);
          Labels l = {chart_at(x, face_normal(P, t))};
          const double reach = std::max({(P[t[1]] - P[t[0]]).norm(), (P[t[2]] - P[t[1]]).norm(), (P[t[0]] - P[t[2]]).norm()});
          if (const SourceAtlas::Junction* j = atlas.nearest_junction(x, reach)) {
            Vec3 w;
            const Vec3 on = closest_point_on_triangle(j->point, P[t[0]], P[t[1]], P[t[2]], &w);
            if (w.minCoeff() > 0.1) {
              x = on;
              l = j->charts;
            }
          }
          if (insert_point(t, x, std::move(l))) ++s.inserted_junctions;
        } else {
          next.push_back(t);
          if (splittable && !c.empty()) left_as_they_were.push_back(sorted_corners(t));
        }
        continue;
      }
      // Rotate so that the patterns below start at corner 0.
      int r = 0;
      if (count == 1) {
        while (mid[r] == kNone) ++r;  // split edge r -> r+1
      } else if (count == 2) {
        while (mid[(r + 2) % 3] != kNone) ++r;  // unsplit edge is (r+2) -> r
      }
      const Index v0 = t[r], v1 = t[(r + 1) % 3], v2 = t[(r + 2) % 3];
      const Index m01 = mid[r], m12 = mid[(r + 1) % 3], m20 = mid[(r + 2) % 3];
      if (count == 1) {
        next.push_back({v0, m01, v2});
        next.push_back({m01, v1, v2});
      } else if (count == 2) {
        next.push_back({m01, v1, m12});
        // The quad v0 m01 m12 v2 along its shorter diagonal.
        if ((P[v0] - P[m12]).squaredNorm() <= (P[m01] - P[v2]).squaredNorm()) {
          next.push_back({v0, m01, m12});
          next.push_back({v0, m12, v2});
        } else {
          next.push_back({v0, m01, v2});
          next.push_back({m01, m12, v2});
        }
      } else {
        next.push_back({v0, m01, m20});
        next.push_back({m01, v1, m12});
        next.push_back({m20, m12, v2});
        next.push_back({m01, m12, m20});
      }
    }
    T = std::move(next);
    if (changes == 0) break;
    // The points this round added or moved, and the corners of every triangle at one of them.
    std::vector<char> changed(P.size(), 0);
    for (std::size_t v = 0; v < P.size(); ++v) changed[v] = v >= points_before || moved[v];
    dirty = changed;
    for (const Triangle& t : T)
      if (changed[t[0]] || changed[t[1]] || changed[t[2]]) dirty[t[0]] = dirty[t[1]] = dirty[t[2]] = 1;
    std::sort(left_as_they_were.begin(), left_as_they_were.end());
    kept_triangles = std::move(left_as_they_were);
  }

  {
    std::vector<char> frozen(P.size(), 0);
    if (options.keep_positions_at)
      parallel_for(P.size(), [&](std::size_t v) { frozen[v] = options.keep_positions_at(P[v]) ? 1 : 0; });
    std::vector<Vec3> P_before;
    std::vector<Triangle> T_before;
    std::vector<Labels> label_before;
    if (options.avoid_intersections) P_before = P, T_before = T, label_before = label;
    remove_needles(P, T, label, frozen, 5.0, min_len);
    auto pairs = intersecting_triangle_pairs(P, T);
    for (int again = 0; options.avoid_intersections && !pairs.empty() && again < 3; ++again) {
      // Again from the cut before the clean-up, with every point around the triangles that met kept.
      for (const auto& pair : pairs)
        for (Index t : {pair.first, pair.second}) {
          BoundingBox box;
          for (Index q : T[t]) box.extend(P[q]);
          const double margin = (box.max - box.min).norm();
          box.min -= Vec3::Constant(margin);
          box.max += Vec3::Constant(margin);
          for (Index v = 0; v < P_before.size(); ++v)
            if ((P_before[v].array() >= box.min.array()).all() && (P_before[v].array() <= box.max.array()).all()) frozen[v] = 1;
        }
      P = P_before, T = T_before, label = label_before;
      remove_needles(P, T, label, frozen, 5.0, min_len);
      pairs = intersecting_triangle_pairs(P, T);
    }
    s.intersecting_pairs = pairs.size();
  }
  // Every triangle takes a chart its corners share (the centroid's when it is one of them).
  s.points = std::move(P);
  s.triangles = std::move(T);
  const std::size_t nt = s.triangles.size();
  s.uvs.assign(nt, {kNoUV, kNoUV, kNoUV});
  s.chart.assign(nt, kNone);
  s.created.assign(nt, 0);
  parallel_for(nt, [&](std::size_t t) {
    const Triangle& tri = s.triangles[t];
    const Labels c = common(common(label[tri[0]], label[tri[1]]), label[tri[2]]);
    const Index at_centroid = chart_at(centroid(s.points, tri), face_normal(s.points, tri));
    s.chart[t] = c.empty() || std::binary_search(c.begin(), c.end(), at_centroid) ? at_centroid : c.front();
  });
  // Seam edges: between triangles of different charts.
  const std::vector<HalfEdge> half = sorted_half_edges(s.triangles);
  for (std::size_t i = 0; i + 1 < half.size(); ++i)
    if (half[i].first == half[i + 1].first && s.chart[half[i].second] != s.chart[half[i + 1].second] &&
        (i + 2 >= half.size() || half[i + 2].first != half[i].first))
      s.seam_edges.push_back(half[i].first);
  corner_uvs_from_charts(atlas, s, options);
  if (jump > 0) {
    // The jumps are seams too: edges inside one chart whose two triangles give a shared corner
    // different UVs (each side's own, by the corner rule), so the remesh keeps them.
    for (std::size_t i = 0; i + 1 < half.size(); ++i) {
      if (half[i].first != half[i + 1].first || (i + 2 < half.size() && half[i + 2].first == half[i].first)) continue;
      const Index f = half[i].second, g = half[i + 1].second;
      if (s.chart[f] == kNone || s.chart[f] != s.chart[g]) continue;
      const auto [a, b] = half[i].first;
      if ((corner_uv(s, f, a) - corner_uv(s, g, a)).norm() > 0.5 * jump ||
          (corner_uv(s, f, b) - corner_uv(s, g, b)).norm() > 0.5 * jump)
        s.seam_edges.push_back(half[i].first);
    }
  }
  flag_created(atlas, s, options.created_distance, false);
  return s;
}

}  // namespace simready::uv
