#include "simready/remesh/halfedge_mesh.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace simready {
namespace {

std::string edge_name(Index a, Index b) { return "(" + std::to_string(a) + ", " + std::to_string(b) + ")"; }

}  // namespace

HalfedgeMesh::HalfedgeMesh(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles) {
  const std::size_t n = points.size();
  if (n >= kNone || triangles.size() >= kNone / 3) throw std::invalid_argument("HalfedgeMesh: mesh too large");
  points_ = points;
  vertex_halfedge_.assign(n, kNone);
  vertex_removed_.assign(n, 0);
  mark_.assign(n, 0);
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    const Triangle& t = triangles[f];
    for (Index v : t)
      if (v >= n) throw std::invalid_argument("HalfedgeMesh: triangle " + std::to_string(f) + " names point " + std::to_string(v) + " of " + std::to_string(n));
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
      throw std::invalid_argument("HalfedgeMesh: triangle " + std::to_string(f) + " names a point twice");
  }

  // Directed edges grouped by their undirected key: sorting is deterministic and needs no hash map.
  struct Directed {
    std::uint64_t key;
    Index corner;  // 3f + i: from t[i] to t[(i + 1) % 3]
  };
  const std::size_t corners = 3 * triangles.size();
  std::vector<Directed> directed(corners);
  for (std::size_t c = 0; c < corners; ++c) {
    const Triangle& t = triangles[c / 3];
    const Index a = t[c % 3], b = t[(c + 1) % 3];
    directed[c] = {(std::uint64_t(std::min(a, b)) << 32) | std::max(a, b), static_cast<Index>(c)};
  }
  std::sort(directed.begin(), directed.end(),
            [](const Directed& x, const Directed& y) { return x.key != y.key ? x.key < y.key : x.corner < y.corner; });

  auto corner_from = [&](Index c) { return triangles[c / 3][c % 3]; };
  auto corner_to = [&](Index c) { return triangles[c / 3][(c % 3 + 1) % 3]; };
  std::vector<Index> corner_halfedge(corners);
  he_.reserve(corners + corners / 8 + 16);
  for (std::size_t i = 0; i < corners;) {
    std::size_t j = i + 1;
    while (j < corners && directed[j].key == directed[i].key) ++j;
    const Index c0 = directed[i].corner, a = corner_from(c0), b = corner_to(c0);
    if (j - i > 2) throw std::invalid_argument("HalfedgeMesh: edge " + edge_name(a, b) + " has more than two triangles (non-manifold)");
    const Index e = new_edge(a, b);
    corner_halfedge[c0] = 2 * e;
    if (j - i == 2) {
      const Index c1 = directed[i + 1].corner;
      if (corner_from(c1) != b)
        throw std::invalid_argument("HalfedgeMesh: edge " + edge_name(a, b) + " is traversed in the same direction by two triangles (inconsistent orientation)");
      corner_halfedge[c1] = 2 * e + 1;
    }
    i = j;
  }

  face_halfedge_.resize(triangles.size());
  face_removed_.assign(triangles.size(), 0);
  std::vector<Index> outgoing_count(n, 0);
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    const Index h0 = corner_halfedge[3 * f], h1 = corner_halfedge[3 * f + 1], h2 = corner_halfedge[3 * f + 2];
    link(h0, h1);
    link(h1, h2);
    link(h2, h0);
    he_[h0].face = he_[h1].face = he_[h2].face = static_cast<Index>(f);
    face_halfedge_[f] = h0;
    for (int i = 0; i < 3; ++i) {
      const Index v = triangles[f][i];
      if (vertex_halfedge_[v] == kNone) vertex_halfedge_[v] = corner_halfedge[3 * f + i];
    }
  }

  // Boundary halfedges: the unused halves. A vertex with two outgoing ones is a bow-tie.
  std::vector<Index> boundary_out(n, kNone);
  for (Index h = 0; h < num_halfedges(); ++h) {
    const Index from = from_vertex(h);
    ++outgoing_count[from];
    if (he_[h].face != kNone) continue;
    if (boundary_out[from] != kNone)
      throw std::invalid_argument("HalfedgeMesh: vertex " + std::to_string(from) + " has several boundary fans (non-manifold vertex)");
    boundary_out[from] = h;
  }
  for (Index h = 0; h < num_halfedges(); ++h)
    if (he_[h].face == kNone) link(h, boundary_out[he_[h].to]);  // exists: boundary in-degree == out-degree
  for (std::size_t v = 0; v < n; ++v)
    if (boundary_out[v] != kNone) vertex_halfedge_[v] = boundary_out[v];

  // One fan per vertex: the rotation from vertex_halfedge must reach every outgoing halfedge.
  for (Index v = 0; v < n; ++v) {
    if (vertex_halfedge_[v] == kNone) continue;
    if (valence(v) != outgoing_count[v])
      throw std::invalid_argument("HalfedgeMesh: the triangles at vertex " + std::to_string(v) + " form several fans (non-manifold vertex)");
  }
}

Index HalfedgeMesh::new_vertex(const Vec3& p) {
  points_.push_back(p);
  vertex_halfedge_.push_back(kNone);
  vertex_removed_.push_back(0);
  mark_.push_back(0);
  return static_cast<Index>(points_.size() - 1);
}

Index HalfedgeMesh::new_edge(Index a, Index b) {
  Halfedge h;
  h.to = b;
  he_.push_back(h);
  h.to = a;
  he_.push_back(h);
  edge_hard_.push_back(0);
  edge_removed_.push_back(0);
  return static_cast<Index>(edge_hard_.size() - 1);
}

Index HalfedgeMesh::new_face(Index h) {
  face_halfedge_.push_back(h);
  face_removed_.push_back(0);
  return static_cast<Index>(face_halfedge_.size() - 1);
}

Index HalfedgeMesh::valence(Index v) const {
  Index count = 0;
  for_each_outgoing(v, [&](Index) { ++count; });
  return count;
}

Index HalfedgeMesh::find_halfedge(Index a, Index b) const {
  const Index start = vertex_halfedge_[a];
  if (start == kNone) return kNone;
  Index h = start;
  do {
    if (he_[h].to == b) return h;
    h = he_[h ^ 1u].next;
  } while (h != start);
  return kNone;
}

void HalfedgeMesh::adjust_outgoing(Index v) {
  const Index start = vertex_halfedge_[v];
  if (start == kNone) return;
  Index h = start;
  do {
    if (he_[h].face == kNone) {
      vertex_halfedge_[v] = h;
      return;
    }
    h = he_[h ^ 1u].next;
  } while (h != start);
}

Index HalfedgeMesh::split_edge(Index e, const Vec3& p) {
  const Index h0 = 2 * e, o0 = 2 * e + 1;
  const Index b = he_[h0].to;
  const Index fh = he_[h0].face, fo = he_[o0].face;
  const Index v = new_vertex(p);
  const Index e1 = new_edge(v, b);  // h1: v -> b, o1: b -> v
  const Index h1 = 2 * e1, o1 = 2 * e1 + 1;
  edge_hard_[e1] = edge_hard_[e];
  he_[h0].to = v;  // h0: a -> v; o0 keeps its target a and now starts at v

  if (fh != kNone) {
    // Triangle a-b-c becomes a-v-c (face fh) and v-b-c (new face).
    const Index n0 = he_[h0].next, p0 = he_[n0].next;  // b -> c, c -> a
    const Index c = he_[n0].to;
    const Index ed = new_edge(v, c);
    const Index d = 2 * ed, dr = 2 * ed + 1;  // v -> c, c -> v
    link(h0, d);
    link(d, p0);
    link(p0, h0);
    he_[d].face = fh;
    face_halfedge_[fh] = h0;
    const Index g = new_face(h1);
    link(h1, n0);
    link(n0, dr);
    link(dr, h1);
    he_[h1].face = he_[n0].face = he_[dr].face = g;
  } else {
    const Index after = he_[h0].next;
    link(h1, after);
    link(h0, h1);
    he_[h1].face = kNone;
  }

  if (fo != kNone) {
    // Triangle b-a-c becomes v-a-c (face fo) and b-v-c (new face).
    const Index n1 = he_[o0].next, p1 = he_[n1].next;  // a -> c, c -> b
    const Index c = he_[n1].to;
    const Index ed = new_edge(v, c);
    const Index d = 2 * ed, dr = 2 * ed + 1;  // v -> c, c -> v
    link(o0, n1);
    link(n1, dr);
    link(dr, o0);
    he_[dr].face = fo;
    face_halfedge_[fo] = o0;
    const Index g = new_face(o1);
    link(o1, d);
    link(d, p1);
    link(p1, o1);
    he_[o1].face = he_[d].face = he_[p1].face = g;
  } else {
    const Index before = he_[o0].prev;
    link(before, o1);
    link(o1, o0);
    he_[o1].face = kNone;
  }

  if (vertex_halfedge_[b] == o0) vertex_halfedge_[b] = o1;  // same boundary status
  vertex_halfedge_[v] = fh == kNone ? h1 : (fo == kNone ? o0 : h1);
  return v;
}

bool HalfedgeMesh::is_collapse_ok(Index h) const {
  const Index o = h ^ 1u;
  if (edge_removed_[h >> 1]) return false;
  const Index v0 = he_[o].to, v1 = he_[h].to;
  const bool hb = he_[h].face == kNone, ob = he_[o].face == kNone;
  if (hb && ob) return false;
  // An interior edge joining two boundary vertices: collapsing it would pinch the surface.
  if (!hb && !ob && is_boundary_vertex(v0) && is_boundary_vertex(v1)) return false;
  const Index vh = hb ? kNone : he_[he_[h].next].to;
  const Index vo = ob ? kNone : he_[he_[o].next].to;
  if (vh != kNone && vh == vo) return false;
  // Ears: a triangle whose two other edges are boundary would vanish into a dangling edge.
  if (!hb && he_[he_[h].next ^ 1u].face == kNone && he_[he_[h].prev ^ 1u].face == kNone) return false;
  if (!ob && he_[he_[o].next ^ 1u].face == kNone && he_[he_[o].prev ^ 1u].face == kNone) return false;
  // The opposite corners lose an edge; an interior one must keep three (this also refuses the
  // tetrahedron, whose collapse would leave two triangles on the same three points).
  if (vh != kNone && !is_boundary_vertex(vh) && valence(vh) <= 3) return false;
  if (vo != kNone && !is_boundary_vertex(vo) && valence(vo) <= 3) return false;

  // Link condition.
  if (++mark_stamp_ == 0) {
    std::fill(mark_.begin(), mark_.end(), 0u);
    mark_stamp_ = 1;
  }
  for_each_outgoing(v0, [&](Index x) { mark_[he_[x].to] = mark_stamp_; });
  bool ok = true;
  for_each_outgoing(v1, [&](Index x) {
    const Index w = he_[x].to;
    if (mark_[w] == mark_stamp_ && w != vh && w != vo) ok = false;
  });
  return ok;
}

void HalfedgeMesh::remove_two_gon(Index a) {
  // a: x -> y and b: y -> x bound a face with two sides; b takes the place of opposite(a).
  const Index b = he_[a].next, oa = a ^ 1u, ob = b ^ 1u;
  const Index f = he_[a].face;
  const Index x = he_[b].to, y = he_[a].to;
  const Index g = he_[oa].face, before = he_[oa].prev, after = he_[oa].next;
  he_[b].face = g;
  link(before, b);
  link(b, after);
  if (g != kNone && face_halfedge_[g] == oa) face_halfedge_[g] = b;
  if (vertex_halfedge_[y] == oa) vertex_halfedge_[y] = b;
  if (vertex_halfedge_[x] == a) vertex_halfedge_[x] = ob;
  edge_hard_[b >> 1] |= edge_hard_[a >> 1];
  edge_removed_[a >> 1] = 1;
  face_removed_[f] = 1;
  ++removed_faces_;
}

void HalfedgeMesh::collapse_edge(Index h) {
  const Index o = h ^ 1u;
  const Index v0 = he_[o].to, v1 = he_[h].to;
  const Index hn = he_[h].next, hp = he_[h].prev, on = he_[o].next, op = he_[o].prev;
  const Index fh = he_[h].face, fo = he_[o].face;
  const Index vh = he_[hn].to, vo = he_[on].to;

  for_each_outgoing(v0, [&](Index x) { he_[x ^ 1u].to = v1; });
  link(hp, hn);
  link(op, on);
  if (fh != kNone) face_halfedge_[fh] = hn;
  if (fo != kNone) face_halfedge_[fo] = on;
  if (vertex_halfedge_[v1] == o) vertex_halfedge_[v1] = hn;
  if (fh != kNone) remove_two_gon(hn);
  if (fo != kNone) remove_two_gon(on);

  vertex_removed_[v0] = 1;
  vertex_halfedge_[v0] = kNone;
  edge_removed_[h >> 1] = 1;
  adjust_outgoing(v1);
  if (fh != kNone) adjust_outgoing(vh);
  if (fo != kNone) adjust_outgoing(vo);
}

bool HalfedgeMesh::is_flip_ok(Index e) const {
  if (edge_removed_[e] || is_boundary_edge(e)) return false;
  const Index h = 2 * e, o = 2 * e + 1;
  const Index a = he_[o].to, b = he_[h].to;
  const Index c = he_[he_[h].next].to, d = he_[he_[o].next].to;
  if (c == d) return false;
  if (!is_boundary_vertex(a) && valence(a) <= 3) return false;
  if (!is_boundary_vertex(b) && valence(b) <= 3) return false;
  return find_halfedge(c, d) == kNone;
}

void HalfedgeMesh::flip_edge(Index e) {
  const Index h = 2 * e, o = 2 * e + 1;
  const Index hn = he_[h].next, hp = he_[hn].next;  // b -> c, c -> a
  const Index on = he_[o].next, op = he_[on].next;  // a -> d, d -> b
  const Index a = he_[o].to, b = he_[h].to;
  const Index c = he_[hn].to, d = he_[on].to;
  const Index fh = he_[h].face, fo = he_[o].face;
  he_[h].to = c;  // d -> c
  he_[o].to = d;  // c -> d
  // fh: a -> d -> c; fo: d -> b -> c.
  link(on, h);
  link(h, hp);
  link(hp, on);
  link(op, hn);
  link(hn, o);
  link(o, op);
  he_[on].face = fh;
  he_[hn].face = fo;
  face_halfedge_[fh] = h;
  face_halfedge_[fo] = o;
  if (vertex_halfedge_[a] == h) vertex_halfedge_[a] = on;
  if (vertex_halfedge_[b] == o) vertex_halfedge_[b] = hn;
}

std::vector<Index> HalfedgeMesh::garbage_collection() {
  const Index nv = num_vertices(), ne = num_edges(), nf = num_faces();
  std::vector<Index> vmap(nv, kNone), emap(ne, kNone), fmap(nf, kNone);
  Index kv = 0, ke = 0, kf = 0;
  for (Index v = 0; v < nv; ++v)
    if (!vertex_removed_[v] && vertex_halfedge_[v] != kNone) vmap[v] = kv++;
  for (Index e = 0; e < ne; ++e)
    if (!edge_removed_[e]) emap[e] = ke++;
  for (Index f = 0; f < nf; ++f)
    if (!face_removed_[f]) fmap[f] = kf++;
  auto hmap = [&](Index h) { return 2 * emap[h >> 1] + (h & 1u); };

  std::vector<Vec3> points(kv);
  std::vector<Index> vertex_halfedge(kv);
  for (Index v = 0; v < nv; ++v)
    if (vmap[v] != kNone) {
      points[vmap[v]] = points_[v];
      vertex_halfedge[vmap[v]] = hmap(vertex_halfedge_[v]);
    }
  std::vector<Halfedge> he(2 * std::size_t(ke));
  std::vector<std::uint8_t> hard(ke);
  for (Index e = 0; e < ne; ++e) {
    if (emap[e] == kNone) continue;
    hard[emap[e]] = edge_hard_[e];
    for (Index h = 2 * e; h < 2 * e + 2; ++h) {
      const Halfedge& s = he_[h];
      Halfedge& t = he[hmap(h)];
      t.to = vmap[s.to];
      t.next = hmap(s.next);
      t.prev = hmap(s.prev);
      t.face = s.face == kNone ? kNone : fmap[s.face];
    }
  }
  std::vector<Index> face_halfedge(kf);
  for (Index f = 0; f < nf; ++f)
    if (fmap[f] != kNone) face_halfedge[fmap[f]] = hmap(face_halfedge_[f]);

  points_ = std::move(points);
  vertex_halfedge_ = std::move(vertex_halfedge);
  vertex_removed_.assign(kv, 0);
  he_ = std::move(he);
  edge_hard_ = std::move(hard);
  edge_removed_.assign(ke, 0);
  face_halfedge_ = std::move(face_halfedge);
  face_removed_.assign(kf, 0);
  removed_faces_ = 0;
  mark_.assign(kv, 0);
  mark_stamp_ = 0;
  return vmap;
}

void HalfedgeMesh::export_triangles(std::vector<Vec3>& points, std::vector<Triangle>& triangles,
                                    std::vector<Index>* vertex_map) const {
  std::vector<Index> vmap(num_vertices(), kNone);
  points.clear();
  for (Index v = 0; v < num_vertices(); ++v)
    if (!vertex_removed_[v] && vertex_halfedge_[v] != kNone) {
      vmap[v] = static_cast<Index>(points.size());
      points.push_back(points_[v]);
    }
  triangles.clear();
  triangles.reserve(num_live_faces());
  for (Index f = 0; f < num_faces(); ++f) {
    if (face_removed_[f]) continue;
    const Triangle t = face_vertices(f);
    triangles.push_back({vmap[t[0]], vmap[t[1]], vmap[t[2]]});
  }
  if (vertex_map) *vertex_map = std::move(vmap);
}

std::vector<std::pair<Index, Index>> HalfedgeMesh::hard_edges() const {
  std::vector<std::pair<Index, Index>> out;
  for (Index e = 0; e < num_edges(); ++e)
    if (!edge_removed_[e] && edge_hard_[e]) out.emplace_back(from_vertex(2 * e), to_vertex(2 * e));
  return out;
}

}  // namespace simready
