#include "simready/uv/source_atlas.hpp"

#include "simready/mesh/orientation.hpp"
#include "simready/mesh/triangle_bvh.hpp"
#include "simready/mesh/uv_charts.hpp"
#include "simready/mesh/weld.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <map>
#include <numeric>
#include <queue>
#include <stdexcept>
#include <unordered_map>

namespace simready::uv {
namespace {

/// Normals closer than 120 degrees "face the same way": the two sides of a thin sheet are near
/// 180 degrees apart, while a small or sliver triangle at a crease can be 90 degrees off its host.
constexpr double kFacing = -0.5;

/// Position of the corner of \p original that names point p (for carrying UVs through a flip).
int corner_of(const Triangle& original, Index p, int fallback) {
  for (int k = 0; k < 3; ++k)
    if (original[k] == p) return k;
  return fallback;
}


/// Splits the sheets in which slits still have both sides (slits closed into loops around a
/// handle, such as the wrap seams of a ring's tube, have no end to extend, so their sheet stays
/// connected around the handle). The slit edges are followed in chains (between points where
/// they branch or end); the triangles left and right of each chain seed two sides, and every
/// triangle of the sheet joins the side it is nearest to along the sheet (multi-source Dijkstra
/// over triangle centroids). The new borders run where UVs are continuous, like the extensions.
/// \param edge_faces lo, hi, f, g of every two-face edge
/// \param cuts sorted slits and extensions (edges the sheets do not connect through)
/// \return the number of sheets after the split
std::size_t split_sheets_at_unseparated_slits(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
                                              const std::vector<std::array<Index, 4>>& edge_faces,
                                              const std::vector<std::pair<Index, Index>>& slits,
                                              const std::vector<std::pair<Index, Index>>& cuts,
                                              std::vector<Index>& chart, std::size_t charts) {
  auto is_slit = [&](Index lo, Index hi) { return std::binary_search(slits.begin(), slits.end(), std::make_pair(lo, hi)); };
  auto is_cut = [&](Index lo, Index hi) { return std::binary_search(cuts.begin(), cuts.end(), std::make_pair(lo, hi)); };
  std::vector<std::array<Index, 4>> unseparated;
  std::vector<char> affected(charts, 0);
  for (const auto& e : edge_faces)
    if (chart[e[2]] != kNone && chart[e[2]] == chart[e[3]] && is_slit(e[0], e[1])) {
      unseparated.push_back(e);
      affected[chart[e[2]]] = 1;
    }
  if (unseparated.empty()) return charts;
  // Chains of unseparated slit edges, each walked in one direction.
  std::vector<std::vector<Index>> at(points.size());
  for (Index i = 0; i < unseparated.size(); ++i) {
    at[unseparated[i][0]].push_back(i);
    at[unseparated[i][1]].push_back(i);
  }
  std::vector<Index> chain_of(unseparated.size(), kNone);
  std::vector<Index> from_point(unseparated.size(), kNone);  // the walk enters the edge here
  Index chains = 0;
  auto walk = [&](Index start, Index edge) {
    const Index chain = chains++;
    Index v = start;
    while (edge != kNone && chain_of[edge] == kNone) {
      chain_of[edge] = chain;
      from_point[edge] = v;
      v = unseparated[edge][0] == v ? unseparated[edge][1] : unseparated[edge][0];
      Index next = kNone;
      if (at[v].size() == 2) next = at[v][0] == edge ? at[v][1] : at[v][0];
      edge = next;
    }
  };
  for (Index v = 0; v < points.size(); ++v)
    if (!at[v].empty() && at[v].size() != 2)
      for (Index e : at[v])
        if (chain_of[e] == kNone) walk(v, e);
  for (Index e = 0; e < unseparated.size(); ++e)
    if (chain_of[e] == kNone) walk(unseparated[e][0], e);  // closed loops
  // Seeds: the triangle with the walked edge in its winding is on the chain's left. A triangle
  // beside two chains (at a point where they cross) is a side of its own, so that it differs
  // from each of its neighbours across either chain.
  const std::size_t n = triangles.size();
  auto has_directed = [&](Index f, Index a, Index b) {
    for (int k = 0; k < 3; ++k)
      if (triangles[f][k] == a && triangles[f][(k + 1) % 3] == b) return true;
    return false;
  };
  std::map<Index, std::vector<Index>> beside;  // seed triangle -> sorted (2 chain + right) it lies beside
  for (Index e = 0; e < unseparated.size(); ++e) {
    const auto& [lo, hi, f, g] = unseparated[e];
    const Index a = from_point[e], b = a == lo ? hi : lo;
    const Index left = has_directed(f, a, b) ? f : g, right = left == f ? g : f;
    beside[left].push_back(2 * chain_of[e]);
    beside[right].push_back(2 * chain_of[e] + 1);
  }
  std::vector<Index> side(n, kNone);
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  using Item = std::pair<double, Index>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  std::map<std::vector<Index>, Index> side_ids;
  for (auto& [face, sides] : beside) {
    std::sort(sides.begin(), sides.end());
    sides.erase(std::unique(sides.begin(), sides.end()), sides.end());
    side[face] = side_ids.emplace(sides, static_cast<Index>(side_ids.size())).first->second;
    dist[face] = 0;
    queue.push({0.0, face});
  }
  // Every triangle of an affected sheet joins the nearest side.
  std::vector<std::vector<Index>> neighbours(n);
  for (const auto& [lo, hi, f, g] : edge_faces)
    if (chart[f] != kNone && chart[f] == chart[g] && affected[chart[f]] && !is_cut(lo, hi) && !is_slit(lo, hi)) {
      neighbours[f].push_back(g);
      neighbours[g].push_back(f);
    }
  auto centroid = [&](Index f) { return (points[triangles[f][0]] + points[triangles[f][1]] + points[triangles[f][2]]) / 3.0; };
  while (!queue.empty()) {
    const auto [d, f] = queue.top();
    queue.pop();
    if (d > dist[f]) continue;
    const Vec3 cf = centroid(f);
    for (Index g : neighbours[f]) {
      const double dg = d + (centroid(g) - cf).norm();
      if (dg < dist[g]) {
        dist[g] = dg;
        side[g] = side[f];
        queue.push({dg, g});
      }
    }
  }
  // The border between sides runs along source edges; a triangle that pokes into the other side
  // (two of its neighbours there) joins it, so the border the target is cut along has no teeth.
  for (int round = 0; round < 8; ++round) {
    std::size_t changed = 0;
    for (Index f = 0; f < n; ++f) {
      if (dist[f] == 0 || neighbours[f].size() < 2) continue;  // seeds stay
      std::map<Index, int> votes;
      for (Index g : neighbours[f])
        if (side[g] != side[f]) ++votes[side[g]];
      for (const auto& [s, count] : votes)
        if (count >= 2) {
          side[f] = s;
          ++changed;
          break;
        }
    }
    if (changed == 0) break;
  }
  // Renumber: (sheet, side) for the affected sheets, the sheet alone for the others.
  std::map<std::pair<Index, Index>, Index> renumbered;
  for (Index f = 0; f < n; ++f) {
    if (chart[f] == kNone) continue;
    const std::pair<Index, Index> key(chart[f], affected[chart[f]] ? side[f] : kNone);
    chart[f] = renumbered.emplace(key, static_cast<Index>(renumbered.size())).first->second;
  }
  return renumbered.size();
}

}  // namespace

SourceAtlas::SourceAtlas(const Mesh& tri, const std::vector<Index>& parts, const BendCuts& bends) {
  std::vector<char> wanted(tri.part_names.size(), parts.empty() ? 1 : 0);
  for (Index p : parts)
    if (p < wanted.size()) wanted[p] = 1;
  // A throw-away mesh of the wanted faces, welded exactly: the chart labelling needs the
  // adjacency that split vertices hide.
  Mesh m;
  m.points = tri.points;
  m.uvs = tri.uvs;
  m.part_names = {"p"};
  for (std::size_t f = 0; f < tri.num_faces(); ++f) {
    if (tri.face_size(f) != 3) throw std::invalid_argument("source atlas: mesh is not triangulated");
    if (!wanted[tri.face_part[f]]) continue;
    const Index b = tri.face_begin(f);
    m.add_face(&tri.corner_point[b], tri.face_has_uv(f) ? &tri.corner_uv[b] : nullptr, 3, 0, kNone);
    material_.push_back(tri.face_material[f]);
  }
  weld_points(m);
  std::size_t charts = 0;
  chart_ = uv_island_labels(m, &charts, &seam_edges_);
  islands_ = charts;
  points_ = m.points;
  const std::size_t n = m.num_faces();
  triangles_.resize(n);
  uvs_.resize(n);
  for (std::size_t f = 0; f < n; ++f)
    for (int k = 0; k < 3; ++k) {
      triangles_[f][k] = m.corner_point[3 * f + k];
      const Index u = m.corner_uv[3 * f + k];
      uvs_[f][k] = u == kNone ? Vec2(std::nan(""), std::nan("")) : m.uvs[u];
    }
  // Outward orientation: the target is outward, and normal agreement and UV flips are judged
  // against it. A flipped triangle keeps each corner's UV with its point.
  const std::vector<Triangle> original = triangles_;
  orient_consistently(points_, triangles_);
  for (std::size_t f = 0; f < n; ++f) {
    if (triangles_[f] == original[f]) continue;
    const std::array<Vec2, 3> before = uvs_[f];
    for (int k = 0; k < 3; ++k) uvs_[f][k] = before[corner_of(original[f], triangles_[f][k], k)];
  }
  // Slits: seams with the same chart on both sides (they end inside the chart).
  struct EdgeFace {
    Index lo, hi, face;
    int k;
  };
  std::vector<EdgeFace> edges;
  edges.reserve(3 * n);
  for (Index f = 0; f < n; ++f)
    for (int k = 0; k < 3; ++k) {
      const Index a = triangles_[f][k], b = triangles_[f][(k + 1) % 3];
      if (a != b) edges.push_back({std::min(a, b), std::max(a, b), f, k});
    }
  std::sort(edges.begin(), edges.end(),
            [](const EdgeFace& x, const EdgeFace& y) { return x.lo != y.lo ? x.lo < y.lo : x.hi < y.hi; });
  auto uv_of = [&](Index f, Index p) {
    for (int k = 0; k < 3; ++k)
      if (triangles_[f][k] == p) return uvs_[f][k];
    return uvs_[f][0];
  };
  auto normal_of = [&](Index t) -> Vec3 {
    const Vec3 n = (points_[triangles_[t][1]] - points_[triangles_[t][0]]).cross(points_[triangles_[t][2]] - points_[triangles_[t][0]]);
    return n.squaredNorm() > 0 ? Vec3(n.normalized()) : Vec3::Zero();
  };
  // The map's rate (texels per unit) moving from the edge lo-hi straight into triangle t; false
  // when t is degenerate there.
  auto rate_away = [&](Index t, Index lo, Index hi, Vec2* rate) {
    const Vec3 edge = points_[hi] - points_[lo];
    const double length = edge.norm();
    Index other = kNone;
    for (Index p : triangles_[t])
      if (p != lo && p != hi) other = p;
    if (!(length > 0) || other == kNone) return false;
    const Vec3 r = points_[other] - points_[lo];
    const double s = r.dot(edge) / (length * length), height = (r - s * edge).norm();
    if (!(height > 0)) return false;
    const Vec2 d = uv_of(t, other) - (uv_of(t, lo) + s * (uv_of(t, hi) - uv_of(t, lo)));
    *rate = Vec2(d.x() * bends.texture_width, d.y() * bends.texture_height) / height;
    return true;
  };
  // The UV error a rounding of the crease between f and g (one voxel in radius) makes: the
  // texels the map changes across the edge per unit length, times the arc's half length.
  const double min_turn = std::cos(bends.min_degrees * M_PI / 180);
  auto bend_texels = [&](Index f, Index g, Index lo, Index hi) {
    const Vec3 nf = normal_of(f), ng = normal_of(g);
    if (nf == Vec3::Zero() || ng == Vec3::Zero() || (points_[hi] - points_[lo]).norm() < bends.min_length) return 0.0;
    const double cosine = nf.dot(ng);
    if (cosine > min_turn) return 0.0;
    double rate = 0;
    Vec2 r;
    for (Index t : {f, g})
      if (rate_away(t, lo, hi, &r)) rate = std::max(rate, r.norm());
    return rate * bends.voxel * std::acos(std::clamp(cosine, -1.0, 1.0)) / 2;
  };
  // The kink of the map across the edge between f and g: the sum of its rates away from the edge
  // into each face, zero where it goes on straight (also around a crease of a texture wrapped
  // round it), largest where it folds back. An output triangle of the given edge length
  // straddling the edge misses the map by up to kink * length / 4 in its middle.
  auto kink_texels = [&](Index f, Index g, Index lo, Index hi) {
    Vec2 rf, rg;
    return rate_away(f, lo, hi, &rf) && rate_away(g, lo, hi, &rg) ? (rf + rg).norm() * bends.edge_length / 4 : 0.0;
  };
  // Kink cuts: the edges inside one chart over the kink tolerance where the surface turns by
  // under 20 degrees, kept where the chain of such edges they belong to spans min_length (its
  // bounding box's diagonal). Around a sharper crease the output rounds the surface, so that a
  // band of it projects onto the crease and a cut there has no line to follow; bends are cut
  // there instead (blub: its 26 edges over 16 texels lie on creases, and cut, its first cut meets
  // itself). A shorter chain (a few triangles of the source, as on spot) is crossed by the
  // output's triangles whichever way it is cut, and cutting it only makes slivers.
  const double max_kink_turn = std::cos(20 * M_PI / 180);
  std::vector<std::pair<Index, Index>> kink_cuts;
  if (bends.kink_texels > 0) {
    std::vector<std::pair<Index, Index>> candidates;
    for (std::size_t i = 0; i < edges.size();) {
      std::size_t j = i + 1;
      while (j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi) ++j;
      const Index lo = edges[i].lo, hi = edges[i].hi, f = edges[i].face, g = j - i == 2 ? edges[i + 1].face : kNone;
      if (g != kNone && chart_[f] != kNone && chart_[f] == chart_[g] && uv_of(f, lo) == uv_of(g, lo) &&
          uv_of(f, hi) == uv_of(g, hi) && normal_of(f).dot(normal_of(g)) >= max_kink_turn &&
          kink_texels(f, g, lo, hi) >= bends.kink_texels)
        candidates.emplace_back(lo, hi);
      i = j;
    }
    std::unordered_map<Index, Index> parent;
    auto find = [&](Index v) {
      auto it = parent.emplace(v, v).first;
      while (it->second != v) {
        v = it->second;
        it = parent.find(v);
      }
      return v;
    };
    for (const auto& [lo, hi] : candidates) parent[find(lo)] = find(hi);
    std::unordered_map<Index, Eigen::AlignedBox3d> extent;
    for (const auto& [lo, hi] : candidates) {
      Eigen::AlignedBox3d& box = extent[find(lo)];
      box.extend(points_[lo]);
      box.extend(points_[hi]);
    }
    for (const auto& [lo, hi] : candidates)
      if (extent[find(lo)].diagonal().norm() >= bends.min_length) kink_cuts.emplace_back(lo, hi);
  }
  // Every edge: a barrier (boundary, non-manifold, between charts or UV regions, a seam between
  // charts), a slit (or a bend or kink cut as one), or an interior edge of a chart that paths may follow.
  const std::size_t np = points_.size();
  std::vector<char> on_barrier(np, 0);
  std::vector<std::vector<std::pair<Index, double>>> interior(np);
  std::vector<std::pair<Index, Index>> slits;
  std::vector<std::array<Index, 4>> edge_faces;  // lo, hi, f, g of two-face edges
  std::vector<std::pair<Index, Index>> rim_edges;  // open boundaries, then folds (see distance_to_rim)
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i + 1;
    while (j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi) ++j;
    const Index lo = edges[i].lo, hi = edges[i].hi;
    bool barrier = true;
    if (j - i == 2) {
      const Index f = edges[i].face, g = edges[i + 1].face;
      edge_faces.push_back({lo, hi, f, g});
      const bool seam = chart_[f] != kNone && chart_[g] != kNone &&
                        (uv_of(f, lo) != uv_of(g, lo) || uv_of(f, hi) != uv_of(g, hi));
      if (chart_[f] != kNone && chart_[f] == chart_[g]) {
        barrier = false;
        const bool kink = !seam && std::binary_search(kink_cuts.begin(), kink_cuts.end(), std::make_pair(lo, hi));
        const bool bend = !seam && !kink && bends.min_texels > 0 && bend_texels(f, g, lo, hi) >= bends.min_texels;
        kink_edges_ += kink;
        bend_edges_ += bend;
        if (seam || kink || bend) {
          slit_edges_ += seam;
          slits.emplace_back(lo, hi);
        } else {
          const double len = (points_[lo] - points_[hi]).norm();
          interior[lo].emplace_back(hi, len);
          interior[hi].emplace_back(lo, len);
        }
      }
    }
    if (barrier) on_barrier[lo] = on_barrier[hi] = 1;
    if (j - i == 1) rim_edges.emplace_back(lo, hi);
    i = j;
  }
  // Sheets: a slit (a seam that ends inside its chart) does not separate its chart, so the cut
  // would not see it. Each slit end inside the chart is extended along the shortest path of chart
  // edges to the chart's border (or to another slit or extension); the charts cut along slits and
  // extensions are the sheets, and every seam lies between two sheets. An extension runs where
  // the UVs are continuous, so cutting the target there changes no UV.
  std::vector<std::pair<Index, Index>> extensions;
  if (!slits.empty()) {
    std::vector<Index> parent(np);
    std::iota(parent.begin(), parent.end(), Index{0});
    auto find = [&](Index v) {
      while (parent[v] != v) v = parent[v] = parent[parent[v]];
      return v;
    };
    std::vector<int> slit_degree(np, 0);
    for (const auto& [a, b] : slits) {
      ++slit_degree[a];
      ++slit_degree[b];
      parent[find(a)] = find(b);
    }
    std::vector<char> reached(np, 0), done(np, 0);  // on a slit or an extension; slit end joined
    for (const auto& [a, b] : slits) reached[a] = reached[b] = 1;
    std::vector<double> dist(np, std::numeric_limits<double>::infinity());
    std::vector<Index> from(np, kNone), touched;
    for (Index tip = 0; tip < np; ++tip) {
      if (slit_degree[tip] != 1 || on_barrier[tip] || done[tip]) continue;
      const Index own = find(tip);
      using Item = std::pair<double, Index>;
      std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
      dist[tip] = 0;
      touched.push_back(tip);
      queue.push({0.0, tip});
      Index goal = kNone;
      while (!queue.empty()) {
        const auto [d, v] = queue.top();
        queue.pop();
        if (d > dist[v]) continue;
        // Goals: the chart's border, another slit or extension, or another end of its own
        // slit (a slit inside a chart with no border, closed into a loop by the path).
        const bool own_end = slit_degree[v] == 1 && find(v) == own;
        if (v != tip && (on_barrier[v] || (reached[v] && find(v) != own) || (reached[v] && slit_degree[v] == 0) || own_end)) {
          goal = v;
          break;
        }
        for (const auto& [w, len] : interior[v]) {
          if (w != tip && slit_degree[w] > 1 && find(w) == own) continue;  // not along its own slit
          if (d + len < dist[w]) {
            if (!std::isfinite(dist[w])) touched.push_back(w);
            dist[w] = d + len;
            from[w] = v;
            queue.push({dist[w], w});
          }
        }
      }
      if (goal != kNone && slit_degree[goal] == 1) done[goal] = 1;  // that end is joined already
      for (Index v = goal; v != kNone && v != tip; v = from[v]) {
        extensions.emplace_back(std::min(v, from[v]), std::max(v, from[v]));
        reached[v] = reached[from[v]] = 1;
        parent[find(v)] = find(tip);
      }
      for (Index v : touched) {
        dist[v] = std::numeric_limits<double>::infinity();
        from[v] = kNone;
      }
      touched.clear();
    }
    // Relabel: charts split along slits and extensions.
    std::sort(slits.begin(), slits.end());
    std::sort(extensions.begin(), extensions.end());
    std::vector<Index> face_parent(n);
    std::iota(face_parent.begin(), face_parent.end(), Index{0});
    auto find_face = [&](Index f) {
      while (face_parent[f] != f) f = face_parent[f] = face_parent[face_parent[f]];
      return f;
    };
    for (const auto& [lo, hi, f, g] : edge_faces) {
      if (chart_[f] == kNone || chart_[f] != chart_[g]) continue;
      const std::pair<Index, Index> e(lo, hi);
      if (std::binary_search(slits.begin(), slits.end(), e) || std::binary_search(extensions.begin(), extensions.end(), e)) continue;
      face_parent[find_face(f)] = find_face(g);
    }
    std::vector<Index> sheet_of_root(n, kNone);
    Index next = 0;
    for (Index f = 0; f < n; ++f) {
      if (chart_[f] == kNone) continue;
      const Index r = find_face(f);
      if (sheet_of_root[r] == kNone) sheet_of_root[r] = next++;
      chart_[f] = sheet_of_root[r];
    }
    charts = next;
    std::vector<std::pair<Index, Index>> cuts;
    std::merge(slits.begin(), slits.end(), extensions.begin(), extensions.end(), std::back_inserter(cuts));
    charts = split_sheets_at_unseparated_slits(points_, triangles_, edge_faces, slits, cuts, chart_, charts);
    // Slits whose sides still share a sheet (neither an extension nor the split separated them).
    for (const auto& [lo, hi, f, g] : edge_faces)
      if (chart_[f] != kNone && chart_[f] == chart_[g] && std::binary_search(slits.begin(), slits.end(), std::make_pair(lo, hi)))
        ++unseparated_slit_edges_;
  }
  extension_edges_ = extensions.size();
  normal_.resize(n);
  chart_triangles_.assign(charts, {});
  double edge_sum = 0;
  for (Index f = 0; f < n; ++f) {
    const Triangle& t = triangles_[f];
    const Vec3 c = (points_[t[1]] - points_[t[0]]).cross(points_[t[2]] - points_[t[0]]);
    const double len = c.norm();
    normal_[f] = len > 0 ? Vec3(c / len) : Vec3::Zero();
    if (chart_[f] != kNone) chart_triangles_[chart_[f]].push_back(f);
    edge_sum += (points_[t[1]] - points_[t[0]]).norm() + (points_[t[2]] - points_[t[1]]).norm() +
                (points_[t[0]] - points_[t[2]]).norm();
  }
  typical_edge_ = n ? edge_sum / (3.0 * n) : 0.0;
  chart_uv_area2_.assign(charts, 0.0);
  for (Index f = 0; f < n; ++f)
    if (chart_[f] != kNone) chart_uv_area2_[chart_[f]] += uv_area2(f);
  host_.assign(n, 1);
  num_hosts_ = n;
  build_tree();
  // Rims: the open boundaries and the folds where the surface turns back on itself, as
  // degenerate triangles (a, b, b), whose closest points are those of the segments.
  const double fold = std::cos(kRimFoldDegrees * M_PI / 180.0);
  for (const auto& [lo, hi, f, g] : edge_faces)
    if (normal_[f].dot(normal_[g]) < fold) rim_edges.emplace_back(lo, hi);
  if (!rim_edges.empty()) {
    std::vector<Triangle> rt;
    for (const auto& [a, b] : rim_edges) rt.push_back({a, b, b});
    rim_tree_ = std::make_unique<TriangleBVH>(points_, std::move(rt));
  }
  // Junctions: points whose triangles belong to three or more charts.
  std::vector<std::vector<Index>> around(points_.size());
  for (Index f = 0; f < n; ++f)
    for (Index p : triangles_[f]) {
      auto& c = around[p];
      if (std::find(c.begin(), c.end(), chart_[f]) == c.end()) c.push_back(chart_[f]);
    }
  std::vector<Vec3> jp;
  std::vector<Triangle> jt;
  for (Index p = 0; p < points_.size(); ++p)
    if (around[p].size() >= 3) {
      std::sort(around[p].begin(), around[p].end());
      junctions_.push_back({points_[p], std::move(around[p])});
      const Index k = static_cast<Index>(jp.size());
      jp.push_back(points_[p]);
      jt.push_back({k, k, k});
    }
  if (!jt.empty()) junction_tree_ = std::make_unique<TriangleBVH>(std::move(jp), std::move(jt));
}

const SourceAtlas::Junction* SourceAtlas::nearest_junction(const Vec3& query, double max_distance) const {
  if (!junction_tree_) return nullptr;
  const TriangleBVH::Hit h = junction_tree_->closest_point(query, max_distance);
  return h.triangle == kNone ? nullptr : &junctions_[h.triangle];
}

double SourceAtlas::distance_to_rim(const Vec3& query, double max_distance) const {
  if (!rim_tree_) return std::numeric_limits<double>::infinity();
  const TriangleBVH::Hit h = rim_tree_->closest_point(query, max_distance);
  return h.triangle == kNone ? std::numeric_limits<double>::infinity() : std::sqrt(h.squared_distance);
}

SourceAtlas::~SourceAtlas() = default;
SourceAtlas::SourceAtlas(SourceAtlas&&) noexcept = default;
SourceAtlas& SourceAtlas::operator=(SourceAtlas&&) noexcept = default;

void SourceAtlas::build_tree() {
  tree_.reset();
  tree_triangle_.clear();
  std::vector<Triangle> tris;
  for (Index f = 0; f < triangles_.size(); ++f)
    if (host_[f]) {
      tris.push_back(triangles_[f]);
      tree_triangle_.push_back(f);
    }
  if (tris.empty()) throw std::invalid_argument("source atlas: no triangles");
  tree_ = std::make_unique<TriangleBVH>(points_, std::move(tris));
}

void SourceAtlas::restrict_hosts(const std::vector<Vec3>& surface_points, const std::vector<Triangle>& surface_triangles,
                                 double tolerance) {
  if (surface_triangles.empty()) return;
  const TriangleBVH surface(surface_points, surface_triangles);
  std::vector<char> host(triangles_.size(), 0);
  std::size_t count = 0;
  static const double w[4][3] = {{1 / 3.0, 1 / 3.0, 1 / 3.0}, {0.8, 0.1, 0.1}, {0.1, 0.8, 0.1}, {0.1, 0.1, 0.8}};
  for (Index f = 0; f < triangles_.size(); ++f) {
    if (normal_[f].isZero()) continue;  // degenerate: hosts nothing a neighbour cannot
    const Triangle& t = triangles_[f];
    for (const auto& b : w) {
      const Vec3 x = b[0] * points_[t[0]] + b[1] * points_[t[1]] + b[2] * points_[t[2]];
      const TriangleBVH::Hit h = surface.closest_point(x, tolerance);
      if (h.triangle == kNone) continue;
      const Triangle& s = surface_triangles[h.triangle];
      const Vec3 ns = (surface_points[s[1]] - surface_points[s[0]]).cross(surface_points[s[2]] - surface_points[s[0]]);
      if (ns.dot(normal_[f]) > 0) {
        host[f] = 1;
        ++count;
        break;
      }
    }
  }
  if (count == 0) return;
  host_ = std::move(host);
  num_hosts_ = count;
  build_tree();
}

Host SourceAtlas::closest_of(const Vec3& query, const std::vector<Index>& candidates, Index chart) const {
  Host best;
  best.distance = std::numeric_limits<double>::infinity();
  for (Index f : candidates) {
    if (chart != kNone && chart_[f] != chart) continue;
    const Triangle& t = triangles_[f];
    Vec3 bary;
    const Vec3 p = closest_point_on_triangle(query, points_[t[0]], points_[t[1]], points_[t[2]], &bary);
    const double d = (p - query).norm();
    if (d < best.distance) best = {f, bary, p, d};
  }
  return best;
}

Host SourceAtlas::locate(const Vec3& query, const Vec3& normal, Index chart) const {
  const TriangleBVH::Hit hit = tree_->closest_point(query);
  Host base{tree_triangle_[hit.triangle], hit.barycentric, hit.point, std::sqrt(hit.squared_distance)};
  const bool oriented = !normal.isZero();
  const bool facing = !oriented || normal_[base.triangle].dot(normal) >= kFacing;
  if ((chart == kNone || chart_[base.triangle] == chart) && facing) return base;

  // Among candidates of the chart, the closest one facing the same way within a little more
  // (half a typical edge) than the closest of them, else the closest of them: the facing decides
  // between the two sides of a thin sheet, never for a part of the chart farther off (sofa_head's
  // ear, whose surface stage 1 turned back: its corners took the UVs of the chart's first
  // triangle facing that way, 2.3 units off, 90 texels from where they are).
  // \p closest: the closest of the candidates (closest_of).
  auto facing_else_closest = [&](const std::vector<Index>& candidates, const Host& closest) {
    if (!oriented || !closest.found() || normal_[closest.triangle].dot(normal) >= kFacing) return closest;
    std::vector<Index> facing_candidates;
    for (Index f : candidates)
      if (normal_[f].dot(normal) >= kFacing) facing_candidates.push_back(f);
    const Host best = closest_of(query, facing_candidates, chart);
    return best.found() && best.distance <= closest.distance + 0.5 * typical_edge_ ? best : closest;
  };

  // A chart of a few triangles (sofa_teeth: every triangle its own chart) is searched whole: the
  // widening search below would gather the hundreds of other charts' triangles around it at each
  // round.
  constexpr std::size_t kSmallChart = 32;
  if (chart != kNone && chart < chart_triangles_.size() && chart_triangles_[chart].size() <= kSmallChart) {
    std::vector<Index> hosts;
    for (Index f : chart_triangles_[chart])
      if (host_[f]) hosts.push_back(f);
    const std::vector<Index>& candidates = hosts.empty() ? chart_triangles_[chart] : hosts;
    const Host h = facing_else_closest(candidates, closest_of(query, candidates, chart));
    return h.found() ? h : base;
  }

  // Search the neighbourhood, wider and wider, for the hosts of the chart; the facing then
  // decides among those near the closest of them.
  std::vector<Index> near, mapped;
  auto gather = [&](double radius) {  // the hosts of the chart within radius, into mapped
    near.clear();
    tree_->triangles_within(query, radius, near);
    mapped.clear();
    for (Index k : near) {
      const Index f = tree_triangle_[k];
      if (chart == kNone || chart_[f] == chart) mapped.push_back(f);
    }
  };
  for (int round = 0; round < 6; ++round) {
    const double radius = base.distance + typical_edge_ * std::ldexp(0.5, round);
    gather(radius);
    if (mapped.empty()) continue;
    const Host closest = closest_of(query, mapped, chart);
    // The facing candidates within reach of the closest (the closest stays the same).
    if (closest.distance + 0.5 * typical_edge_ > radius) gather(closest.distance + 0.5 * typical_edge_);
    return facing_else_closest(mapped, closest);
  }
  // A chart with no host nearby (its eligible triangles are far, or it has none): all of it.
  if (chart < chart_triangles_.size()) {
    const Host h = facing_else_closest(chart_triangles_[chart], closest_of(query, chart_triangles_[chart], chart));
    if (h.found()) return h;
  }
  return base;
}

void SourceAtlas::hosts_within(const Vec3& query, double radius, std::vector<Index>& out) const {
  const std::size_t first = out.size();
  tree_->triangles_within(query, radius, out);
  for (std::size_t i = first; i < out.size(); ++i) out[i] = tree_triangle_[out[i]];
}

Vec2 SourceAtlas::uv_at(const Host& h) const {
  const auto& u = uvs_[h.triangle];
  return h.barycentric[0] * u[0] + h.barycentric[1] * u[1] + h.barycentric[2] * u[2];
}

Host SourceAtlas::closest_on(Index t, const Vec3& x) const { return closest_of(x, {t}, kNone); }

Vec2 SourceAtlas::uv_extended(Index f, const Vec3& x) const {
  const Triangle& t = triangles_[f];
  const Vec3 a = points_[t[0]], e1 = points_[t[1]] - a, e2 = points_[t[2]] - a;
  // Least-squares barycentrics of x in the plane of t (x's projection onto the plane).
  const double d11 = e1.dot(e1), d12 = e1.dot(e2), d22 = e2.dot(e2);
  const double det = d11 * d22 - d12 * d12;
  if (!(std::abs(det) > 1e-300)) return uvs_[f][0];
  const Vec3 r = x - a;
  const double r1 = r.dot(e1), r2 = r.dot(e2);
  const double s = (d22 * r1 - d12 * r2) / det, t2 = (d11 * r2 - d12 * r1) / det;
  const auto& u = uvs_[f];
  return u[0] + s * (u[1] - u[0]) + t2 * (u[2] - u[0]);
}

bool SourceAtlas::folded(Index f) const {
  if (chart_[f] == kNone) return false;
  const double own = uv_area2(f), chart = chart_uv_area2_[chart_[f]];
  return (own > 0 && chart < 0) || (own < 0 && chart > 0);
}

double SourceAtlas::uv_area2(Index f) const {
  const auto& u = uvs_[f];
  return signed_area2(u[0], u[1], u[2]);
}

}  // namespace simready::uv
