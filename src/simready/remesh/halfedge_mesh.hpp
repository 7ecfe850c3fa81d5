// A compact, index-based halfedge mesh for local remeshing operators (split, collapse, flip).
// Everything lives in contiguous arrays: the two halfedges of edge e are 2e and 2e+1, so the
// opposite of h is h ^ 1 and needs no storage. Removed elements are flagged and compacted later by
// garbage_collection(), which keeps indices stable while a remeshing pass runs.
//
// Conventions (the usual ones of halfedge libraries such as OpenMesh and pmp-library, which this
// design follows in spirit):
//  * a halfedge points *to* a vertex; its origin is the target of its opposite;
//  * a face's halfedges form a counter-clockwise loop through next(); boundary halfedges have no
//    face (kNone) and form the boundary loops, also linked by next();
//  * the outgoing halfedge of a boundary vertex is a boundary halfedge, which lets one-ring
//    iteration start there and boundary detection be O(1).
#pragma once

#include "simready/mesh/topology.hpp"

#include <cstdint>
#include <utility>
#include <vector>

namespace simready {

class HalfedgeMesh {
 public:
  HalfedgeMesh() = default;

  /// Builds the connectivity of an oriented triangle soup. Points not referenced by any triangle
  /// become isolated vertices (no halfedge), which export and garbage collection drop.
  /// \throw std::invalid_argument for an index out of range, a triangle naming a point twice, an
  ///        edge with more than two triangles, two triangles traversing an edge in the same
  ///        direction (inconsistent orientation), or a vertex whose triangles form several fans.
  HalfedgeMesh(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles);

  // --- Sizes. These count removed elements too until garbage_collection().
  Index num_vertices() const { return static_cast<Index>(points_.size()); }
  Index num_edges() const { return static_cast<Index>(edge_hard_.size()); }
  Index num_halfedges() const { return 2 * num_edges(); }
  Index num_faces() const { return static_cast<Index>(face_halfedge_.size()); }
  Index num_live_faces() const { return num_faces() - removed_faces_; }

  // --- Connectivity.
  static Index opposite(Index h) { return h ^ 1u; }
  static Index edge(Index h) { return h >> 1; }
  static Index halfedge(Index e, int i) { return 2 * e + static_cast<Index>(i); }
  Index to_vertex(Index h) const { return he_[h].to; }
  Index from_vertex(Index h) const { return he_[h ^ 1u].to; }
  Index next(Index h) const { return he_[h].next; }
  Index prev(Index h) const { return he_[h].prev; }
  /// kNone for a boundary halfedge.
  Index face(Index h) const { return he_[h].face; }
  /// Outgoing halfedge, a boundary one for a boundary vertex; kNone for an isolated vertex.
  Index vertex_halfedge(Index v) const { return vertex_halfedge_[v]; }
  Index face_halfedge(Index f) const { return face_halfedge_[f]; }

  bool is_boundary_halfedge(Index h) const { return he_[h].face == kNone; }
  bool is_boundary_edge(Index e) const { return he_[2 * e].face == kNone || he_[2 * e + 1].face == kNone; }
  bool is_boundary_vertex(Index v) const {
    const Index h = vertex_halfedge_[v];
    return h != kNone && he_[h].face == kNone;
  }
  bool is_isolated(Index v) const { return vertex_halfedge_[v] == kNone; }

  bool is_removed_vertex(Index v) const { return vertex_removed_[v] != 0; }
  bool is_removed_edge(Index e) const { return edge_removed_[e] != 0; }
  bool is_removed_face(Index f) const { return face_removed_[f] != 0; }

  // --- Geometry and the per-edge constraint flag.
  const Vec3& point(Index v) const { return points_[v]; }
  Vec3& point(Index v) { return points_[v]; }
  const std::vector<Vec3>& points() const { return points_; }
  bool is_hard(Index e) const { return edge_hard_[e] != 0; }
  void set_hard(Index e, bool hard) { edge_hard_[e] = hard ? 1 : 0; }

  /// Calls f(h) for every outgoing halfedge h of v, counter-clockwise, starting at
  /// vertex_halfedge(v) (so the boundary halfedge comes first on a boundary vertex).
  template <class F>
  void for_each_outgoing(Index v, F&& f) const {
    const Index start = vertex_halfedge_[v];
    if (start == kNone) return;
    Index h = start;
    do {
      f(h);
      h = he_[h ^ 1u].next;
    } while (h != start);
  }

  /// Number of edges at v.
  Index valence(Index v) const;
  /// The halfedge from a to b, kNone when a and b are not connected.
  Index find_halfedge(Index a, Index b) const;
  /// Corners of face f in order.
  Triangle face_vertices(Index f) const {
    const Index h = face_halfedge_[f];
    return {he_[he_[h].prev].to, he_[h].to, he_[he_[h].next].to};
  }

  // --- Local operators. They keep the mesh an oriented 2-manifold with unchanged topology when
  // their *_ok predicate holds.

  /// Inserts a vertex v at \p p on edge e = a-b (a = from_vertex(halfedge(e, 0))), splitting e
  /// and its one or two triangles. Afterwards e is a-v and a new edge is v-b; both keep e's hard
  /// flag, and the one or two new edges from v to the opposite corners are soft. New edges and
  /// faces are appended, so indices below num_edges()/num_faces() before the call stay valid.
  /// \return v
  Index split_edge(Index e, const Vec3& p);

  /// The link condition (Dey et al. 1999, "Topology preserving edge contraction"): collapsing h
  /// keeps the mesh a manifold of the same topology iff the common neighbours of its endpoints are
  /// exactly the opposite corners of its triangles. Also refuses collapses that would leave an
  /// interior vertex of valence < 3, close an ear (a triangle with two boundary edges) or pinch
  /// two boundaries (an interior edge between two boundary vertices).
  /// Not thread-safe: uses per-vertex marks owned by the mesh.
  bool is_collapse_ok(Index h) const;
  /// Removes from_vertex(h) by merging it into to_vertex(h) (whose position is left as is), with
  /// the one or two triangles of h. Hard flags of merged edges are or-ed.
  /// \pre is_collapse_ok(h)
  void collapse_edge(Index h);

  /// True when edge e is interior, its flip would not create an existing edge, and its endpoints
  /// keep valence >= 3.
  bool is_flip_ok(Index e) const;
  /// Replaces edge e (a-b, triangles a-b-c and b-a-d) by c-d. Afterwards halfedge(e, 0) runs
  /// d -> c and halfedge(e, 1) runs c -> d.
  /// \pre is_flip_ok(e)
  void flip_edge(Index e);

  /// Compacts the arrays, dropping removed and isolated vertices, removed edges and faces.
  /// \return for every old vertex its new index, kNone when it was dropped.
  std::vector<Index> garbage_collection();

  /// Points (live, non-isolated vertices, renumbered in order) and triangles.
  /// \param vertex_map when given, receives the new index of every vertex (kNone when dropped)
  void export_triangles(std::vector<Vec3>& points, std::vector<Triangle>& triangles,
                        std::vector<Index>* vertex_map = nullptr) const;
  /// Endpoints of every live hard edge, as vertex indices of this mesh.
  std::vector<std::pair<Index, Index>> hard_edges() const;

 private:
  struct Halfedge {
    Index to = kNone, next = kNone, prev = kNone, face = kNone;
  };

  void link(Index h, Index n) {
    he_[h].next = n;
    he_[n].prev = h;
  }
  Index new_vertex(const Vec3& p);
  Index new_edge(Index a, Index b);  // halfedge 2e: a -> b
  Index new_face(Index h);
  /// Makes vertex_halfedge(v) a boundary halfedge when v has one.
  void adjust_outgoing(Index v);
  /// Removes the two-sided face of halfedge a (next(next(a)) == a) left by a collapse, gluing the
  /// outer neighbours of its two edges into one edge.
  void remove_two_gon(Index a);

  std::vector<Vec3> points_;
  std::vector<Index> vertex_halfedge_;
  std::vector<std::uint8_t> vertex_removed_;
  std::vector<Halfedge> he_;
  std::vector<std::uint8_t> edge_hard_;
  std::vector<std::uint8_t> edge_removed_;
  std::vector<Index> face_halfedge_;
  std::vector<std::uint8_t> face_removed_;
  Index removed_faces_ = 0;

  // Scratch for is_collapse_ok: a vertex is marked when mark_[v] == mark_stamp_.
  mutable std::vector<std::uint32_t> mark_;
  mutable std::uint32_t mark_stamp_ = 0;
};

}  // namespace simready
