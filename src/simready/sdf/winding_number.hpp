// The generalized winding number of a triangle soup: the signed solid angle the surface subtends
// at a point, over 4 pi (Jacobson, Kavan and Sorkine-Hornung, "Robust Inside-Outside Segmentation
// using Generalized Winding Numbers", SIGGRAPH 2013). It is 1 inside and 0 outside a closed,
// outward-oriented surface and degrades gracefully on broken ones: a hole only blurs the field
// near the hole, a few flipped faces only near those faces, and overlapping shells add up (2 in
// the overlap). That is why it gives the sign of signed distance fields on broken models: the
// caller thresholds at 0.5.
//
// FastWindingNumber is the hierarchical approximation of Barill, Dickson, Schmidt, Levin and
// Jacobson, "Fast Winding Numbers for Soups and Clouds" (SIGGRAPH 2018): every node of a
// TriangleBVH stores the Taylor expansion of its triangles' dipole field about their
// area-weighted centroid, up to the second-order term; a node farther than beta times its radius
// is evaluated by its expansion, a nearer one by its children, and a leaf by the exact solid
// angles of its triangles (Van Oosterom and Strackee, "The Solid Angle of a Plane Triangle",
// IEEE Trans. Biomed. Eng. 1983, in its atan2 form).
#pragma once

#include "simready/mesh/topology.hpp"
#include "simready/mesh/triangle_bvh.hpp"

#include <array>
#include <vector>

namespace simready {

/// Signed solid angle of the triangle (a, b, c) seen from \p query, in [-2 pi, 2 pi]; positive when
/// the triangle's front (counter-clockwise) side faces the query. 0 for degenerate triangles and
/// for queries in the triangle's plane.
double solid_angle(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& query);

/// Brute-force generalized winding number: the sum of every triangle's solid angle over 4 pi.
/// O(triangles) per query; the reference for FastWindingNumber.
/// \pre every index of \p triangles is < points.size()
double exact_winding_number(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
                            const Vec3& query);

class FastWindingNumber {
 public:
  /// Builds the hierarchy and its expansions: O(n log n).
  /// \param beta accuracy/speed trade-off: a node is approximated when the query is farther than
  ///        beta times the node's radius. At 2 the error is a few 1e-3 (worst inside convex
  ///        shapes, where the nodes' truncation errors share a sign); 3 brings it below 1e-3 at
  ///        about 2.5 times the cost.
  /// \pre triangles is non-empty, every index is < points.size(), beta > 1 (the expansion
  ///      diverges inside the node's bounding sphere).
  /// \throw std::invalid_argument when the preconditions do not hold.
  FastWindingNumber(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles, double beta = 2.0);

  /// Approximate generalized winding number at \p query. Thread-safe.
  double operator()(const Vec3& query) const { return evaluate_with(query, beta_); }
  /// The same with another accuracy/speed trade-off than the one built with, for callers that
  /// need only the side of a threshold and refine where a coarse value lands near it. On the
  /// models in ../shared/data, at points within half a voxel of the surface, beta 1.25 errs by
  /// at most 0.135 (the overlapping shells of the chai3d heart; about 0.05 elsewhere) at a third
  /// of the cost of beta 2. The expansions are the same, so any beta > 1 works without a rebuild.
  /// \pre beta > 1
  double evaluate_with(const Vec3& query, double beta) const;
  /// out[i] = (*this)(queries[i]), evaluated in parallel with oneTBB.
  void evaluate(const std::vector<Vec3>& queries, std::vector<double>& out) const;

  /// The hierarchy the expansions live on; its closest_point gives a signed distance field its
  /// magnitude, so sign and distance need one build.
  const TriangleBVH& hierarchy() const { return bvh_; }
  double beta() const { return beta_; }

 private:
  /// What the traversal reads at every node it visits, mirroring the node of bvh_ with the same
  /// index: 32 bytes, so a sibling pair shares a cache line and the traversal touches nothing else
  /// until it evaluates an expansion or a leaf. The centre is a float and the moments are taken
  /// about exactly that float point, so the rounding costs no accuracy.
  struct alignas(32) Cell {
    std::array<float, 3> center{};  ///< area-weighted centroid of the node's triangles
    float radius = 0;               ///< every corner of the node's triangles lies within it of center
    Index first = kNone;            ///< as TriangleBVH::Node::first
    Index count = 0;                ///< as TriangleBVH::Node::count
  };
  /// Moments of one node's triangles about its centre (y = x - center, n dA the area-weighted
  /// normal): order 0 is the dipole sum, orders 1 and 2 the moments of y and y y^T against n.
  /// Accumulated in double, stored in float: the expansion is an approximation to ~1e-3 anyway,
  /// and 128 bytes (two cache lines) instead of 240 is what the memory-bound traversal feels.
  template <class Real>
  struct MomentsOf {
    Eigen::Matrix<Real, 3, 1> dipole = Eigen::Matrix<Real, 3, 1>::Zero();  ///< integral of n dA
    Eigen::Matrix<Real, 3, 3> first = Eigen::Matrix<Real, 3, 3>::Zero();   ///< (i, k): integral of y_i n_k dA
    /// For k = 0..2, the upper triangle (xx, xy, xz, yy, yz, zz) of the integral of y y^T n_k dA.
    std::array<Real, 18> second{};
  };
  struct alignas(64) Moments : MomentsOf<float> {};
  void build_expansions();

  TriangleBVH bvh_;
  double beta_;
  std::vector<Cell, AlignedAllocator<Cell, 64>> cells_;  ///< one per node of bvh_
  std::vector<Moments> moments_;                         ///< one per node of bvh_
};

}  // namespace simready
