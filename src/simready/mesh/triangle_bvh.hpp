// A bounding volume hierarchy over a triangle soup for exact closest-point and radius queries.
// It carries the projection of millions of points (remesh projection, UV transfer, distance
// metrics), so it is built for query speed: one flat node array with sibling pairs side by side,
// leaves of at most four triangles whose corners are stored in leaf order (no index chasing), and
// an iterative nearest-child-first traversal pruned by squared box distance. The same hierarchy
// carries the expansions of the fast winding number (sdf/winding_number.hpp).
//
// Split selection is the binned surface area heuristic on triangle centroids, as described by
// Wald, "On fast Construction of SAH-based Bounding Volume Hierarchies" (IEEE RT 2007).
#pragma once

#include "simready/mesh/topology.hpp"

#include <array>
#include <cstddef>
#include <new>
#include <vector>

namespace simready {

/// Closest point to \p p on the triangle (a, b, c), by the Voronoi-region tests of Ericson,
/// "Real-Time Collision Detection" (2005), section 5.1.5. Degenerate triangles (coincident or
/// collinear corners) and slivers, where those tests lose their meaning, are handled as the
/// union of their three edges, so the result is always a point of the triangle.
/// \param barycentric when given, receives the weights of a, b, c (non-negative, summing to 1).
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                               Vec3* barycentric = nullptr);

/// std::allocator with a stated alignment (for the node array: a sibling pair per cache line).
template <class T, std::size_t Alignment>
struct AlignedAllocator {
  using value_type = T;
  template <class U>
  struct rebind {
    using other = AlignedAllocator<U, Alignment>;
  };
  AlignedAllocator() = default;
  template <class U>
  AlignedAllocator(const AlignedAllocator<U, Alignment>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(Alignment))); }
  void deallocate(T* p, std::size_t) { ::operator delete(p, std::align_val_t(Alignment)); }
  template <class U>
  bool operator==(const AlignedAllocator<U, Alignment>&) const { return true; }
  template <class U>
  bool operator!=(const AlignedAllocator<U, Alignment>&) const { return false; }
};

class TriangleBVH {
 public:
  /// Leaves hold at most this many triangles: few enough that a leaf costs little more than a
  /// box test, enough that the tree stays shallow.
  static constexpr Index kMaxLeafSize = 4;
  /// No node is deeper than this (the builder falls back to median splits well before), so an
  /// explicit traversal stack of this many entries cannot overflow when every inner node visited
  /// pushes its two children.
  static constexpr int kMaxDepth = 96;

  /// One node of the flat node array. 32 bytes, so that the two children of a node, which are
  /// always read together, share one 64-byte cache line: queries are bound by memory latency.
  struct alignas(32) Node {
    /// Bounds of every corner of the node's triangles, rounded outward to float (so still bounds).
    std::array<float, 3> box_min{}, box_max{};
    Index first = kNone;  ///< leaf: its first ordered triangle; inner node: its first child
    Index count = 0;      ///< leaf: its number of triangles (>= 1); inner node and padding: 0
    bool is_leaf() const { return count != 0; }
    /// Inner nodes have two children, first and first + 1, at higher indices than their parent
    /// (so a reverse sweep over the array visits children before parents).
    bool is_inner() const { return count == 0 && first != kNone; }
  };
  using NodeArray = std::vector<Node, AlignedAllocator<Node, 64>>;
  /// The root. When it has children, node 1 is padding (neither leaf nor inner node) that puts
  /// every sibling pair at an even index, i.e. on one cache line.
  static constexpr Index kRoot = 0;

  struct Hit {
    Vec3 point = Vec3::Zero();        ///< closest point on the mesh
    Index triangle = kNone;           ///< its triangle, kNone when nothing was found
    Vec3 barycentric = Vec3::Zero();  ///< weights of the triangle's corners giving point
    double squared_distance = 0;      ///< from the query to point; infinity when nothing was found
  };

  /// \pre triangles is non-empty, every index is < points.size(), coordinates are finite.
  ///      Degenerate triangles (repeated or collinear corners) are allowed.
  /// \throw std::invalid_argument when the preconditions on sizes and indices do not hold.
  TriangleBVH(std::vector<Vec3> points, std::vector<Triangle> triangles);

  /// The point of the mesh closest to \p query (exact, ties broken arbitrarily).
  Hit closest_point(const Vec3& query) const;
  /// Same, restricted to distance <= \p max_distance: triangle == kNone when nothing is that
  /// close. A tight bound prunes most of the tree, so pass one when the caller has it.
  Hit closest_point(const Vec3& query, double max_distance) const;

  /// All triangles whose exact distance to \p query is <= \p radius, appended to \p out unsorted.
  void triangles_within(const Vec3& query, double radius, std::vector<Index>& out) const;
  /// Leaf-order indices (for ordered_corners) of the triangles whose bounding box overlaps the
  /// box [lo, hi], appended to \p out unsorted: a superset of the triangles meeting the box.
  void triangles_overlapping(const Vec3& lo, const Vec3& hi, std::vector<Index>& out) const;

  const std::vector<Vec3>& points() const { return points_; }
  const std::vector<Triangle>& triangles() const { return triangles_; }

  /// Read-only view of the hierarchy, for algorithms that attach data to its nodes.
  const NodeArray& nodes() const { return nodes_; }
  /// The input index of the k-th triangle in leaf order (leaves own ranges of this order).
  Index ordered_triangle(Index k) const { return order_[k]; }
  /// The corner positions of the k-th triangle in leaf order.
  const std::array<Vec3, 3>& ordered_corners(Index k) const { return ordered_corners_[k]; }

 private:
  Hit nearest(const Vec3& query, double bound_squared) const;

  std::vector<Vec3> points_;
  std::vector<Triangle> triangles_;
  NodeArray nodes_;
  std::vector<Index> order_;                         ///< leaf order -> input triangle
  std::vector<std::array<Vec3, 3>> ordered_corners_;  ///< corners in leaf order, for locality
  std::vector<char> ordered_thin_;                   ///< sliver or degenerate, decided once at build
};

}  // namespace simready
