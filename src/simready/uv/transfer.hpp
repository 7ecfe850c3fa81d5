// Stage 2: UVs for the remeshed target from the source's atlas, in three modes side by side.
//
// - nearest: every target vertex takes the UV of its closest host (proximity transfer, what
//   Blender's Data Transfer, Maya and Houdini do). A triangle that straddles a seam interpolates
//   between two charts and is smeared across the atlas: the baseline.
// - island: every target triangle gets the chart (island) of its largest part and all its
//   corners are projected inside that chart (the paper's section 4.3). No triangle spans two
//   charts, but the triangles that straddle a seam are stretched over it.
// - cut: the target is cut along the source's seam curves first (the paper's section 4.4 and
//   Algorithm 1), so no target triangle crosses a seam; the cut edges become hard edges of a
//   remesh, and a second cut_along_seams on the remeshed surface gives the vertices the remesh
//   added their charts (splitting the few triangles that straddle a seam again); every corner
//   takes its UV from its triangle's chart.
//
// Within one chart, a seam that ends inside it (a slit) is handled by the same host primitive
// rule: when the corners of a triangle disagree with the affine UV map of the host of its
// centroid by more than a jump tolerance, all three corners are taken from that one host.
//
// Within one chart the closest-point map can also jump without a seam: where the target runs
// over a gap of the source narrower than stage 1's voxels (between toes, between the lips, a
// groove), or around the rim of a sheet thinner than a voxel, its points land on one side or
// the other of the gap. The cut splits target edges there too (TransferOptions::jump), and each
// corner takes the UV of its own triangle's side, so those edges become seams of the output.
//
// The terms (intermediate mesh, host primitive, island labelling, cutting along seam curves with
// vertex snapping) are those of the UV-preserving remeshing method this project implements; see
// README.md, "How convert works".
#pragma once

#include "simready/uv/source_atlas.hpp"

#include <array>
#include <cmath>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace simready::uv {

enum class TransferMode { none, nearest, island, cut };

/// "none", "nearest", "island" or "cut". \throw InputError (named "--uv-transfer") otherwise.
TransferMode parse_transfer_mode(const std::string& text);
const char* to_string(TransferMode mode);

struct TransferOptions {
  /// cut: a seam crossing closer to an edge's end than this fraction of the edge moves (snaps)
  /// that end onto the seam instead of splitting the edge, which would leave a sliver whose
  /// area is that fraction of its triangle's.
  double snap_ratio = 0.2;
  /// A target triangle whose centroid is farther than this from every host lies on surface that
  /// stage 1 created (hole caps, contact faces): it is flagged `created` (see
  /// on_created_surface). Required (> 0).
  double created_distance = 0;
  /// cut: edges shorter than this are not split any further. Required (> 0).
  double min_edge_length = 0;
  /// island and cut: UV jump (in UV units) between a corner's own UV and the affine map of the
  /// centroid's host above which the whole triangle is interpolated from that host (slits).
  /// 0 turns the rule off.
  double slit_jump = 0;
  /// island and cut: a triangle whose UVs turn against its host's takes the host's affine map
  /// when no corner moves by more than this (UV units; beyond, the triangle straddles a seam and
  /// the map would smear it). 0 turns the rule off.
  double flip_repair = 0;
  /// cut: UV jump (in UV units) along an edge inside one chart above which the closest-point map
  /// counts as discontinuous there (the two sides of a thin sheet, or of a gap stage 1 closed):
  /// the edge is cut at the jump like at a seam, and the same host primitive rule (at this
  /// tolerance, or slit_jump when smaller) gives each side its own UVs. 0 turns it off.
  double jump = 0;
  /// cut: the jump tolerance for an edge with an end on a seam (UV units; 0: such edges are not
  /// tested). The end's UV in the chart the edge shares is taken on that chart's border, where
  /// the map bends at junctions and corners of the border by a few texels; but where one chart
  /// borders a narrow strip of another on both sides (the raptor's midline, between the two
  /// sheets of one island that its slit's extension made), an edge over the strip has the same
  /// charts at both ends and the shared chart's map jumps across it by far more (75 texels).
  double seam_end_jump = 0;
  /// cut: where the map is continuous along an edge inside one chart but bends (a crease of the
  /// source, such as the edge of a prism whose faces its texture wraps around, or a seam of the
  /// map's density), the edge's linear interpolation departs from the map in between; when it
  /// does by more than this (UV units) at the bend, the edge is split there, so that the bend
  /// becomes an edge of the target and each triangle's corners lie where one affine map holds.
  /// Found by the jump test's bisection (at the jump tolerance), so it needs jump > 0. 0: off.
  double kink = 0;
  /// cut: an edge between two points of one seam whose middle lies farther than this from one
  /// of the seam's charts (than from the source) runs on the other chart's side of a bend of the
  /// seam, and is split there (a distance; 0 turns it off).
  double seam_chord = 0;
  /// cut: refinement rounds (each splits every edge that still crosses a seam).
  int max_rounds = 24;
  /// cut: points that must not move. A seam crossing near such a point (within snap_ratio) runs
  /// through the point where it is, instead of the point moving onto the crossing, and the cut's
  /// needles around it stay. Where it holds everywhere, the cut surface is the input subdivided
  /// in the planes of its own triangles, so it meets itself nowhere the input does not: for a
  /// thin shell whose walls the snaps pushed through each other. Empty: every point may move.
  std::function<bool(const Vec3&)> keep_positions_at;
  /// cut: keep the cut surface free of the intersections its own moves make. A snap that would
  /// turn a triangle at the point by more than 60 degrees takes the seam where the point is
  /// instead, as for a point that may not move (where seams converge, rounds of splits leave
  /// triangles smaller than a snap's move, and a blind snap folds them through each other); and
  /// where the needle clean-up pushed a triangle through another (a sheet closer than a voxel),
  /// it is done again with the points around them kept (up to three times). Off by default:
  /// the later stages mend most of these, and the cut's figures depend on every snap; the
  /// pipeline cuts again with it on when a cut surface does not verify and the cut counted
  /// folding snaps or intersecting pairs.
  bool avoid_intersections = false;
};

/// A target surface with UVs.
struct UVSurface {
  std::vector<Vec3> points;
  std::vector<Triangle> triangles;
  /// UV of every corner; NaN for triangles without UVs (their host region has none).
  std::vector<std::array<Vec2, 3>> uvs;
  std::vector<Index> chart;   ///< per triangle, kNone without UVs
  /// Per triangle: 0, or on surface without a source: kCreatedFar (every transfer flags these,
  /// see created_distance) or kCreatedTurned (flag_created, for the figures).
  std::vector<char> created;
  /// cut: edges whose two triangles have different charts (the embedded seam curves).
  std::vector<std::pair<Index, Index>> seam_edges;
  std::size_t snapped_vertices = 0;   ///< cut: vertices moved onto a seam
  std::size_t split_edges = 0;        ///< cut: edges split where they cross a seam
  std::size_t inserted_junctions = 0; ///< cut: triangles split at their centroid (seam junctions)
  std::size_t same_host_triangles = 0;  ///< interpolated from one host by the slit rule
  std::size_t jump_cuts = 0;  ///< cut: splits and snaps where the map jumps inside one chart
  std::size_t kink_cuts = 0;  ///< cut: splits and snaps where the map bends (TransferOptions::kink)
  /// cut: snaps that turned (or, with avoid_intersections, would have turned) a triangle at the
  /// point by more than 60 degrees.
  std::size_t folding_snaps = 0;
  /// cut: pairs of its triangles that intersect each other at the end of the cut.
  std::size_t intersecting_pairs = 0;
  bool has_uv(std::size_t t) const { return !std::isnan(uvs[t][0].x()); }
};

/// nearest: per-vertex UVs from the closest host; a triangle with a corner without UV gets none.
/// \pre the target is a triangle mesh (consistently oriented for the normal agreement)
UVSurface transfer_nearest(const SourceAtlas& atlas, const std::vector<Vec3>& points,
                           const std::vector<Triangle>& triangles, const TransferOptions& options);

/// island: the chart of each triangle's largest part (by votes of seven points over it), then
/// every corner projected inside that chart.
UVSurface transfer_island(const SourceAtlas& atlas, const std::vector<Vec3>& points,
                          const std::vector<Triangle>& triangles, const TransferOptions& options);

/// cut: splits target edges where they cross a seam (or snaps an edge's end onto it),
/// inserts junction vertices where three charts meet, until every triangle lies in one chart;
/// returns the cut surface with charts, seam_edges and UVs. The positions stay on the input
/// triangles (splits are on edges; snaps move a vertex along one of its edges).
UVSurface cut_along_seams(const SourceAtlas& atlas, const std::vector<Vec3>& points,
                          const std::vector<Triangle>& triangles, const TransferOptions& options);

/// cut, last touch: a triangle whose corners lie on seams (all three, or the two of one edge:
/// each such point is also a corner of triangles of other charts) may belong to a chart they
/// share: a sliver along a seam whose inside lies across it shows its own chart's texture there
/// (sofa_man: one face 440 texels off). For every triangle \p misfit selects, every other such
/// chart is tried, with the corners projected inside it and with the affine map of its host at
/// the centroid extended to them; UVs that turn against that host (unless it is a fold of the
/// source's map, or the triangle faces away from it) are refused, and the UVs \p error judges
/// best (the triangle's worst error with them, in any unit) are kept when they halve its error.
/// Positions and the other triangles stay as they are; seam_edges are updated.
/// \p error is called concurrently.
/// \return the number of triangles that changed chart.
std::size_t relabel_seam_triangles(const SourceAtlas& atlas, UVSurface& s, const std::function<bool(Index)>& misfit,
                                   const std::function<double(Index, const std::array<Vec2, 3>&)>& error);

/// UVSurface::created values.
constexpr char kCreatedFar = 1, kCreatedTurned = 2, kCreatedContact = 3, kCreatedRim = 4;

/// Whether a target triangle with this centroid and unit normal lies on surface stage 1 created,
/// where the source has none to take UVs from:
/// - farther than \p created_distance from every host (hole caps, contact faces between parts);
/// - or turned more than kCreatedFacingDegrees, and less than kSheetBackDegrees, from its closest
///   host (SourceAtlas::locate with the normal): the triangle spans a gap narrower than a voxel
///   that stage 1 closed (between toes, fingers or lips, whose walls are its closest source), or
///   wraps the rim of a sheet or the edge of a blade thinner than a voxel.
/// Where stage 1 only rounds a crease of the source (the sharpest on the clean models, spot's
/// muzzle, turns a face 65 degrees from its host) the surface is the source's; so is the back of
/// a single-sided sheet (hair cards, clothing), which stage 1 thickens into a shell whose back
/// faces the sheet's front (turned about 180 degrees) and shows the same texture.
/// Its UVs still come from one chart; its figures are reported apart.
bool on_created_surface(const SourceAtlas& atlas, const Vec3& centroid, const Vec3& normal, double created_distance);
constexpr double kCreatedFacingDegrees = 75, kSheetBackDegrees = 135;

/// Rims (SourceAtlas::distance_to_rim): a triangle turned more than kRimFacingDegrees (and less
/// than kSheetBackDegrees) from its closest host whose centroid lies within kRimReach times
/// created_distance of an open boundary or a fold of the source wraps that rim: stage 1 gave the
/// zero-thickness edge of a sheet a rounded wall of its own (sofa_head's neck, 1.3% of its faces),
/// where the source's texture, seen from the wall, is squeezed to the rim's line (under half its
/// density past 60 degrees).
constexpr double kRimFacingDegrees = 60, kRimReach = 2;

/// Whether \p c, whose closest host (SourceAtlas::locate) is \p h, lies past a rim of the source
/// (over a hole stage 1 capped, or on the wall it gave the edge of a sheet) rather than over its
/// surface: its closest point is on a rim within \p reach, and it lies farther past it along the
/// host's plane than off that plane. flag_created's rule for kCreatedRim whichever way a face
/// turns, with reach kRimReach times created_distance.
bool beyond_rim(const SourceAtlas& atlas, const Vec3& c, const Host& h, double reach);

/// Whether the triangle (a, b, c), unit normal \p n, lies wholly past a rim of the source: its
/// centroid and its three corners have their closest source points (SourceAtlas::locate with n)
/// on a rim within \p reach, so that the source has no surface under any of it (a face of a
/// hole's cap, or of the lip stage 1 rounds over a rim; the part of a face across a hole's rim
/// that recut_faces cuts off along it). A face across the rim, some corner over the source, is
/// not. flag_created's other rule for kCreatedRim.
bool wholly_past_rim(const SourceAtlas& atlas, const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& n, double reach);

/// s.created[t] for every triangle, for the figures of a final surface: kCreatedFar beyond
/// created_distance, kCreatedRim over a rim of the source (see kRimFacingDegrees) and also,
/// whichever way it faces, past one (its centroid's closest source point on a rim, and the
/// centroid farther past it along the closest source triangle's plane than off it: the strip of
/// a hole's cap within created_distance of the hole's rim; by this rule alone sofa_frog_body's
/// rim faces go 163 -> 652) or wholly past one (wholly_past_rim), kCreatedTurned where on_created_surface holds at its centroid both with its
/// own normal and with the mean of its corners' vertex normals (the surface around it, so that
/// the steps of a staircase isosurface over a thin sheet are judged by the way the surface
/// faces). The transfers themselves flag only kCreatedFar (\p turned false): the turned
/// triangles' UVs come from their charts like all others, and their new points take UVs from
/// there too, where a far triangle's take them halfway along their edges.
/// With \p cut_against (true at a point the disjoint cut made: within reach of a part made
/// disjoint before this one), those triangles are kCreatedContact, contact faces between parts,
/// even where the source runs within created_distance of them.
void flag_created(const SourceAtlas& atlas, UVSurface& s, double created_distance, bool turned = true,
                  const std::function<bool(const Vec3&)>& cut_against = {});

/// Area-weighted unit vertex normals.
std::vector<Vec3> vertex_normals(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles);

}  // namespace simready::uv
