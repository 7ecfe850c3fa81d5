// Narrow-band signed distance fields of parts (OpenVDB 10), their CSG, and isosurface extraction.
// OpenVDB stays inside level_set.cpp: callers see an opaque LevelSet handle.
#pragma once

#include "simready/mesh/topology.hpp"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace simready::sdf {

/// A narrow-band level set: negative inside, positive outside, distances in world units.
class LevelSet {
 public:
  LevelSet();
  ~LevelSet();
  LevelSet(const LevelSet&) = delete;
  LevelSet& operator=(const LevelSet&) = delete;
  LevelSet(LevelSet&&) noexcept;
  LevelSet& operator=(LevelSet&&) noexcept;

  double voxel_size() const;
  std::size_t active_voxels() const;
  std::size_t memory_bytes() const;
  bool empty() const;  ///< no interior at all
  /// Volume enclosed by the zero level set (world units).
  double enclosed_volume() const;
  /// A deep copy (CSG consumes its operands).
  LevelSet copy() const;
  /// Calls \p visit with the world position and value of every active voxel (for checks and
  /// diagnostics; serial).
  void for_each_active(const std::function<void(const Vec3& position, double value)>& visit) const;

  struct Impl;
  std::unique_ptr<Impl> impl;
};

/// Triangle soup of one part, in world coordinates.
struct TriangleSoup {
  std::vector<Vec3> points;
  std::vector<Triangle> triangles;
};

struct VoxelizeStats {
  std::size_t active_voxels = 0;
  double distance_seconds = 0;  ///< OpenVDB unsigned narrow band
  double sign_seconds = 0;      ///< winding-number sign, caps included
  double caps_seconds = 0;      ///< of sign_seconds: the search for caps over holes
  double repair_seconds = 0;    ///< of sign_seconds: the rounds closing open edges of the isosurface
  int repair_rounds = 0;
  std::size_t leaves_by_crossings = 0;  ///< 8^3 leaves signed from line crossings, not evaluations
  std::size_t winding_evaluations = 0;  ///< voxels whose side was computed, not inferred
  std::size_t cap_voxels = 0;   ///< voxels added where the implied surface runs far from the mesh (holes)
};

/// Scan-converts a part into a narrow-band signed distance field whose sign does not trust the
/// mesh: the unsigned distance comes from OpenVDB's meshToVolume, the sign from the generalized
/// winding number (Jacobson et al. 2013, fast approximation of Barill et al. 2018) thresholded at
/// 0.5, so holes, flipped faces, self-intersections and nested or overlapping shells are handled.
/// \param band_voxels half-width of the narrow band in voxels (>= 3 for CSG and remeshing)
/// \pre soup non-empty, voxel_size > 0
LevelSet voxelize(const TriangleSoup& soup, double voxel_size, double band_voxels = 3.0, VoxelizeStats* stats = nullptr);

/// The same narrow band with OpenVDB's own flood-fill sign: the baseline our robust sign is
/// measured against (benchmarks), not used by the pipeline.
LevelSet voxelize_with_flood_fill_sign(const TriangleSoup& soup, double voxel_size, double band_voxels = 3.0);

/// Estimated peak bytes while voxelizing a soup of this total area at this voxel size
/// (OpenVDB's intermediate grids, the winding-number hierarchy, the band itself).
std::size_t estimate_voxelize_bytes(double surface_area, double voxel_size, double band_voxels = 3.0);
/// Estimated bytes of the finished level set, which stays in memory until the CSG is done.
std::size_t estimate_level_set_bytes(double surface_area, double voxel_size, double band_voxels = 3.0);

/// a := a ∪ b, a := a ∩ b, a := a \ (b grown by clearance). b is resampled to a's voxels when
/// they differ; b itself is left unchanged.
void csg_union(LevelSet& a, const LevelSet& b);
void csg_intersection(LevelSet& a, const LevelSet& b);
void csg_difference(LevelSet& a, const LevelSet& b, double clearance = 0.0);

/// \p level_set in the voxels (and narrow band) of \p like, resampled as the CSG functions
/// resample an operand whose voxels differ; a copy when they agree. Lets a caller that combines
/// one large part with many small parts of one voxel size resample the large one once.
LevelSet resampled(const LevelSet& level_set, const LevelSet& like);

/// Triangulated zero isosurface (OpenVDB volumeToMesh, adaptivity 0 by default), oriented
/// outwards; quads are split along their shorter diagonal.
TriangleSoup extract_isosurface(const LevelSet& level_set, double adaptivity = 0.0);

/// Makes the field a distance field again around its zero level set (OpenVDB levelSetRebuild:
/// the zero set is meshed and scan-converted anew), for fields whose values away from the zero
/// crossing disagree with it (a sign that flips far from the mesh, as over the caps of holes).
void rebuild(LevelSet& level_set, double band_voxels = 3.0);

}  // namespace simready::sdf
