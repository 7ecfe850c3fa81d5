// The source side of the UV transfer: the source's triangles with their per-corner UVs, their UV
// charts (islands: triangles connected through edges that are not seams) and a search structure
// over the triangles that may *host* a projection (lie on the surface stage 1 kept).
//
// Terms of the paper this stage implements: the remeshed *target* is projected onto the
// *source*; each target vertex lands on a *host primitive* (a source triangle) with barycentric
// coordinates; the projected target is the *intermediate mesh*.
#pragma once

#include "simready/mesh/mesh.hpp"
#include "simready/mesh/topology.hpp"

#include <array>
#include <memory>
#include <vector>

namespace simready {
class TriangleBVH;
}

namespace simready::uv {

/// A point of the source surface: its host triangle and barycentric coordinates there.
struct Host {
  Index triangle = kNone;  ///< atlas triangle; kNone when nothing was found
  Vec3 barycentric = Vec3::Zero();
  Vec3 point = Vec3::Zero();
  double distance = 0;  ///< from the query point
  bool found() const { return triangle != kNone; }
};

/// Creases of the source where a chart's map bends (the texture wraps around the crease, as on
/// a prism whose faces it covers in turn), to be cut like seams: an output that rounds the
/// crease by a fraction of a voxel, or runs a chord under it, lands on points whose UVs its
/// linear interpolation cannot follow, and only an output edge along the crease keeps each
/// triangle over one face. An edge inside a chart is cut when its faces turn by at least
/// min_degrees and rate * voxel * angle / 2 >= min_texels, rate being the map's change across
/// the edge (texels per unit length, the larger of its two faces'): the UV error of a rounding
/// one voxel in radius. Small turns count: on the assimp spider's leg, the 56 edges over 4
/// texels at 1 degree leave 0.9% of its faces broken, the 56 over 1 texel at 20 degrees 8.5%.
struct BendCuts {
  double min_texels = 0;  ///< 0: no bend cuts
  double min_degrees = 1;
  /// Shorter edges are left: an output whose triangles are larger than the source's crosses
  /// several creases whichever way it is cut (smaller triangles mend that, not cuts).
  double min_length = 0;
  double voxel = 0;
  double texture_width = 1024, texture_height = 1024;
  /// Also cut where a chart's map kinks (its rate across an edge changes; a fold, where the UV
  /// triangles on both sides lie on one side of the edge's UV image, is the extreme case) so that
  /// an output triangle of edge_length straddling the edge would miss the map by kink_texels or
  /// more in its middle (kink * edge_length / 4), where the surface turns by under 20 degrees
  /// and the chain of such edges spans min_length. 0: no kink cuts.
  double kink_texels = 0;
  double edge_length = 0;  ///< the output's edge length, for kink_texels
};

class SourceAtlas {
 public:
  /// The triangles of the given parts of \p triangulated (all parts when empty), positions welded
  /// exactly (so seams stored as split vertices are seen), oriented consistently outwards
  /// (orient_consistently, UVs following their corners) and labelled by chart; with \p bends,
  /// the charts are cut along the creases where their maps bend too (see BendCuts).
  /// \pre every face of \p triangulated is a triangle
  SourceAtlas(const Mesh& triangulated, const std::vector<Index>& parts, const BendCuts& bends = {});
  ~SourceAtlas();
  SourceAtlas(SourceAtlas&&) noexcept;
  SourceAtlas& operator=(SourceAtlas&&) noexcept;

  /// Restricts the hosts to the triangles that lie on \p surface (the final surface of the part):
  /// a triangle qualifies when one of four points of it (centroid and three points near the
  /// corners) is within \p tolerance of the surface where the surface faces the same way (normals
  /// less than 90 degrees apart). Interior shells and the hidden side of inter-penetrating parts,
  /// which stage 1 removed, then cannot capture projections. When no triangle qualifies the
  /// restriction is not applied.
  void restrict_hosts(const std::vector<Vec3>& surface_points, const std::vector<Triangle>& surface_triangles,
                      double tolerance);

  /// The closest host to \p query. With a non-zero \p normal (the target's normal at the query),
  /// among hosts within a little more (half a typical edge) than the closest distance one facing
  /// the same way is preferred, so the two sides of a thin sheet are told apart. With \p chart !=
  /// kNone only triangles of that chart are hosts (any of them when no host of the chart is
  /// eligible), and the distance is that of the chart's closest host: a part of the chart farther
  /// off that happens to face the same way is never preferred to it.
  Host locate(const Vec3& query, const Vec3& normal = Vec3::Zero(), Index chart = kNone) const;

  /// Every host triangle whose distance to \p query is <= \p radius (atlas indices, unsorted).
  void hosts_within(const Vec3& query, double radius, std::vector<Index>& out) const;

  /// UV at a host point, by linear interpolation in its triangle.
  /// \pre has_uv(host.triangle)
  Vec2 uv_at(const Host& host) const;
  /// The point of triangle t closest to \p x (clamped to the triangle, unlike uv_extended).
  Host closest_on(Index t, const Vec3& x) const;
  /// UV of triangle t's affine map extended to \p x (x projected onto t's plane): the "same host
  /// primitive" rule, which interpolates a whole target triangle from one source triangle.
  Vec2 uv_extended(Index t, const Vec3& x) const;

  std::size_t size() const { return triangles_.size(); }
  const std::vector<Vec3>& points() const { return points_; }
  const std::vector<Triangle>& triangles() const { return triangles_; }
  const std::array<Vec2, 3>& corner_uvs(Index t) const { return uvs_[t]; }
  bool has_uv(Index t) const { return chart_[t] != kNone; }
  /// Chart of triangle t, kNone for triangles without UVs (the no-UV region). Charts here are
  /// *sheets*: islands cut further along their slits, so that every seam separates two charts.
  Index chart(Index t) const { return chart_[t]; }
  std::size_t num_charts() const { return chart_triangles_.size(); }
  /// Unit normal of t (zero for degenerate triangles).
  const Vec3& normal(Index t) const { return normal_[t]; }
  bool is_host(Index t) const { return host_[t] != 0; }
  std::size_t num_hosts() const { return num_hosts_; }
  /// Material of the source face t came from (kNone: none).
  Index material(Index t) const { return material_[t]; }
  /// Signed UV area (times two) of t, counter-clockwise positive.
  double uv_area2(Index t) const;
  /// Whether t's UV triangle turns the other way from most of its chart's UV area (a fold of
  /// the source's own map: an output triangle there may differ from t's turn without a flip of
  /// ours). A mirrored chart is not folded: its triangles turn the way its area does.
  bool folded(Index t) const;
  /// Seam edges (interior edges between triangles with UVs that differ at an endpoint), between
  /// two charts or inside one (a slit).
  std::size_t seam_edges() const { return seam_edges_; }

  /// A point where three or more charts (the no-UV region counting as one) meet.
  struct Junction {
    Vec3 point;
    std::vector<Index> charts;  ///< sorted
  };
  /// The junction closest to \p query within \p max_distance, or null.
  const Junction* nearest_junction(const Vec3& query, double max_distance) const;
  std::size_t num_junctions() const { return junctions_.size(); }

  /// Distance from \p query to the nearest rim of the source: an open boundary edge, or a fold
  /// edge whose two triangles turn by more than kRimFoldDegrees (a sheet folded back on itself).
  /// The source has no surface beyond a rim, and stage 1 wraps it in a rounded wall of its own.
  /// Infinity when no rim lies within \p max_distance.
  double distance_to_rim(const Vec3& query, double max_distance) const;
  static constexpr double kRimFoldDegrees = 135;
  std::size_t slit_edges() const { return slit_edges_; }
  /// Edges inside charts cut because the map bends there (BendCuts), counted apart from the slits
  /// they are cut as.
  std::size_t bend_edges() const { return bend_edges_; }
  /// Edges inside charts cut because the map kinks there (BendCuts::kink_texels), counted apart
  /// from the slits they are cut as.
  std::size_t kink_edges() const { return kink_edges_; }
  /// Edges added to extend slits to their chart's border (see the constructor), and slit edges
  /// whose two sides still lie in one sheet.
  std::size_t extension_edges() const { return extension_edges_; }
  std::size_t unseparated_slit_edges() const { return unseparated_slit_edges_; }
  /// Islands: triangles connected through edges that are not seams (before the slit cuts).
  std::size_t num_islands() const { return islands_; }

 private:
  void build_tree();
  Host closest_of(const Vec3& query, const std::vector<Index>& candidates, Index chart) const;

  std::vector<Vec3> points_;
  std::vector<Triangle> triangles_;
  std::vector<std::array<Vec2, 3>> uvs_;
  std::vector<Index> chart_;
  std::vector<Index> material_;
  std::vector<Vec3> normal_;
  std::vector<std::vector<Index>> chart_triangles_;
  std::vector<double> chart_uv_area2_;  ///< per chart: sum of its triangles' signed UV areas
  std::vector<char> host_;
  std::size_t num_hosts_ = 0;
  std::size_t seam_edges_ = 0, slit_edges_ = 0, extension_edges_ = 0, unseparated_slit_edges_ = 0, islands_ = 0;
  std::size_t bend_edges_ = 0, kink_edges_ = 0;
  std::unique_ptr<TriangleBVH> tree_;  ///< over the hosts
  std::vector<Index> tree_triangle_;   ///< tree triangle -> atlas triangle
  double typical_edge_ = 0;
  std::vector<Junction> junctions_;
  std::unique_ptr<TriangleBVH> junction_tree_;  ///< one degenerate triangle per junction
  std::unique_ptr<TriangleBVH> rim_tree_;      ///< one degenerate triangle per rim edge
};

}  // namespace simready::uv
