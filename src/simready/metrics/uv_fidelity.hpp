// UV fidelity of a transfer: how far, in texels, the output's UVs are from the source's at the
// same surface point, how much the UV density changes, and whether UV triangles flip.
//
// Samples: four fixed interior points per output face (the centroid and the points halfway from
// it to the corners) plus area-uniform random points, on average the same number again, each
// face's drawn from a seed its corners give (so a face has the same samples in any surface it is
// part of, whatever changed elsewhere). At each sample the output UV (linear in the output face)
// is compared with the UV of the source at the closest point; every source face within a small
// tolerance of the closest distance is tried and the best match counts, so a sample on a seam
// matches either side.
#pragma once

#include "simready/uv/transfer.hpp"

#include <nlohmann/json.hpp>

#include <limits>
#include <vector>

namespace simready::metrics {

struct UVFidelityOptions {
  double texture_width = 1024, texture_height = 1024;  ///< texels per UV unit along u and v
  /// Source faces within closest distance + this also match a sample. Required (> 0).
  double match_tolerance = 0;
  /// Faces with more than this error at any sample are "broken".
  double broken_texels = 4;
  /// Density ratios outside [1 / density_limit, density_limit] count as distorted.
  double density_limit = 2;
  /// A face whose UV area and expected UV area (its hosts' density times its area) are both under
  /// this many texels^2 is finer than its texture can show a stretch on: its density ratio, a
  /// ratio of two sub-texel areas, is not judged (counted in density_sub_texel instead).
  double density_min_texels2 = 1;
  /// Area-uniform samples per face on average, distributed by area (a face's share rounded up or
  /// down at random, by its own seed), besides the 4 fixed interior ones. The largest error is a
  /// maximum over samples: it grows with them (a face's error peaks over a kink of the source's
  /// map between samples), the percentiles hardly move.
  double random_samples_per_face = 4;
  /// The texture repeats (the default wrap of OBJ/MTL and glTF): UVs a whole number of UV units
  /// apart sample the same texel, so the error is measured modulo whole repeats. A face smeared
  /// across the atlas is still caught: its inside interpolates through the UVs in between.
  bool texture_repeats = true;
  std::uint64_t seed = 1;
};

/// Figures over one set of faces (the transferred ones, or those on created surface).
struct UVErrorSummary {
  std::size_t faces = 0, samples = 0;
  double mean = 0, p50 = 0, p95 = 0, p99 = 0, max = 0;  ///< texels
  std::size_t broken_faces = 0;
  std::size_t density_faces = 0;     ///< faces whose density ratio is defined (non-degenerate host and face)
  std::size_t density_outside = 0;   ///< of those, outside [1/limit, limit]
  std::size_t density_sub_texel = 0;  ///< faces under density_min_texels2, not judged (not in density_faces)
  std::size_t flipped_faces = 0;     ///< UV orientation opposite to the host's as seen from the face (the host not a fold)
  /// Flipped faces whose UV area and expected UV area are both under density_min_texels2 (as
  /// density_sub_texel): a texel or two whichever way they turn, not counted in flipped_faces.
  std::size_t flipped_sub_texel_faces = 0;
  /// Faces whose UV orientation differs from a host that is itself folded against its chart
  /// (SourceAtlas::folded): the source's own flips, not counted in flipped_faces.
  std::size_t faces_over_source_folds = 0;
  /// Faces turned more than 90 degrees from their host (the back of a sheet, a surface turned
  /// back over a fold): their UVs, mirrored against the host's as the geometry mirrors them, are
  /// not flipped; a UV triangle there that keeps the host's orientation is.
  std::size_t faces_over_host_backs = 0;
  /// Raw values kept for merging parts into a total: error per sample, worst error per face.
  std::vector<float> sample_errors, face_max_errors;
  /// The worst faces (at most 10, worst first): face index in the surface measured, its centroid
  /// and its worst error in texels, so a user can find them.
  struct Worst {
    Index face;
    Vec3 centroid;
    float texels;
  };
  std::vector<Worst> worst;
  /// The judged faces furthest outside the density band (at most 10, furthest first, by
  /// |log ratio|): face index, centroid, density ratio and UV area in texels^2, so a user can
  /// see where the texture stretches and whether only faces of a few texels do.
  struct WorstDensity {
    Index face;
    Vec3 centroid;
    float ratio, uv_texels2;
  };
  std::vector<WorstDensity> worst_density;
  std::size_t density_below = 0;  ///< of density_outside, faces under 1 / limit (the texture shrunk on them)
  double broken_percent() const { return faces ? 100.0 * broken_faces / faces : 0.0; }
  double density_inside_percent() const {
    return density_faces ? 100.0 * (density_faces - density_outside) / density_faces : 100.0;
  }
};

/// One output face's figures, for pictures of where the errors are (the visual report).
struct FaceFidelity {
  float max_error = std::numeric_limits<float>::quiet_NaN();      ///< texels; NaN: not measured (no UVs)
  float density_ratio = std::numeric_limits<float>::quiet_NaN();  ///< against the host; NaN: undefined
  bool flipped = false;
  Index judged_against = kNone;  ///< the source face its orientation was judged against (kNone: not judged)
};

struct UVFidelity {
  UVErrorSummary transferred;  ///< faces on surface the source has
  UVErrorSummary created;      ///< faces on surface stage 1 created (no source UVs to preserve)
  std::size_t faces_without_uv = 0;         ///< output faces without UVs
  std::size_t faces_missing_uv = 0;         ///< of those, faces whose source surface has UVs
  std::size_t samples_without_source_uv = 0;  ///< samples over the source's no-UV region
  double texture_width = 0, texture_height = 0, match_tolerance = 0;
  double random_samples_per_face = 0;  ///< as measured (UVFidelityOptions)
  bool texture_repeats = true;
  std::vector<FaceFidelity> faces;  ///< per face of the surface measured (not kept by merge)
};

/// The error (texels) of one sample as measure_uv_fidelity counts it: the output UV \p uv at
/// point \p p of a face with unit normal \p n against the best-matching source face near p.
/// NaN where the source there has no UVs.
double sample_error(const uv::SourceAtlas& atlas, const Vec3& p, const Vec3& n, const Vec2& uv, const UVFidelityOptions& options);

/// \pre surface.uvs, .created have one entry per triangle
UVFidelity measure_uv_fidelity(const uv::SourceAtlas& atlas, const uv::UVSurface& surface, const UVFidelityOptions& options);

/// Combines parts (sums counts, recomputes percentiles from the raw values).
UVFidelity merge(const std::vector<UVFidelity>& parts);

/// The report block (without the raw values).
nlohmann::json to_json(const UVFidelity& f);

}  // namespace simready::metrics
