// `simready convert`, stage 1: every part becomes a verified simulation-ready closed surface.
// Steps per part: robust signed distance field -> CSG between parts -> isosurface -> remesh
// (projected onto the source where it can be trusted) -> verification (topology, exact
// self-intersections, intersections between parts, TetGen). The UV stage plugs in after the
// remesh (see uv_transfer), before the final verification and the write.
#pragma once

#include "simready/mesh/mesh.hpp"
#include "simready/tet/tetrahedralize.hpp"

#include <nlohmann/json.hpp>

#include <functional>
#include <string>
#include <vector>

namespace simready::pipeline {

enum class MergeMode { none, all };

/// A user-named CSG step between two parts (`--csg "a-b"`): a := a op b; for union, b is absorbed.
struct CsgStep {
  enum class Kind { union_, difference, intersection } kind;
  std::string a, b;
};

/// Parses "a+b" (union), "a-b" (difference) or "a*b" (intersection); names are part names.
/// \throw InputError for anything else.
CsgStep parse_csg_step(const std::string& text);

/// Reports progress of a long stage: stage name, part name, fraction done in [0, 1].
using ProgressFn = std::function<void(const std::string& stage, const std::string& part, double fraction)>;

struct ConvertOptions {
  int resolution = 256;        ///< voxels along the longest bounding-box side of each part (at most
                               ///< 4 x resolution along the whole model's)
  double voxel_size = 0;       ///< > 0: the same voxel size for every part, overriding resolution
  double band_voxels = 3;      ///< narrow-band half width
  double edge_length = 0;      ///< 0: the part's source average edge length, clamped to [1, 8] voxels
  bool adaptive = false;       ///< curvature-driven sizing in [min_edge_length, max_edge_length]
  double gradation = 0.5;      ///< max rate of change of the edge length between neighbours
  double min_edge_length = 0;  ///< adaptive; 0: the voxel size
  double max_edge_length = 0;  ///< adaptive; 0: 4 x the uniform edge length
  double tolerance = 0;        ///< adaptive approximation tolerance; 0: 0.1 voxel
  int remesh_iterations = 10;
  bool project_onto_source = true;  ///< else onto the isosurface only
  MergeMode merge = MergeMode::none;
  std::vector<std::string> priority;  ///< part order for making parts disjoint; file order when empty
  std::vector<CsgStep> csg;
  double clearance = -1;       ///< gap kept between parts; < 0: one voxel of the part cut back
  std::size_t max_memory_bytes = 0;  ///< 0: half the physical memory
  bool run_tetgen = true;
  std::string uv_transfer = "cut";  ///< cut, island, nearest or none (stage 2)
  double texture_size = 0;           ///< texels per UV unit for the fidelity figures; 0: the texture's, else 1024
  std::string texture;               ///< image for parts whose material names no texture (--texture): its size counts
  bool compare_uv_modes = false;     ///< also measure nearest and island on the stage 1 surface (report uv.comparison)
  bool texture_clamps = false;       ///< UV errors without forgiving whole texture repeats (see UVFidelityOptions)
  /// cut: where the UVs inside a triangle stray from the source's by more than this (texels),
  /// the surface is remeshed finer (0: never).
  double uv_tolerance = 1.0;
  /// Area-uniform samples per face on average in the UV figures (4 fixed ones besides), those the
  /// cut's steps judge by and those reported (see UVFidelityOptions::random_samples_per_face).
  double uv_samples = 4;
  double snap_ratio = 0.2;           ///< cut: snap instead of split closer than this fraction of an edge
  /// cut: a jump of the closest-point map inside one chart larger than this (texels) is cut like
  /// a seam (0: never).
  double uv_jump_texels = 2.0;
  /// cut: a bend of the map inside one chart (a crease its texture wraps around) where an edge's
  /// linear UVs miss the map by more than this (texels) is cut (0: never, the default: the cuts
  /// halve the broken faces of the spider's legs but move the smooth models' smallest angles and
  /// largest errors by more than their margins, see the README).
  double uv_kink_texels = 0.0;
  /// cut: a crease of the source inside one chart, longer than two target edge lengths, where the
  /// map bends so that a rounding one voxel in radius would miss it by this many texels
  /// (uv::BendCuts) is cut like a seam (0: never). A part whose source has such creases is cut
  /// both with and without them, and the cut with fewer broken faces is kept.
  double uv_bend_texels = 4.0;
  /// cut: an edge of the source inside one chart where the map kinks or folds back (on a surface
  /// turning by under 20 degrees, in a chain of such edges spanning two target edge lengths) so
  /// much that an output triangle straddling it would miss the map by this many texels
  /// (uv::BendCuts::kink_texels) is cut like a seam (0: never).
  double uv_source_kink_texels = 16.0;
  /// cut: an edge between two points of one seam whose middle lies farther than this (voxels)
  /// from one of the seam's charts than from the source is split (0: never, the default).
  double uv_seam_chord_voxels = 0.0;
  bool tetrahedralize = false;       ///< also build the volume mesh (--tet), one region per part
  tet::TetOptions tet;
  ProgressFn progress;
};

/// Figures per output face and point, in the order of ConvertResult::output: what the visual
/// report (--report-dir) colours the surface and the UV layout by.
struct OutputFigures {
  std::vector<float> face_uv_error;       ///< worst sampled UV error, texels; NaN: not measured
  std::vector<float> face_density_ratio;  ///< UV density against the host's; NaN: undefined
  std::vector<char> face_created;         ///< on surface stage 1 created (no source UVs there)
  std::vector<float> point_distance;      ///< distance to the part's source surface
};

struct ConvertResult {
  Mesh output;                 ///< every output part as its own group, with the transferred UVs
  OutputFigures figures;       ///< per face and point, for pictures
  tet::TetMesh volume;         ///< the tet mesh of every part when options.tetrahedralize
  nlohmann::json report;       ///< the --report figures
  std::vector<std::string> warnings;
  std::vector<std::string> failures;  ///< parts that could not be made simulation ready (exit 1)
  bool ok() const { return failures.empty(); }
};

/// Runs stage 1 on \p source (as read: polygons, parts, materials).
/// \throw InputError for options that cannot work on this model (unknown part names, a
///        resolution that needs more than max_memory_bytes, no part with a volume).
ConvertResult convert(const Mesh& source, const ConvertOptions& options);

}  // namespace simready::pipeline
