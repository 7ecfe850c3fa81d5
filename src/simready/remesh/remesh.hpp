// Isotropic surface remeshing, uniform or adaptive, with hard (constrained) edges.
//
// Implements the incremental remesher of Botsch & Kobbelt 2004 ("A remeshing approach to
// multiresolution modeling", SGP 2004) with the adaptive extension of Dunyach, Vanderhaeghe,
// Barthe & Botsch 2013 ("Adaptive remeshing for real-time mesh deformation", Eurographics short
// papers): every iteration splits long edges, collapses short ones, flips edges towards valence 6,
// relaxes vertices tangentially and projects them back onto the reference surface. The target
// edge length L is a field L(x); an edge a-b is long above 4/3 L_ab and short below 4/5 L_ab with
// L_ab = (L(a) + L(b)) / 2.
//
// CGAL's isotropic_remeshing (5.5) is uniform only, which is why this exists: simulation meshes
// need fine triangles where the anatomy is curved and coarse ones elsewhere, with a bounded
// gradation, and must keep constrained curves (part borders, open boundaries) exactly.
//
// After the iterations a quality pass removes the remaining bad triangles (min angle below
// min_angle_cleanup_degrees) by angle-improving flips, collapses of the short edge of needles and
// local tangential relaxation, followed by a last projection. A final repair then works on the
// triangles still below that threshold (on the projected mesh, with projected positions): flips,
// collapses and vertex moves that each improve the triangles they change (fewer degenerate ones,
// or a larger smallest angle), checked exactly for local self-intersections, first within the
// usual normal-turn limit and then within 90 degrees. It removes clusters of nearly coincident
// vertices (which marching cubes leaves where the surface passes through a grid corner) and the
// needles of crumpled folds.
//
// Guarantees: every operation keeps the mesh an oriented 2-manifold with the same topology (genus,
// components, boundaries): collapses check the link condition; no operation is applied if it
// turns any affected triangle's normal by more than 60 degrees or makes one nearly degenerate
// (twice its area below 1% of its longest edge squared). Where the surface is crumpled at the
// scale of L (neighbouring normals more than 45 degrees apart), operations are also checked
// exactly for self-intersections with the surrounding two rings. Intersections between parts of
// the surface that are far apart along it (two sheets closer than L) are not checked.
//
// Splits bisect the relatively longest edge first, so strong refinement (L several times below
// the input's edges) does not fan needles out of long edges.
#pragma once

#include "simready/mesh/topology.hpp"

#include <functional>
#include <memory>
#include <utility>
#include <vector>

namespace simready {

class TriangleBVH;

struct RemeshOptions {
  int iterations = 10;
  /// Required: the target edge length at a position (return a constant for uniform remeshing).
  /// Evaluated once per vertex per iteration and at every new vertex.
  std::function<double(const Vec3&)> target_edge_length;
  /// Optional: the closest point on the reference surface. Called once per free vertex per
  /// iteration, for the vertices the quality pass relaxes, and once per free vertex at the end;
  /// without it vertices stay where relaxation puts them. A projection that would fold or
  /// degenerate a triangle is skipped (possible only where the surface has features much
  /// smaller than L).
  std::function<Vec3(const Vec3&)> project;
  /// The quality pass works on triangles with a smaller minimum angle.
  double min_angle_cleanup_degrees = 15.0;
  /// Tangential relaxation (area-weighted centroid, moved in the tangent plane).
  bool relax = true;
  /// > 0: a short hard edge may be collapsed along its polyline, removing an inner vertex of the
  /// polyline (exactly two hard edges, not a corner) that lies within this distance of the chord
  /// that replaces its two edges. Hard polylines then lose the tiny pieces that would otherwise
  /// pin slivers (cuts along UV seams), staying within this distance of the input polyline's
  /// vertices. 0: hard edges are never collapsed.
  double hard_edge_tolerance = 0;
};

/// A triangle surface with constrained edges, given by point index pairs (any order).
struct TriangleSurface {
  std::vector<Vec3> points;
  std::vector<Triangle> triangles;
  std::vector<std::pair<Index, Index>> hard_edges;
};

struct RemeshStats {
  std::size_t splits = 0;
  std::size_t collapses = 0;
  std::size_t flips = 0;  ///< valence flips and quality flips
  int iterations = 0;
  double seconds = 0.0;
};

/// Remeshes \p input towards the edge length field of \p options.
///
/// Hard edges (those of input.hard_edges and every boundary edge of an open input) may be split at
/// their midpoint, the halves staying hard, but are never flipped, and never collapsed unless
/// options.hard_edge_tolerance allows it along the polyline; vertices on hard edges never move
/// (neither relaxed nor projected), so the hard polylines and open boundaries of the output are
/// those of the input, only refined (or, with a tolerance, simplified within it). Corners
/// (hard-edge valence != 2) are kept.
///
/// \pre input is an oriented 2-manifold triangle mesh (possibly with boundary)
/// \return the remeshed surface; its hard_edges are the (split) hard edges, boundary edges included.
/// \throw std::invalid_argument when target_edge_length is empty or returns a non-positive or
///        non-finite length, when a hard edge is not an edge of the mesh, or when the input is not
///        an oriented 2-manifold (see HalfedgeMesh).
TriangleSurface remesh(const TriangleSurface& input, const RemeshOptions& options, RemeshStats* stats = nullptr);

/// Closest points on a fixed triangle mesh (a TriangleBVH), the usual reference surface of
/// remesh(). Thread-safe queries.
/// Use it as the projector (`[&](const Vec3& x) { return ref.closest_point(x); }`) and to carry
/// per-vertex fields of the reference mesh, such as a sizing field, to arbitrary positions.
class ReferenceSurface {
 public:
  /// \throw std::invalid_argument for an index out of range or a mesh without triangles.
  ReferenceSurface(std::vector<Vec3> points, std::vector<Triangle> triangles);
  ~ReferenceSurface();
  ReferenceSurface(ReferenceSurface&&) noexcept;
  ReferenceSurface& operator=(ReferenceSurface&&) noexcept;

  struct Hit {
    Vec3 point;
    Index triangle = kNone;
    Vec3 barycentric;  ///< of point in triangle
  };
  Hit closest(const Vec3& x) const;
  Vec3 closest_point(const Vec3& x) const { return closest(x).point; }
  /// A per-vertex field of the reference mesh interpolated linearly at the closest point to x.
  /// \throw std::invalid_argument when values.size() is not the number of reference points
  double interpolate(const std::vector<double>& values, const Vec3& x) const;

 private:
  std::unique_ptr<TriangleBVH> tree_;
};

}  // namespace simready
