#include "simready/pipeline/convert.hpp"
#include "simready/pipeline/verify.hpp"

#include "simready/error.hpp"
#include "simready/io/textures.hpp"
#include "simready/mesh/intersections.hpp"
#include "simready/mesh/orientation.hpp"
#include "simready/mesh/topology.hpp"
#include "simready/mesh/triangle_bvh.hpp"
#include "simready/mesh/triangulate.hpp"
#include "simready/mesh/weld.hpp"
#include "simready/metrics/surface_distance.hpp"
#include "simready/metrics/triangle_quality.hpp"
#include "simready/remesh/remesh.hpp"
#include "simready/remesh/sizing.hpp"
#include "simready/sdf/level_set.hpp"
#include "simready/tet/tetgen_check.hpp"
#include "simready/uv/creases.hpp"
#include "simready/uv/off_chart.hpp"
#include "simready/uv/onto_source.hpp"
#include "simready/uv/recut.hpp"
#include "simready/uv/slivers.hpp"
#include "simready/uv/source_face_maps.hpp"
#include "simready/uv/transfer.hpp"
#include "simready/metrics/uv_fidelity.hpp"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <numeric>
#include <optional>
#include <set>

namespace simready::pipeline {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// One source part on its way through stage 1.
struct Part {
  std::string name;
  Index source_part = kNone;
  std::vector<Index> source_parts;  ///< every source part this part holds (unions absorb others)
  Index material = kNone;  ///< dominant (by area) material of the source part
  sdf::TriangleSoup source;  ///< welded source triangles of the part
  BoundingBox bbox;
  double area = 0;
  double source_edge_length = 0;
  double voxel_size = 0;
  sdf::LevelSet level_set;
  bool absorbed = false;  ///< merged into another part by a union
  /// Enclosed volume before the disjoint cuts took earlier parts away (-1: no cut reached it),
  /// and the earlier parts whose cut took some of it.
  double volume_before_disjoint = -1;
  std::vector<std::string> cut_by;
  sdf::TriangleSoup isosurface;
  sdf::TriangleSoup result;
  std::unique_ptr<TriangleBVH> iso_tree, source_tree;
  std::unique_ptr<TriangleBVH> contact_tree;  ///< isosurfaces of the parts next to this one
  /// Isosurfaces of the earlier parts whose disjoint cut took some of this one, near it: this
  /// part's surface within the clearance of them is contact surface the cut made.
  std::unique_ptr<TriangleBVH> cut_against_tree;
  /// Triangles of earlier remeshes that intersected each other: remeshed finer around them.
  sdf::TriangleSoup trouble;
  std::unique_ptr<TriangleBVH> trouble_tree;
  std::vector<double> sizing;                 ///< adaptive: target length per isosurface point
  double remesh_scale = 1, contact_scale = 1;  ///< of the last remesh, which the UV cut repeats
  bool remeshed = false;                       ///< false: the isosurface was kept as it is
  std::optional<uv::UVSurface> uv;             ///< stage 2's result (its positions are result's)
  std::optional<metrics::UVFidelity> uv_fidelity;
  std::map<std::string, metrics::UVFidelity> uv_baselines;  ///< --uv-compare: nearest / island on the same surface
  nlohmann::json report = nlohmann::json::object();
  std::vector<std::string> warnings, failures;

  /// What a remesh changes, to take a failed attempt back.
  struct Saved {
    sdf::TriangleSoup result, trouble;
    std::vector<double> sizing;
    nlohmann::json report;
    double remesh_scale, contact_scale;
    bool remeshed;
  };
  Saved save() const { return {result, trouble, sizing, report, remesh_scale, contact_scale, remeshed}; }
  void restore(Saved s) {
    result = std::move(s.result);
    sizing = std::move(s.sizing);
    report = std::move(s.report);
    remesh_scale = s.remesh_scale;
    contact_scale = s.contact_scale;
    remeshed = s.remeshed;
    trouble = std::move(s.trouble);
    trouble_tree = trouble.triangles.empty() ? nullptr : std::make_unique<TriangleBVH>(trouble.points, trouble.triangles);
  }
};

/// The triangles of one source part, points renumbered and coincident positions merged, so the
/// winding number and the projection see one surface even where the file splits vertices.
sdf::TriangleSoup part_soup(const Mesh& tri, Index part) {
  std::vector<Index> remap(tri.points.size(), kNone);
  sdf::TriangleSoup soup;
  for (std::size_t f = 0; f < tri.num_faces(); ++f) {
    if (tri.face_part[f] != part) continue;
    Triangle t;
    for (int k = 0; k < 3; ++k) {
      const Index p = tri.corner_point[tri.face_begin(f) + k];
      if (remap[p] == kNone) {
        remap[p] = static_cast<Index>(soup.points.size());
        soup.points.push_back(tri.points[p]);
      }
      t[k] = remap[p];
    }
    soup.triangles.push_back(t);
  }
  // Exact weld via a throw-away Mesh keeps one welding implementation.
  Mesh m;
  m.points = soup.points;
  for (const Triangle& t : soup.triangles) m.add_face(t.data(), nullptr, 3, 0, kNone);
  m.part_names = {"p"};
  weld_points(m);
  soup.points = std::move(m.points);
  for (std::size_t f = 0; f < soup.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k) soup.triangles[f][k] = m.corner_point[3 * f + k];
  return soup;
}

std::size_t default_max_memory() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return std::size_t(8) << 30;
  return static_cast<std::size_t>(pages) * static_cast<std::size_t>(page) / 2;
}

std::string gib(std::size_t bytes) { return fmt::format("{:.2f} GiB", bytes / double(std::size_t(1) << 30)); }

bool boxes_overlap(const BoundingBox& a, const BoundingBox& b, double margin) {
  for (int k = 0; k < 3; ++k)
    if (a.max[k] + margin < b.min[k] || b.max[k] + margin < a.min[k]) return false;
  return true;
}

/// Appends \p from to \p into, renumbering its points after those already there.
void append_soup(sdf::TriangleSoup& into, const sdf::TriangleSoup& from) {
  const Index offset = static_cast<Index>(into.points.size());
  into.points.insert(into.points.end(), from.points.begin(), from.points.end());
  for (Triangle t : from.triangles) {
    for (Index& q : t) q += offset;
    into.triangles.push_back(t);
  }
}

/// Removes the connected components enclosing less than \p min_volume: specks a simulation has no
/// use for. \return how many were removed.
std::size_t drop_fragments(sdf::TriangleSoup& soup, double min_volume) {
  std::size_t count = 0;
  const std::vector<Index> component = triangle_components(soup.triangles, soup.points.size(), &count);
  if (count <= 1) return 0;
  std::vector<double> volume(count, 0.0);
  for (std::size_t t = 0; t < soup.triangles.size(); ++t) {
    const Triangle& tri = soup.triangles[t];
    volume[component[t]] += soup.points[tri[0]].dot(soup.points[tri[1]].cross(soup.points[tri[2]])) / 6.0;
  }
  std::vector<Triangle> kept;
  for (std::size_t t = 0; t < soup.triangles.size(); ++t)
    if (std::abs(volume[component[t]]) >= min_volume) kept.push_back(soup.triangles[t]);
  if (kept.empty()) return 0;  // everything is small: keep it rather than lose the part
  std::size_t dropped = 0;
  for (double v : volume) dropped += std::abs(v) < min_volume;
  // Renumber the points that are still used.
  std::vector<Index> remap(soup.points.size(), kNone);
  std::vector<Vec3> points;
  for (Triangle& t : kept)
    for (Index& p : t) {
      if (remap[p] == kNone) {
        remap[p] = static_cast<Index>(points.size());
        points.push_back(soup.points[p]);
      }
      p = remap[p];
    }
  soup.points = std::move(points);
  soup.triangles = std::move(kept);
  return dropped;
}

Vec3 triangle_normal(const std::vector<Vec3>& pts, const Triangle& t) {
  return (pts[t[1]] - pts[t[0]]).cross(pts[t[2]] - pts[t[0]]);
}

/// The source's edge length, so the output is neither coarser nor much denser than the source,
/// but within [1, 8] voxels: finer than a voxel resolves nothing, and coarser than 8 voxels
/// (a coarse source, such as a 10-triangle polyhedron) cannot follow the shape an isotropic mesh
/// has to approximate.
double default_edge_length(const Part& part) {
  return std::clamp(part.source_edge_length, part.voxel_size, 8.0 * part.voxel_size);
}

/// Warnings for the parts that vanished, and the report's "vanished_parts": those thinner than
/// about two voxels (or open sheets), and those inside earlier parts, which the disjoint cuts took
/// away (joint helpers inside a body); for the parts kept with under half their volume, the rest
/// being inside earlier parts; and for the parts kept that are under two voxels thick on average
/// (their own thickness, before the cuts). Four or more of one kind make one warning, not one
/// each (makehuman with helpers loses 94 parts inside its body and keeps 34 tiny joints).
void warn_part_losses(const std::vector<const Part*>& vanished_thin, const std::vector<const Part*>& inside,
                      const std::vector<const Part*>& mostly_inside, const std::vector<const Part*>& thin,
                      ConvertResult& result) {
  nlohmann::json list = nlohmann::json::array();
  for (const Part* p : vanished_thin) list.push_back({{"name", p->name}, {"voxel_size", p->voxel_size}, {"reason", "thin"}});
  for (const Part* p : inside)
    list.push_back({{"name", p->name}, {"voxel_size", p->voxel_size}, {"reason", "inside earlier parts"}, {"inside_of", p->cut_by}});
  if (!list.empty()) result.report["vanished_parts"] = std::move(list);
  auto names = [](const std::vector<const Part*>& parts, const char* where = "the report's vanished_parts lists them") {
    std::string text;
    const std::size_t shown = std::min<std::size_t>(parts.size(), 8);
    for (std::size_t i = 0; i < shown; ++i) text += (i ? ", '" : "'") + parts[i]->name + "'";
    if (parts.size() > shown) text += fmt::format(" and {} more ({})", parts.size() - shown, where);
    return text;
  };
  // One warning per part, or one for all of them from four on.
  auto warn = [&](const std::vector<const Part*>& parts, auto each, auto all) {
    if (parts.size() < 4) {
      for (const Part* p : parts) result.warnings.push_back(each(p));
    } else {
      result.warnings.push_back(all());
    }
  };
  const std::string thin_why = "it encloses no volume thicker than about two voxels (an open sheet, or thinner than the "
                               "voxels); use a finer --resolution or --voxel-size to keep it";
  warn(
      vanished_thin,
      [&](const Part* p) { return fmt::format("part '{}' vanished at voxel size {:.4g}: {}", p->name, p->voxel_size, thin_why); },
      [&] {
        return fmt::format("{} parts vanished, each enclosing no volume thicker than about two of its voxels (open sheets, or "
                           "thinner than the voxels): {}; use a finer --resolution or --voxel-size to keep them",
                           vanished_thin.size(), names(vanished_thin));
      });
  warn(
      thin,
      [](const Part* p) {
        return fmt::format("part '{}' is thin: about {:.2f} voxels thick on average at voxel size {:.4g}; details may be lost "
                           "(use a finer --resolution)",
                           p->name, p->report["estimated_thickness_voxels"].get<double>(), p->voxel_size);
      },
      [&] {
        return fmt::format("{} parts are thin, under two voxels thick on average: {}; details may be lost (use a finer "
                           "--resolution)",
                           thin.size(), names(thin, "each part's estimated_thickness_voxels in the report"));
      });
  auto earlier = [](const Part* p) {
    std::string text;
    for (std::size_t i = 0; i < p->cut_by.size() && i < 3; ++i) text += (i ? ", '" : "'") + p->cut_by[i] + "'";
    if (p->cut_by.size() > 3) text += fmt::format(" and {} more", p->cut_by.size() - 3);
    return text;
  };
  const std::string disjoint = "the parts are made disjoint in priority order (file order by default), each losing what "
                               "earlier parts hold";
  warn(
      inside,
      [&](const Part* p) {
        return fmt::format("part '{}' vanished: it lies inside the earlier part{} {}; {}; to keep it, list it earlier in "
                           "--priority or use --merge all",
                           p->name, p->cut_by.size() == 1 ? "" : "s", earlier(p), disjoint);
      },
      [&] {
        return fmt::format("{} parts vanished, each lying inside earlier parts: {}; {}; to keep them, list them earlier in "
                           "--priority or use --merge all",
                           inside.size(), names(inside), disjoint);
      });
  // Kept, but mostly inside earlier parts: what is left is a sliver of the part.
  warn(
      mostly_inside,
      [&](const Part* p) {
        return fmt::format("part '{}' lies mostly inside the earlier part{} {}: it keeps {:.0f}% of its volume; {}", p->name,
                           p->cut_by.size() == 1 ? "" : "s", earlier(p),
                           100 * p->report["volume_kept_by_disjoint_cuts"].get<double>(), disjoint);
      },
      [&] {
        return fmt::format("{} parts lie mostly inside earlier parts and keep under half their volume: {}; {}",
                           mostly_inside.size(), names(mostly_inside, "each part's volume_kept_by_disjoint_cuts in the report"),
                           disjoint);
      });
}

/// The bounds of a part's curvature-limited sizing field.
struct SizingBounds {
  double tolerance = 0;  ///< allowed distance between the remesh and the surface
  double min_length = 0, max_length = 0;
};

/// Adaptive: --tolerance (default 0.1 voxel) within [--min-edge-length, --max-edge-length]. By
/// default: the uniform length, refined only where the surface curves too much for it (chord error
/// above 5% of the length, so the paper's RSD stays under 0.1, or above a quarter voxel, the
/// isosurface's own accuracy).
SizingBounds sizing_bounds(const Part& part, const ConvertOptions& options) {
  const double base = options.edge_length > 0 ? options.edge_length : default_edge_length(part);
  const double min_len = options.min_edge_length > 0 ? options.min_edge_length : part.voxel_size;
  SizingBounds b;
  b.max_length = options.adaptive ? (options.max_edge_length > 0 ? options.max_edge_length : 4.0 * base) : base;
  b.min_length = std::min(min_len, b.max_length);
  b.tolerance = options.adaptive ? (options.tolerance > 0 ? options.tolerance : 0.1 * part.voxel_size)
                                 : std::min(0.05 * base, 0.25 * part.voxel_size);
  return b;
}

/// A part's remeshing set-up: the options (sizing field and projection) and the lengths they use.
struct RemeshSetup {
  RemeshOptions options;
  double uniform_length = 0;  ///< the edge length before curvature and contact refinement
  double contact_length = 0;  ///< the edge length next to other parts
  bool curvature_limited = false;
};

/// The gap a part keeps from its neighbours: --clearance, by default one voxel of the part.
double part_clearance(const Part& part, const ConvertOptions& options) {
  return options.clearance >= 0 ? options.clearance : part.voxel_size;
}

/// The remeshing set-up of a part. \p scale multiplies the edge length everywhere, \p
/// contact_scale the edge length next to other parts. The functions refer to \p part and \p
/// options, which must outlive them.
RemeshSetup remesh_setup(Part& part, const ConvertOptions& options, double scale, double contact_scale) {
  const double uniform = scale * (options.edge_length > 0 ? options.edge_length : default_edge_length(part));
  // Sizing field (sizing_bounds): adaptive on request, by default curvature-limited; an explicit
  // --edge-length is taken as it is.
  const bool curvature_limited = options.adaptive || options.edge_length <= 0;
  if (curvature_limited && part.sizing.empty()) {
    const SizingBounds b = sizing_bounds(part, options);
    part.sizing = curvature_sizing(part.isosurface.points, part.isosurface.triangles, b.tolerance, b.min_length,
                                   b.max_length, options.gradation);
  }
  const TriangleBVH* iso = part.iso_tree.get();
  const TriangleBVH* source = part.source_tree.get();
  const Part* pp = &part;
  const ConvertOptions* op = &options;
  const double clearance = part_clearance(part, options);
  // Projection: onto the source where it is the surface the isosurface approximates, else onto
  // the isosurface. Trusted: within 2 voxels (marching cubes rounds sharp and thin features by up
  // to about one), facing the same way within 60 degrees (the source was oriented consistently,
  // so the far side of a thin sheet faces the other way), and not into the clearance of a
  // neighbouring part (next to a cut, the part's own source runs inside its neighbour).
  const double trust = 2.0 * part.voxel_size;
  auto project = [=](const Vec3& x) -> Vec3 {
    const Part& part = *pp;
    const TriangleBVH::Hit on_iso = iso->closest_point(x);
    if (!op->project_onto_source) return on_iso.point;
    const TriangleBVH::Hit on_source = source->closest_point(on_iso.point, trust);
    if (on_source.triangle == kNone) return on_iso.point;
    const Vec3 n_iso = triangle_normal(part.isosurface.points, part.isosurface.triangles[on_iso.triangle]);
    const double ni = n_iso.norm();
    if (ni == 0) return on_iso.point;
    auto cosine = [&](Index t) {
      const Vec3 n = triangle_normal(part.source.points, part.source.triangles[t]);
      const double ns = n.norm();
      return ns > 0 ? n_iso.dot(n) / (ni * ns) : -1.0;
    };
    Vec3 target = on_source.point;
    if (const double facing = cosine(on_source.triangle); facing < 0.5) {
      // The closest source triangle faces the other way: the far side of a thin sheet.
      if (facing < -0.5) return on_iso.point;
      // It faces sideways: a crease or a bump smaller than a voxel. Take the closest triangle
      // facing like the isosurface, if there is one nearly as close.
      thread_local std::vector<Index> near;
      near.clear();
      source->triangles_within(on_iso.point, std::min(trust, std::sqrt(on_source.squared_distance) + 0.5 * part.voxel_size), near);
      double best = std::numeric_limits<double>::infinity();
      for (Index t : near) {
        if (cosine(t) < 0.5) continue;
        const Triangle& c = part.source.triangles[t];
        const Vec3 q = closest_point_on_triangle(on_iso.point, part.source.points[c[0]], part.source.points[c[1]],
                                                 part.source.points[c[2]]);
        const double d = (q - on_iso.point).squaredNorm();
        if (d < best) best = d, target = q;
      }
      if (!std::isfinite(best)) return on_iso.point;
    }
    if (part.contact_tree && part.contact_tree->closest_point(target, clearance).triangle != kNone) return on_iso.point;
    return target;
  };
  const double contact_length = contact_scale * 2.0 * part.voxel_size;
  auto target_length = [=](const Vec3& x) -> double {
    const Part& part = *pp;
    double length = uniform;
    if (!part.sizing.empty()) {
      const TriangleBVH::Hit h = iso->closest_point(x);
      const Triangle& t = part.isosurface.triangles[h.triangle];
      length = scale * (h.barycentric[0] * part.sizing[t[0]] + h.barycentric[1] * part.sizing[t[1]] +
                        h.barycentric[2] * part.sizing[t[2]]);
    }
    if (part.contact_tree && contact_length < length) {
      // Fine next to a neighbour, growing with the gradation away from it.
      const double reach = (length - contact_length) / op->gradation + clearance;
      const TriangleBVH::Hit h = part.contact_tree->closest_point(x, reach);
      if (h.triangle != kNone)
        length = std::min(length, contact_length + op->gradation * std::max(0.0, std::sqrt(h.squared_distance) - clearance));
    }
    if (part.trouble_tree) {
      // Fine where an earlier remesh folded through itself (walls closer than the edge length),
      // growing with the gradation away from it.
      const double fine = part.voxel_size;
      if (fine < length) {
        const TriangleBVH::Hit h = part.trouble_tree->closest_point(x, (length - fine) / op->gradation);
        if (h.triangle != kNone) length = std::min(length, fine + op->gradation * std::sqrt(h.squared_distance));
      }
    }
    return length;
  };
  RemeshSetup setup;
  setup.options.iterations = options.remesh_iterations;
  setup.options.target_edge_length = target_length;
  setup.options.project = project;
  setup.uniform_length = uniform;
  setup.contact_length = contact_length;
  setup.curvature_limited = curvature_limited;
  return setup;
}

/// Mean edge length of triangle t of (points, triangles).
double mean_edge_length(const std::vector<Vec3>& P, const Triangle& t) {
  return ((P[t[0]] - P[t[1]]).norm() + (P[t[1]] - P[t[2]]).norm() + (P[t[2]] - P[t[0]]).norm()) / 3.0;
}

/// Where the remesh strays from the source between its vertices by more than the sizing
/// tolerance: curvature that the isosurface rounded off (so its sizing field cannot see it), or
/// a coarse faceted source. Only triangles whose corners lie on the source count (the others
/// approximate the isosurface: surface stage 1 created or moved).
struct OffSource {
  std::vector<double> wanted;  ///< per result triangle: its target length, 0 when within the tolerance
  std::size_t over = 0;        ///< triangles over the tolerance
  double largest = 0;          ///< the largest error (midpoints of the edges and centroid)
};

OffSource measure_off_source(const Part& part, const ConvertOptions& options) {
  const SizingBounds b = sizing_bounds(part, options);
  const TriangleBVH& source = *part.source_tree;
  const auto& pts = part.result.points;
  const auto& tris = part.result.triangles;
  const double on_source = 1e-3 * part.voxel_size;
  OffSource m;
  m.wanted.assign(tris.size(), 0.0);
  std::vector<double> errors(tris.size(), 0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, tris.size()), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t f = r.begin(); f < r.end(); ++f) {
      const Vec3 &a = pts[tris[f][0]], &b_ = pts[tris[f][1]], &c = pts[tris[f][2]];
      bool corners_on_source = true;
      for (const Vec3* x : {&a, &b_, &c}) corners_on_source = corners_on_source && source.closest_point(*x, on_source).triangle != kNone;
      if (!corners_on_source) continue;
      double error = 0;
      for (const Vec3& x : {Vec3((a + b_) / 2), Vec3((b_ + c) / 2), Vec3((c + a) / 2), Vec3((a + b_ + c) / 3)}) {
        const TriangleBVH::Hit h = source.closest_point(x, 4.0 * b.tolerance);
        error = std::max(error, h.triangle == kNone ? 4.0 * b.tolerance : std::sqrt(h.squared_distance));
      }
      errors[f] = error;
      if (error <= b.tolerance) continue;
      // By sqrt(tolerance / error), the chord error's dependence on the edge length; 3/4: the
      // remesh leaves edges up to 4/3 of their target.
      m.wanted[f] = std::max(0.5 * b.min_length, 0.75 * mean_edge_length(pts, tris[f]) * std::sqrt(b.tolerance / error));
    }
  });
  m.over = static_cast<std::size_t>(std::count_if(m.wanted.begin(), m.wanted.end(), [](double w) { return w > 0; }));
  m.largest = errors.empty() ? 0.0 : *std::max_element(errors.begin(), errors.end());
  return m;
}

/// Lowers the part's sizing field to the lengths \p wanted around part.result's triangles (0:
/// leave it), then limits it by the gradation again, so that the next remesh is finer there.
void lower_sizing(Part& part, const std::vector<double>& wanted, const ConvertOptions& options) {
  const auto& pts = part.result.points;
  const auto& tris = part.result.triangles;
  std::vector<Index> near;
  for (std::size_t f = 0; f < tris.size(); ++f) {
    if (wanted[f] == 0) continue;
    const Vec3 centre = (pts[tris[f][0]] + pts[tris[f][1]] + pts[tris[f][2]]) / 3.0;
    const double reach = std::max({(pts[tris[f][0]] - centre).norm(), (pts[tris[f][1]] - centre).norm(),
                                   (pts[tris[f][2]] - centre).norm()});
    near.clear();
    // Around the triangle's closest isosurface point: at a crease the isosurface runs up to a
    // voxel inside the source.
    part.iso_tree->triangles_within(part.iso_tree->closest_point(centre).point, reach, near);
    for (Index t : near)
      for (Index q : part.isosurface.triangles[t]) part.sizing[q] = std::min(part.sizing[q], wanted[f] / part.remesh_scale);
  }
  part.sizing = limit_gradation(part.isosurface.points, part.isosurface.triangles, std::move(part.sizing), options.gradation);
}

/// Remeshes the part's isosurface (see remesh_options for the scales), or with \p from_result
/// its last remesh (a refinement: it is already close to the new sizing, so half the iterations).
sdf::TriangleSoup remesh_part(Part& part, const ConvertOptions& options, double scale, double contact_scale,
                              bool from_result = false) {
  RemeshSetup setup = remesh_setup(part, options, scale, contact_scale);
  from_result = from_result && part.remeshed;
  if (from_result) setup.options.iterations = std::max(3, setup.options.iterations / 2);
  const TriangleSurface input = from_result ? TriangleSurface{part.result.points, part.result.triangles, {}} : TriangleSurface{part.isosurface.points, part.isosurface.triangles, {}};
  RemeshStats stats;
  TriangleSurface out;
  try {
    out = remesh(input, setup.options, &stats);
  } catch (const std::invalid_argument& e) {
    // The isosurface itself is not a manifold here: keep it, verification names the part.
    part.warnings.push_back(std::string("not remeshed: ") + e.what());
    part.remeshed = false;
    return part.isosurface;
  }
  part.remeshed = true;
  part.remesh_scale = scale;
  part.contact_scale = contact_scale;
  part.report["remesh"] = {{"target_edge_length", setup.uniform_length},
                           {"contact_edge_length", part.contact_tree ? nlohmann::json(setup.contact_length) : nlohmann::json(nullptr)},
                           {"adaptive", options.adaptive},
                           {"curvature_limited", setup.curvature_limited},
                           {"iterations", stats.iterations},
                           {"splits", stats.splits},
                           {"collapses", stats.collapses},
                           {"flips", stats.flips}};
  return {std::move(out.points), std::move(out.triangles)};
}

/// Verifies one part on its own (topology, self-intersections, quality, TetGen) into its report.
/// \return whether it is simulation ready by itself.
bool verify_part(Part& part, bool run_tetgen, double* tetgen_seconds) {
  SurfaceVerification v = verify_surface(part.result.points, part.result.triangles, run_tetgen);
  *tetgen_seconds += v.tetgen_seconds;
  part.report["quality"] = std::move(v.quality);
  part.report["verification"] = std::move(v.verification);
  part.failures = std::move(v.failures);
  return part.failures.empty();
}

/// A verified part's surface and the figures verify_part wrote for it, to take back a later
/// attempt that does not verify.
struct VerifiedPart {
  sdf::TriangleSoup result;
  nlohmann::json quality, verification;
};
VerifiedPart save_verified(Part& part) { return {part.result, part.report["quality"], part.report["verification"]}; }
void restore_verified(Part& part, VerifiedPart saved) {
  part.result = std::move(saved.result);
  part.report["quality"] = std::move(saved.quality);
  part.report["verification"] = std::move(saved.verification);
  part.failures.clear();
}

/// Texels per UV unit for a part: --texture-size when given, else the size of the diffuse texture
/// of the part's material when it can be read, else that of --texture, else 1024.
std::array<double, 2> texture_size(const Part& part, const ConvertOptions& options, const Mesh& source,
                                   const std::map<std::string, std::string>& textures) {
  if (options.texture_size > 0) return {options.texture_size, options.texture_size};
  if (part.material != kNone && part.material < source.material_names.size()) {
    const auto it = textures.find(source.material_names[part.material]);
    if (it != textures.end())
      if (const auto size = image_size(it->second)) return {double((*size)[0]), double((*size)[1])};
  }
  if (!options.texture.empty())
    if (const auto size = image_size(options.texture)) return {double((*size)[0]), double((*size)[1])};
  return {1024, 1024};
}

/// Appends to \p into the triangles of \p surface that intersect each other, each with its own
/// corners. \return the number of intersecting pairs.
std::size_t append_intersecting_triangles(const sdf::TriangleSoup& surface, sdf::TriangleSoup& into) {
  const auto pairs = intersecting_triangle_pairs(surface.points, surface.triangles);
  for (const auto& [a, b] : pairs)
    for (Index t : {a, b}) {
      const Index base = static_cast<Index>(into.points.size());
      for (Index q : surface.triangles[t]) into.points.push_back(surface.points[q]);
      into.triangles.push_back({base, base + 1, base + 2});
    }
  return pairs.size();
}

/// Remembers the triangles of \p part.result that intersect each other, so that the next remesh
/// is finer around them (see remesh_setup). \return the number of pairs.
std::size_t add_trouble(Part& part) {
  const std::size_t pairs = append_intersecting_triangles(part.result, part.trouble);
  if (pairs > 0) part.trouble_tree = std::make_unique<TriangleBVH>(part.trouble.points, part.trouble.triangles);
  return pairs;
}

/// The UV cut's remesh: \p cut remeshed with its seams hard at the part's sizing (half the
/// iterations for a \p refinement of a remeshed cut), projected as stage 1 projects, cut again
/// where the remesh added vertices, and verified into part.result; where a few triangles fold
/// through each other, remeshed again finer around them (two rounds at most), as stage 1 does,
/// and then, when the second cut's own moves may be why, cut again on the last remesh avoiding
/// them (TransferOptions::avoid_intersections; then *second_cut_careful is set).
/// \return whether the result, in *out, is simulation ready.
/// \throw std::invalid_argument when the remesher cannot take the surface
bool remesh_cut(Part& part, const uv::SourceAtlas& atlas, const uv::UVSurface& cut, const uv::TransferOptions& to,
                const uv::SliverOptions& so, const ConvertOptions& options, bool refinement, double* tetgen_seconds,
                uv::UVSurface* out, uv::SliverStats* slivers, bool* second_cut_careful = nullptr) {
  if (second_cut_careful) *second_cut_careful = false;
  for (int round = 0;; ++round) {
    RemeshOptions ro = remesh_setup(part, options, part.remesh_scale, part.contact_scale).options;
    ro.hard_edge_tolerance = 0.1 * part.voxel_size;
    if (refinement) ro.iterations = std::max(3, ro.iterations / 2);
    const TriangleSurface remeshed = remesh({cut.points, cut.triangles, cut.seam_edges}, ro);
    *out = uv::cut_along_seams(atlas, remeshed.points, remeshed.triangles, to);
    // The second cut's snaps and splits are not remeshed: its slivers are flipped and collapsed
    // away, unless that surface does not verify.
    uv::UVSurface uncleaned = *out;
    const uv::SliverStats stats = uv::remove_slivers(*out, so);
    if (slivers) *slivers = stats;
    part.result = {out->points, out->triangles};
    if (verify_part(part, options.run_tetgen, tetgen_seconds)) return true;
    if (stats.flips + stats.collapses + stats.seam_collapses + stats.moves > 0) {
      *out = std::move(uncleaned);
      if (slivers) *slivers = uv::SliverStats{};
      part.result = {out->points, out->triangles};
      part.failures.clear();
      if (verify_part(part, options.run_tetgen, tetgen_seconds)) return true;
    }
    if (round < 2 && add_trouble(part) > 0) continue;
    // Last resort before the whole cut is made again avoiding its intersections: the second cut
    // alone made so, on this remesh (its snaps where seams converge fold the small triangles of
    // the remesh through each other; sofa_man: 3 pairs left after every round).
    if (to.avoid_intersections || out->folding_snaps + out->intersecting_pairs == 0) return false;
    uv::TransferOptions careful = to;
    careful.avoid_intersections = true;
    *out = uv::cut_along_seams(atlas, remeshed.points, remeshed.triangles, careful);
    const uv::SliverStats careful_stats = uv::remove_slivers(*out, so);
    if (slivers) *slivers = careful_stats;
    part.result = {out->points, out->triangles};
    part.failures.clear();
    if (second_cut_careful) *second_cut_careful = true;
    return verify_part(part, options.run_tetgen, tetgen_seconds);
  }
}

/// A face whose UVs are off by more than this (texels) straddles a seam the cut missed.
constexpr double kStraddleTexels = 64;

/// Where a cut surface's UVs, linear inside each triangle, depart from the source's UV map by
/// more than options.uv_tolerance texels (a map that bends or grows denser within a triangle),
/// the sizing field is lowered by sqrt(tolerance / error) (the interpolation error grows with the
/// square of the length), the surface remeshed again with its seams hard and cut again: up to two
/// rounds, each kept only when it verifies, has 10% less area over the tolerance, no more area
/// of broken faces nor a larger share of them (not their number, which smaller triangles raise),
/// no more faces over 64 texels unless it halves that share, and stays within twice the
/// triangles. A round over that budget is tried once more with the lowering halved, then, still
/// over it, with only the broken faces' lengths lowered so (the faces the budget is best spent
/// on; that round is judged by 10% less area of broken faces and may take up to three times the
/// triangles). Faces off by more than 64 texels
/// straddle a seam the cut missed, which smaller triangles do not mend: they are left alone.
/// \pre part.result is s's surface, verified; part.sizing is not empty
/// \return the fidelity of s as it is on return (measured on the way), none when not refined.
std::optional<metrics::UVFidelity> refine_uv_cut(Part& part, const uv::SourceAtlas& atlas, uv::UVSurface& s,
                                                 const uv::TransferOptions& to, const uv::SliverOptions& so,
                                                 const metrics::UVFidelityOptions& fo, const ConvertOptions& options,
                                                 double* tetgen_seconds, nlohmann::json& report) {
  const double tolerance = options.uv_tolerance;
  if (!(tolerance > 0) || part.sizing.empty()) return std::nullopt;
  const double min_length = sizing_bounds(part, options).min_length;
  // A round on the broken faces only may take half as many again: its triangles go only where
  // the UVs are broken, a defect, where the others' go where they are merely off by more than
  // the tolerance (the spider's legs Bein2Re, Bein3Re, Bein3Li: 13%, 9%, 8.5% broken faces left
  // by broken-only rounds 3-17% over twice the triangles).
  const std::size_t budget = 2 * s.triangles.size(), broken_only_budget = 3 * s.triangles.size();
  // Per face the length it wants (0: within the tolerance); *over: the faces over the tolerance,
  // *area: their area.
  auto wanted_lengths = [&](const uv::UVSurface& surface, const metrics::UVFidelity& f, std::size_t* over, double* area) {
    std::vector<double> wanted(surface.triangles.size(), 0.0);
    *over = 0;
    *area = 0;
    for (std::size_t t = 0; t < surface.triangles.size(); ++t) {
      const float e = f.faces[t].max_error;
      if (!(e > tolerance)) continue;  // NaN: no UVs
      const Triangle& tri = surface.triangles[t];
      const auto& P = surface.points;
      ++*over;
      *area += 0.5 * (P[tri[1]] - P[tri[0]]).cross(P[tri[2]] - P[tri[0]]).norm();
      if (e > kStraddleTexels) continue;
      wanted[t] = std::max(0.5 * min_length, 0.75 * mean_edge_length(P, tri) * std::sqrt(tolerance / e));
    }
    return wanted;
  };
  // The area of the faces on the source's surface whose UVs are broken, short of straddling a
  // seam (over 64 texels: counted apart).
  auto broken_area = [&](const uv::UVSurface& surface, const metrics::UVFidelity& h) {
    double area = 0;
    for (std::size_t t = 0; t < surface.triangles.size(); ++t) {
      const float e = h.faces[t].max_error;
      if (surface.created[t] || !(e > fo.broken_texels) || e > kStraddleTexels) continue;
      area += 0.5 * triangle_normal(surface.points, surface.triangles[t]).norm();
    }
    return area;
  };
  metrics::UVFidelity f = metrics::measure_uv_fidelity(atlas, s, fo);
  std::size_t over = 0;
  double over_area = 0;
  std::vector<double> wanted = wanted_lengths(s, f, &over, &over_area);
  nlohmann::json r = {{"tolerance_texels", tolerance},
                      {"first_faces_over_tolerance", over},
                      {"first_max_texels", f.transferred.max},
                      {"first_broken_faces", f.transferred.broken_faces},
                      {"rounds_kept", 0}};
  int kept = 0;
  // How this round's lengths were brought back to fit the budget: 0 not, 1 moved halfway back,
  // 2 lowered on the broken faces only.
  int fitted = 0;
  for (int round = 0; round < 2 && std::any_of(wanted.begin(), wanted.end(), [](double w) { return w > 0; }); ++round) {
    const std::vector<double> sizing = part.sizing;
    const VerifiedPart verified = save_verified(part);  // s's surface
    auto take_back = [&] {  // the part as it was before this round: s, verified
      part.sizing = sizing;
      restore_verified(part, verified);
    };
    lower_sizing(part, wanted, options);
    std::string dropped;
    uv::UVSurface next;
    metrics::UVFidelity g;
    std::size_t next_over = 0;
    double next_area = 0;
    std::vector<double> next_wanted;
    try {
      const bool ready = remesh_cut(part, atlas, s, to, so, options, true, tetgen_seconds, &next, nullptr);
      if (next.triangles.size() > budget && fitted < 2) {
        // Over the budget: once more with every lowered length halfway (geometrically) back to
        // the triangle's own, then with the broken faces' lengths only.
        take_back();
        if (fitted == 0) {
          for (std::size_t t = 0; t < s.triangles.size(); ++t)
            if (wanted[t] > 0) wanted[t] = std::sqrt(wanted[t] * mean_edge_length(s.points, s.triangles[t]));
        } else {
          for (std::size_t t = 0; t < s.triangles.size(); ++t)
            if (!(f.faces[t].max_error > fo.broken_texels)) wanted[t] = 0.0;
        }
        ++fitted;
        --round;
        if (std::none_of(wanted.begin(), wanted.end(), [](double w) { return w > 0; })) {
          r["dropped"] = fmt::format("round {}: {} triangles, over the budget of {}, and no broken face to spend it on",
                                     round + 2, next.triangles.size(), budget);
          break;
        }
        continue;
      }
      const std::size_t round_budget = fitted == 2 ? broken_only_budget : budget;
      if (next.triangles.size() > round_budget) {
        dropped = fmt::format("{} triangles, over the budget of {}", next.triangles.size(), round_budget);
      } else {
        if (!ready) {
          dropped = "not simulation ready (" + part.failures.front() + ")";
        } else {
          g = metrics::measure_uv_fidelity(atlas, next, fo);
          next_wanted = wanted_lengths(next, g, &next_over, &next_area);
          // Broken faces are judged by their area and their share of the faces, not their
          // number, which smaller triangles raise where the damage shrinks. A round on the
          // broken faces only is judged by them. A round may add faces that straddle a seam
          // (over 64 texels, which smaller triangles do not mend) only when it halves the share
          // of broken faces.
          const double broken_before = broken_area(s, f), broken_after = broken_area(next, g);
          const bool gain = fitted == 2 ? broken_after <= 0.9 * broken_before : next_area <= 0.9 * over_area;
          auto straddling = [](const metrics::UVFidelity& h) {
            return std::count_if(h.faces.begin(), h.faces.end(), [](const auto& face) { return face.max_error > kStraddleTexels; });
          };
          const auto straddle_before = straddling(f), straddle_after = straddling(g);
          const bool halved = g.transferred.broken_percent() <= 0.5 * f.transferred.broken_percent();
          if (!gain || (straddle_after > straddle_before && !halved) || broken_after > broken_before ||
              g.transferred.broken_percent() > f.transferred.broken_percent())
            dropped = fmt::format("{:.1f}% of the area over the tolerance (was {:.1f}%), {:.2f}% broken (was {:.2f}%) "
                                  "over {:.3f}% of the area (was {:.3f}%), {} faces over 64 texels (was {})",
                                  100 * next_area / part.area, 100 * over_area / part.area,
                                  g.transferred.broken_percent(), f.transferred.broken_percent(),
                                  100 * broken_after / part.area, 100 * broken_before / part.area, straddle_after,
                                  straddle_before);
        }
      }
    } catch (const std::invalid_argument& e) {
      dropped = e.what();
    }
    if (!dropped.empty()) {
      take_back();
      r["dropped"] = fmt::format("round {}: {}", round + 1, dropped);
      break;
    }
    if (fitted == 1) r["softened_rounds"] = r.value("softened_rounds", 0) + 1;
    if (fitted == 2) r["broken_only_rounds"] = r.value("broken_only_rounds", 0) + 1;
    fitted = 0;
    s = std::move(next);
    f = std::move(g);
    over = next_over;
    over_area = next_area;
    wanted = std::move(next_wanted);
    r["rounds_kept"] = ++kept;
  }
  r["faces_over_tolerance"] = over;
  r["max_texels"] = f.transferred.max;
  r["broken_faces"] = f.transferred.broken_faces;
  report["refined_uv"] = std::move(r);
  return f;
}

/// The UVs of a cut surface where they still stray from the source's map by more than the
/// tolerance (after refine_uv_cut): bisections that leave the geometry as it is. Each triangle
/// over the tolerance has its longest-edge propagation path followed to a terminal edge (the
/// longest edge of both its triangles; Rivara 1997, "New longest-edge algorithms for the
/// refinement and/or improvement of unstructured triangulations"), which is split at its
/// midpoint; the new vertex takes its UV from each side's chart (the chart rule), or, on a
/// triangle without a source (created surface), halfway between the edge's ends. The surface's
/// planes do not change, so nor do its distance to the source, its intersections or its volume;
/// the smallest angle drops by at most half. What the remesh cannot mend this way: a triangle
/// across a sharp crease of the source (a coarse model's ridge) or across an edge where the
/// source's map bends has UVs that stray in proportion to its size, and halving it halves that.
/// Up to eight rounds, until no triangle is over the tolerance, the edges to split are shorter
/// than min_length, or a round cuts the area over the tolerance by under a fifth. Broken faces
/// (a seam the cut missed) are not split. A round whose halves come out broken (a new vertex took
/// a bad UV: the midpoint of a chord along a curved seam lies on the other chart's side) is done
/// again without those edges, once. The result is verified again, and dropped when it does not
/// verify or when split halves still come out broken (over 0.5% of their area). With
/// \p transferred_only, triangles on created surface are not split (the figures judge them apart),
/// and the result is dropped unless its transferred surface's largest error is smaller, with no
/// more faces broken, flipped or outside the density band.
/// \pre part.result is s's surface, verified; \p measured is s's fidelity
/// \return s's fidelity on return, or none when s is left as it was
std::optional<metrics::UVFidelity> bisect_uv_strays(Part& part, const uv::SourceAtlas& atlas, uv::UVSurface& s,
                                                    const metrics::UVFidelity& measured, const metrics::UVFidelityOptions& fo,
                                                    double tolerance, double min_length, const ConvertOptions& options,
                                                    double* tetgen_seconds, nlohmann::json& report, bool transferred_only = false) {
  if (!(tolerance > 0)) return std::nullopt;
  uv::UVSurface next = s;
  metrics::UVFidelity f = measured;
  std::size_t splits = 0;
  std::vector<char> split(s.triangles.size(), 0);  // per triangle: a half of a split one
  int rounds = 0;
  auto count_over = [&](const metrics::UVFidelity& g) {  // g measured on next
    std::size_t over = 0;
    for (std::size_t t = 0; t < g.faces.size(); ++t)
      over += g.faces[t].max_error > tolerance && !(transferred_only && next.created[t]);
    return over;
  };
  const std::size_t first_over = count_over(f);
  // The share of the surface's area the rounds work on: over the tolerance, not broken. Where a
  // round cannot cut it by a fifth, the error is not in the triangles' size (the frog's whole map
  // strays by a few texels from its source), and more rounds would only multiply the triangles.
  auto area_over = [&](const metrics::UVFidelity& g, const uv::UVSurface& u) {
    double over = 0, all = 0;
    for (std::size_t t = 0; t < u.triangles.size(); ++t) {
      const double area = triangle_normal(u.points, u.triangles[t]).norm();
      all += area;
      if (g.faces[t].max_error > tolerance && g.faces[t].max_error <= fo.broken_texels && !(transferred_only && u.created[t]))
        over += area;
    }
    return all > 0 ? over / all : 0.0;
  };
  const double first_area_over = area_over(f, next);
  double area_before = first_area_over;
  bool stalled = false;
  // Edges whose halves came out broken (a midpoint that took a bad UV): their round is done
  // again without them, once per round.
  std::set<std::pair<Index, Index>> refused;
  bool retried = false;
  for (; rounds < 8 && !stalled; ++rounds) {
    const uv::UVSurface round_start = next;
    const std::vector<char> split_at_start = split;
    const std::size_t splits_at_start = splits;
    auto& P = next.points;
    auto& T = next.triangles;
    const std::size_t nt = T.size();
    // Edge -> (triangle, corner of the edge's start) on both sides.
    std::map<std::pair<Index, Index>, std::array<std::pair<Index, int>, 2>> edges;
    auto key = [](Index a, Index b) { return std::make_pair(std::min(a, b), std::max(a, b)); };
    for (std::size_t t = 0; t < nt; ++t)
      for (int k = 0; k < 3; ++k) {
        auto& slot = edges.try_emplace(key(T[t][k], T[t][(k + 1) % 3]),
                                       std::array<std::pair<Index, int>, 2>{{{kNone, 0}, {kNone, 0}}}).first->second;
        slot[slot[0].first == kNone ? 0 : 1] = {static_cast<Index>(t), k};
      }
    auto longest = [&](Index t) {
      int best = 0;
      double len = -1;
      for (int k = 0; k < 3; ++k) {
        const double l = (P[T[t][k]] - P[T[t][(k + 1) % 3]]).squaredNorm();
        if (l > len) len = l, best = k;
      }
      return best;
    };
    // Broken faces (a seam the cut missed: smaller triangles do not mend them) are left alone.
    auto broken = [&](Index t) { return f.faces[t].max_error > fo.broken_texels; };
    std::vector<std::pair<float, Index>> over;
    for (std::size_t t = 0; t < nt; ++t)
      if (f.faces[t].max_error > tolerance && !broken(static_cast<Index>(t)) && !(transferred_only && next.created[t]))
        over.push_back({f.faces[t].max_error, static_cast<Index>(t)});
    if (over.empty()) break;
    std::sort(over.rbegin(), over.rend());  // the worst first
    std::vector<char> touched(nt, 0);
    std::vector<std::pair<Index, Index>> to_split;
    for (const auto& [error, start] : over) {
      Index t = start;
      for (int step = 0; step < 16; ++step) {
        const int k = longest(t);
        const Index a = T[t][k], b = T[t][(k + 1) % 3];
        const auto& sides = edges.at(key(a, b));
        const Index other = sides[0].first == t ? sides[1].first : sides[0].first;
        if (other == kNone) break;  // a border: the surfaces here are closed, so never
        if (longest(other) == (sides[0].first == t ? sides[1].second : sides[0].second)) {
          if (!touched[t] && !touched[other] && !broken(t) && !broken(other) && (P[a] - P[b]).norm() > min_length &&
              !refused.count(key(a, b))) {
            touched[t] = touched[other] = 1;
            to_split.push_back({a, b});
          }
          break;
        }
        t = other;
      }
    }
    if (to_split.empty()) break;
    // The splits made: each edge with the triangles of its halves.
    std::vector<std::pair<std::pair<Index, Index>, std::vector<Index>>> done;
    const std::vector<Vec3> normals = uv::vertex_normals(P, T);
    std::set<std::pair<Index, Index>> seams;
    for (const auto& e : next.seam_edges) seams.insert(key(e.first, e.second));
    // Whether the UV triangle (x, y, z) keeps the turn of \p old_uv and a density (UV area over
    // area) within [1/2, 2] of its host's: a midpoint whose closest source point lies across a
    // fold from the edge's ends would flip or squeeze a half.
    auto uv_ok = [&](const Vec3& x, const Vec3& y, const Vec3& z, const std::array<Vec2, 3>& uv, const std::array<Vec2, 3>& old_uv,
                     const Vec3& n) {
      const double turn = signed_area2(uv[0], uv[1], uv[2]), old_turn = signed_area2(old_uv[0], old_uv[1], old_uv[2]);
      if (turn == 0 || (turn > 0) != (old_turn > 0)) return false;
      const uv::Host h = atlas.locate((x + y + z) / 3.0, n);
      if (!atlas.has_uv(h.triangle)) return true;
      const Triangle& ht = atlas.triangles()[h.triangle];
      const auto& A = atlas.points();
      const double host_area2 = (A[ht[1]] - A[ht[0]]).cross(A[ht[2]] - A[ht[0]]).norm(), area2 = (y - x).cross(z - x).norm();
      if (!(host_area2 > 0) || !(area2 > 0)) return true;
      const double ratio = (std::abs(turn) / area2) / (std::abs(atlas.uv_area2(h.triangle)) / host_area2);
      return ratio >= 0.5 && ratio <= 2.0;
    };
    for (const auto& [a, b] : to_split) {
      const Index m = static_cast<Index>(P.size());
      const Vec3 mid = 0.5 * (P[a] + P[b]);
      const Vec3 n = (normals[a] + normals[b]).normalized();
      // Each side's halves, checked before anything changes.
      struct Half {
        Index t;
        Triangle first, second;
        std::array<Vec2, 3> first_uv, second_uv;
      };
      std::vector<Half> halves;
      bool ok = true;
      for (const auto& [t, k] : edges.at(key(a, b))) {
        // (x, y, z) with the edge x-y: (x, m, z) and (m, y, z).
        const Triangle old = T[t];
        const std::array<Vec2, 3> old_uv = next.uvs[t];
        Vec2 uv_m = 0.5 * (old_uv[k] + old_uv[(k + 1) % 3]);
        if (next.has_uv(t) && !next.created[t] && next.chart[t] != kNone)
          uv_m = atlas.uv_at(atlas.locate(mid, n, next.chart[t]));
        Triangle first = old, second = old;
        std::array<Vec2, 3> first_uv = old_uv, second_uv = old_uv;
        first[(k + 1) % 3] = m;
        first_uv[(k + 1) % 3] = uv_m;
        second[k] = m;
        second_uv[k] = uv_m;
        if (next.has_uv(t)) {
          auto at = [&](Index v) -> const Vec3& { return v == m ? mid : P[v]; };
          const Vec3 old_normal = triangle_normal(P, old).normalized();
          ok = ok && uv_ok(at(first[0]), at(first[1]), at(first[2]), first_uv, old_uv, old_normal) &&
               uv_ok(at(second[0]), at(second[1]), at(second[2]), second_uv, old_uv, old_normal);
        }
        halves.push_back({t, first, second, first_uv, second_uv});
      }
      if (!ok) continue;
      P.push_back(mid);
      std::vector<Index> made;
      for (const Half& h : halves) {
        made.push_back(h.t);
        made.push_back(static_cast<Index>(T.size()));
        split[h.t] = 1;
        split.push_back(1);
        T[h.t] = h.first;
        next.uvs[h.t] = h.first_uv;
        T.push_back(h.second);
        next.uvs.push_back(h.second_uv);
        next.chart.push_back(next.chart[h.t]);
        next.created.push_back(next.created[h.t]);
      }
      if (seams.count(key(a, b))) {
        seams.erase(key(a, b));
        seams.insert(key(a, m));
        seams.insert(key(m, b));
      }
      done.push_back({key(a, b), std::move(made)});
      ++splits;
    }
    next.seam_edges.assign(seams.begin(), seams.end());
    metrics::UVFidelity g = metrics::measure_uv_fidelity(atlas, next, fo);
    std::size_t newly_refused = 0;
    for (const auto& [edge, made] : done)
      if (std::any_of(made.begin(), made.end(), [&](Index t) { return g.faces[t].max_error > fo.broken_texels; }))
        newly_refused += refused.insert(edge).second;
    if (newly_refused > 0 && !retried) {
      next = round_start;
      split = split_at_start;
      splits = splits_at_start;
      retried = true;
      --rounds;
      continue;
    }
    retried = false;
    f = std::move(g);
    const double area_after = area_over(f, next);
    stalled = area_after > 0.8 * area_before;
    area_before = area_after;
  }
  const std::size_t last_over = count_over(f);
  nlohmann::json r = {{"tolerance_texels", tolerance}, {"rounds", rounds}, {"split_edges", splits},
                      {"first_faces_over_tolerance", first_over}, {"faces_over_tolerance", last_over},
                      {"first_area_percent_over_tolerance", 100 * first_area_over},
                      {"area_percent_over_tolerance", 100 * area_before},
                      {"first_max_texels", measured.transferred.max}, {"max_texels", f.transferred.max},
                      {"first_triangles", measured.faces.size()}};
  if (stalled) r["stopped"] = "a round cut the area over the tolerance by under a fifth";
  if (splits == 0) {
    report["bisected_uv"] = std::move(r);
    return std::nullopt;
  }
  VerifiedPart verified = save_verified(part);  // s's surface
  part.result = {next.points, next.triangles};
  // Only faces that were not broken are split: a half that is broken now took a bad UV at its
  // new vertex. (The other faces' figures move too, by their samples alone.)
  double split_area = 0, broken_split_area = 0;
  for (std::size_t t = 0; t < next.triangles.size(); ++t) {
    if (!split[t]) continue;
    const double area = triangle_normal(next.points, next.triangles[t]).norm();
    split_area += area;
    if (f.faces[t].max_error > fo.broken_texels) broken_split_area += area;
  }
  r["broken_split_area_percent"] = split_area > 0 ? 100 * broken_split_area / split_area : 0.0;
  // On the figures' own faces, the splits must lower the largest error and leave no more faces
  // broken, flipped or outside the density band (a midpoint across a thin strip of the source
  // takes UVs off both halves).
  const metrics::UVErrorSummary &was = measured.transferred, &now = f.transferred;
  const bool worse = transferred_only && (now.broken_faces > was.broken_faces || now.flipped_faces > was.flipped_faces ||
                                          now.density_outside > was.density_outside || !(now.max < was.max));
  // The cheap checks first: verifying runs TetGen.
  if (worse || broken_split_area > 0.005 * split_area || !verify_part(part, options.run_tetgen, tetgen_seconds)) {
    r["dropped"] = worse ? "more faces broken, flipped or outside the density band, or no smaller largest error"
                   : part.failures.empty() ? "broken halves" : "not simulation ready (" + part.failures.front() + ")";
    restore_verified(part, std::move(verified));
    report["bisected_uv"] = std::move(r);
    return std::nullopt;
  }
  report["bisected_uv"] = std::move(r);
  s = std::move(next);
  return f;
}

/// Gives the part \p surface's triangles and verifies it; where it does not verify, the part is
/// as it was again (surface and verification) and \p record["dropped"] says why.
/// \return whether it verified
bool adopt_if_verified(Part& part, const uv::UVSurface& surface, const ConvertOptions& options, double* tetgen_seconds,
                       nlohmann::json& record) {
  VerifiedPart verified = save_verified(part);
  part.result = {surface.points, surface.triangles};
  if (verify_part(part, options.run_tetgen, tetgen_seconds)) return true;
  record["dropped"] = "not simulation ready (" + part.failures.front() + ")";
  restore_verified(part, std::move(verified));
  return false;
}

/// The faces of a cut surface that reach off their chart at one corner (the broken ones and all
/// at seam points), cut along the seam they cross (uv::split_off_chart_corners), in up to four
/// rounds, each made again without the changes that leave more faces broken or flipped than
/// they replace, and kept when no more UV triangles flip and fewer faces are broken in all (or
/// as many, none of its changes leaving more, and a smaller largest error); kept when the
/// surface still verifies (its positions do not change; its triangles do).
/// \pre part.result is s's surface, verified; \p measured is s's fidelity
/// \return s's fidelity on return, or none when s is left as it was
std::optional<metrics::UVFidelity> split_off_chart_faces(Part& part, const uv::SourceAtlas& atlas, uv::UVSurface& s,
                                                         const metrics::UVFidelity& measured,
                                                         const metrics::UVFidelityOptions& fo, double voxel,
                                                         const ConvertOptions& options, double* tetgen_seconds,
                                                         nlohmann::json& report) {
  const auto t0 = Clock::now();
  uv::OffChartOptions oo;
  oo.tolerance = 0.15 * voxel;
  oo.stray_distance = 0.3 * voxel;
  // Rounds: a face next to one split in a round waits for the next; kept while they mend.
  uv::UVSurface next = s;
  metrics::UVFidelity g = measured;
  std::size_t candidates = 0, split = 0, relabelled = 0;
  int rounds = 0;
  for (; rounds < 4; ++rounds) {
    // The broken faces, and every face at a seam point: the figures sample a face at a few
    // points, which can miss the corner of it that strays.
    std::vector<char> on_seam(next.points.size(), 0);
    for (const auto& [a, b] : next.seam_edges) on_seam[a] = on_seam[b] = 1;
    std::vector<char> candidate(next.triangles.size(), 0);
    std::size_t count = 0;
    for (std::size_t t = 0; t < next.triangles.size(); ++t) {
      const Triangle& f = next.triangles[t];
      const bool broken = g.faces[t].max_error > fo.broken_texels;
      candidate[t] = next.created[t] ? 0 : broken ? uv::kBrokenCandidate : (on_seam[f[0]] || on_seam[f[1]] || on_seam[f[2]]);
      count += candidate[t] != 0;
    }
    if (rounds == 0) candidates = count;
    if (count == 0) break;
    // A change that leaves more of its faces broken or flipped than the faces it replaced is
    // left out and the round made again without it (three times at most): a split can bring
    // to light a stray corner of the face across it, which the next round mends.
    uv::UVSurface trial;
    uv::OffChartResult done;
    metrics::UVFidelity h;
    bool clean = false;
    bool changed = false;
    for (int attempt = 0; attempt < 4 && !clean; ++attempt) {
      trial = next;
      done = uv::split_off_chart_corners(atlas, trial, candidate, oo);
      changed = done.faces + done.relabelled > 0;
      if (!changed) break;
      h = metrics::measure_uv_fidelity(atlas, trial, fo);
      clean = true;
      // Per change: its faces broken or flipped before (the faces it replaced) and after.
      std::map<Index, std::pair<int, int>> tally;
      for (std::size_t t = 0; t < trial.triangles.size(); ++t) {
        const Index from = done.origin[t];
        if (from == kNone) continue;
        auto bad = [&](const metrics::FaceFidelity& x) { return x.max_error > fo.broken_texels || x.flipped; };
        tally[from].second += bad(h.faces[t]);
        if (t < next.triangles.size()) tally[from].first += bad(g.faces[t]);
      }
      for (const auto& [from, counts] : tally)
        if (counts.second > counts.first && candidate[from]) {
          candidate[from] = 0;
          clean = false;
        }
    }
    // Kept with fewer broken faces in all, or as many, clean and a smaller largest error.
    const bool fewer = h.transferred.broken_faces < g.transferred.broken_faces;
    if (!changed || h.transferred.flipped_faces > g.transferred.flipped_faces ||
        !(fewer || (h.transferred.broken_faces == g.transferred.broken_faces && clean && h.transferred.max < g.transferred.max)))
      break;
    next = std::move(trial);
    g = std::move(h);
    split += done.faces;
    relabelled += done.relabelled;
  }
  if (candidates == 0) return std::nullopt;
  nlohmann::json r = {{"candidates", candidates}, {"rounds_kept", rounds}, {"split_faces", split}, {"relabelled_faces", relabelled},
                      {"broken_faces", {{"before", measured.transferred.broken_faces}, {"after", g.transferred.broken_faces}}},
                      {"max_texels", {{"before", measured.transferred.max}, {"after", g.transferred.max}}},
                      {"seconds", seconds_since(t0)}};
  if (rounds == 0) {
    report["off_chart"] = std::move(r);
    return std::nullopt;
  }
  if (!adopt_if_verified(part, next, options, tetgen_seconds, r)) {
    report["off_chart"] = std::move(r);
    return std::nullopt;
  }
  report["off_chart"] = std::move(r);
  s = std::move(next);
  return g;
}

/// Surface farther than this many voxels from the source is created (TransferOptions::created_distance).
constexpr double kCreatedDistanceVoxels = 2.0;

/// The broken faces the earlier steps left (where three or more charts meet under one face; over
/// the rim of a part thinner than a voxel), each tiled by its closest points or the source
/// triangles under it (uv::recut_faces), worst first, in up to three rounds: a face any of whose
/// pieces comes out broken or flipped is tried again by its closest points, then goes back, and
/// the round is made again without it (up to six tries, the last three only with the faces the
/// try before re-cut cleanly). Kept when fewer faces are broken in all (or as many with a
/// smaller largest error), no more flipped, and the surface still verifies (positions do not
/// change; triangles do). The report's after-figures are the tried ones; "kept" says which.
/// With \p over_texels > 0 the faces over it are re-cut instead, a piece over it counting as
/// broken, and the result is kept only with no more faces outside the density band too.
/// \pre part.result is s's surface, verified; \p measured is s's fidelity
/// \return s's fidelity on return, or none when s is left as it was
std::optional<metrics::UVFidelity> recut_broken_faces(Part& part, const uv::SourceAtlas& atlas, uv::UVSurface& s,
                                                      const metrics::UVFidelity& measured,
                                                      const metrics::UVFidelityOptions& fo, double voxel,
                                                      const ConvertOptions& options, double* tetgen_seconds,
                                                      nlohmann::json& report, double over_texels = 0) {
  // The faces re-cut: the broken ones, or with over_texels those over it (none broken then).
  const bool broken_only = !(over_texels > 0);
  if (broken_only) over_texels = fo.broken_texels;
  if (!(measured.transferred.max > over_texels) || measured.faces.size() != s.triangles.size()) {
    report["recut"] = {{"kept", false},
                       {"skipped", measured.faces.size() != s.triangles.size() ? "figures not of this surface"
                                   : broken_only                                  ? "no face broken"
                                                                                  : fmt::format("no face over {:g} texels", over_texels)},
                       {"max_texels", {{"before", measured.transferred.max}, {"after", measured.transferred.max}}}};
    return std::nullopt;
  }
  const auto t0 = Clock::now();
  uv::RecutOptions ro;
  // A face over a crease the level set rounded lies up to about a voxel off the source faces
  // under it, turned from them by up to half the crease's angle.
  ro.tolerance = voxel;
  ro.max_turn_degrees = 80;
  // Slivers sharper than 1.5 degrees made by closest points: worse elements than a few broken texels.
  ro.min_angle_degrees = 1.5;
  // A face across a hole's rim: its part past the rim is created surface, as the figures count it.
  ro.rim_reach = uv::kRimReach * kCreatedDistanceVoxels * voxel;
  uv::UVSurface next = s;
  metrics::UVFidelity g = measured;
  std::size_t recut = 0, neighbours = 0, refused = 0, relabelled = 0, given_back = 0, closest_point = 0, past_rim = 0;
  std::array<std::size_t, 5> refused_why{};  // no source, uncovered, untiled, slivers, open edge
  double smallest_angle = 180;
  auto bad = [&](const metrics::FaceFidelity& x) { return x.max_error > over_texels || x.flipped; };
  int rounds = 0;
  for (; rounds < 3; ++rounds) {
    std::vector<Index> candidates;
    for (Index t = 0; t < next.triangles.size(); ++t)
      if (!next.created[t] && g.faces[t].max_error > over_texels) candidates.push_back(t);
    std::sort(candidates.begin(), candidates.end(),
              [&](Index a, Index b) { return g.faces[a].max_error > g.faces[b].max_error; });
    uv::UVSurface trial;
    uv::RecutResult done;
    metrics::UVFidelity h;
    bool clean = false;
    std::vector<Index> closest_first;  // faces whose projected pieces came out broken or flipped (sorted)
    for (int attempt = 0; attempt < 6 && !clean && !candidates.empty(); ++attempt) {
      trial = next;
      done = uv::recut_faces(atlas, trial, candidates, ro, closest_first);
      if (attempt == 0) {  // the faces the source under them does not tile
        refused += done.refused;
        refused_why[0] += done.refused_no_source;
        refused_why[1] += done.refused_uncovered;
        refused_why[2] += done.refused_untiled;
        refused_why[3] += done.refused_slivers;
        refused_why[4] += done.refused_open_edge;
      }
      if (done.faces + done.relabelled == 0) break;
      h = metrics::measure_uv_fidelity(atlas, trial, fo);
      // A re-cut stays when none of its pieces is broken or flipped. The faces split across its
      // edges keep their UVs: an error the figures now find in a part of one was there before
      // (the next round re-cuts it).
      std::set<Index> failed;
      for (std::size_t t = 0; t < trial.triangles.size(); ++t)
        if (done.origin[t] != kNone && !done.split_across[t] && !trial.created[t] && bad(h.faces[t]))
          failed.insert(done.origin[t]);
      clean = failed.empty();
      for (const Index from : failed) {
        // Tried again by its closest points, then given back.
        if (!std::binary_search(closest_first.begin(), closest_first.end(), from)) {
          closest_first.insert(std::upper_bound(closest_first.begin(), closest_first.end(), from), from);
          continue;
        }
        candidates.erase(std::remove(candidates.begin(), candidates.end(), from), candidates.end());
        ++given_back;
      }
      // From the fourth try on, only the faces this one re-cut cleanly go on (a face refused, or
      // passed over next to one re-cut, waits for the next round), so that a try is clean.
      if (!clean && attempt >= 2) {
        std::set<Index> cut_cleanly;
        for (std::size_t t = 0; t < trial.triangles.size(); ++t)
          if (done.origin[t] != kNone && !failed.count(done.origin[t])) cut_cleanly.insert(done.origin[t]);
        candidates.erase(std::remove_if(candidates.begin(), candidates.end(), [&](Index c) { return !cut_cleanly.count(c); }),
                         candidates.end());
      }
    }
    if (!clean || h.transferred.flipped_faces > g.transferred.flipped_faces) break;
    std::vector<Triangle> made;
    for (std::size_t t = 0; t < trial.triangles.size(); ++t)
      if (done.origin[t] != kNone) made.push_back(trial.triangles[t]);
    smallest_angle = std::min(smallest_angle, metrics::triangle_quality(trial.points, made).min_angle_degrees);
    next = std::move(trial);
    g = std::move(h);
    recut += done.faces;
    neighbours += done.neighbours;
    relabelled += done.relabelled;
    closest_point += done.closest_point;
    past_rim += done.past_rim;
  }
  // Kept with fewer broken faces in all, or as many and a smaller largest error (and, for faces
  // over over_texels, no more outside the density band).
  if (!(g.transferred.broken_faces < measured.transferred.broken_faces ||
        (g.transferred.broken_faces == measured.transferred.broken_faces && g.transferred.max < measured.transferred.max)) ||
      (!broken_only && g.transferred.density_outside > measured.transferred.density_outside))
    rounds = 0;
  nlohmann::json r = {{"kept", rounds > 0},
                      {"recut_faces", recut},
                      {"split_neighbours", neighbours},
                      {"relabelled_faces", relabelled},
                      {"by_closest_points", closest_point},
                      {"past_rim", past_rim},
                      {"refused_faces", refused},
                      {"refused_why",
                       {{"no_source", refused_why[0]},
                        {"uncovered", refused_why[1]},
                        {"untiled", refused_why[2]},
                        {"slivers", refused_why[3]},
                        {"open_edge", refused_why[4]}}},
                      {"given_back", given_back},
                      {"rounds_kept", rounds},
                      {"broken_faces", {{"before", measured.transferred.broken_faces}, {"after", g.transferred.broken_faces}}},
                      {"max_texels", {{"before", measured.transferred.max}, {"after", g.transferred.max}}}};
  if (rounds > 0) r["smallest_angle_degrees"] = smallest_angle;
  r["seconds"] = seconds_since(t0);
  if (rounds == 0) {
    report["recut"] = std::move(r);
    return std::nullopt;
  }
  if (!adopt_if_verified(part, next, options, tetgen_seconds, r)) {
    r["kept"] = false;
    report["recut"] = std::move(r);
    return std::nullopt;
  }
  report["recut"] = std::move(r);
  s = std::move(next);
  return g;
}

/// Measures \p next (s with the UVs of the faces \p changed changed) and gives back their UVs of
/// \p s to the changed faces that \p worse finds worse by their figures; a second round
/// measures again after the first gave any back. Removes the faces given back from \p changed.
/// \return next's fidelity (when \p changed ends empty, possibly not measured: unused then)
metrics::UVFidelity give_back_worse_faces(const uv::SourceAtlas& atlas, const uv::UVSurface& s, uv::UVSurface& next,
                                          std::vector<Index>& changed, const metrics::UVFidelityOptions& fo,
                                          const std::function<bool(Index, const metrics::FaceFidelity&)>& worse) {
  metrics::UVFidelity g;
  for (int round = 0; round < 2 && !changed.empty(); ++round) {
    g = metrics::measure_uv_fidelity(atlas, next, fo);
    const std::size_t tried = changed.size();
    changed.erase(std::remove_if(changed.begin(), changed.end(),
                                 [&](Index t) {
                                   if (!worse(t, g.faces[t])) return false;
                                   next.uvs[t] = s.uvs[t];
                                   return true;
                                 }),
                  changed.end());
    if (changed.size() == tried) break;
    if (round == 1 && !changed.empty()) g = metrics::measure_uv_fidelity(atlas, next, fo);
  }
  return g;
}

/// The faces of a surface whose UV triangles the figures found flipped against the source face
/// they were judged against (not finer than a texel, not created surface) take that face's map,
/// or a neighbouring one's of its chart (uv::take_source_face_maps), where it moves no corner by
/// more than half the broken-face threshold, as the transfer's own flip repair; a face that
/// comes out still flipped or newly broken goes back. Kept when fewer faces are flipped, none
/// more is broken and the largest error does not grow. UVs only: the positions, hence the
/// verification, do not change.
/// \pre \p measured is s's fidelity
/// \return s's fidelity on return, or none when s is left as it was
std::optional<metrics::UVFidelity> mend_flipped_faces(const uv::SourceAtlas& atlas, uv::UVSurface& s,
                                                      const metrics::UVFidelity& measured,
                                                      const metrics::UVFidelityOptions& fo, nlohmann::json& report) {
  if (measured.transferred.flipped_faces == 0 || measured.faces.size() != s.triangles.size()) return std::nullopt;
  const auto t0 = Clock::now();
  std::vector<std::pair<Index, Index>> flipped;
  for (std::size_t t = 0; t < s.triangles.size(); ++t)
    if (measured.faces[t].flipped && !s.created[t] && measured.faces[t].judged_against != kNone)
      flipped.emplace_back(static_cast<Index>(t), measured.faces[t].judged_against);
  const double max_move = 0.5 * fo.broken_texels / std::max(fo.texture_width, fo.texture_height);
  uv::UVSurface next = s;
  std::vector<Index> changed = uv::take_source_face_maps(atlas, next, flipped, max_move);
  nlohmann::json r = {{"candidates", flipped.size()}, {"flipped_faces", {{"before", measured.transferred.flipped_faces}}}};
  // Still flipped, or newly broken: back.
  const metrics::UVFidelity g =
      give_back_worse_faces(atlas, s, next, changed, fo, [&](Index t, const metrics::FaceFidelity& now) {
        return now.flipped || (now.max_error > fo.broken_texels && !(measured.faces[t].max_error > fo.broken_texels));
      });
  r["mended_faces"] = changed.size();
  const bool kept = !changed.empty() && g.transferred.flipped_faces < measured.transferred.flipped_faces &&
                    g.transferred.broken_faces <= measured.transferred.broken_faces &&
                    g.transferred.max <= measured.transferred.max;
  if (kept) r["flipped_faces"]["after"] = g.transferred.flipped_faces;
  r["kept"] = kept;
  r["seconds"] = seconds_since(t0);
  report["flips"] = std::move(r);
  if (!kept) return std::nullopt;
  s = std::move(next);
  return g;
}

/// The largest error (texels, as the figures count it: metrics::sample_error) of face t of \p s,
/// were its corners to take \p uvs, at the points of a barycentric grid of fifths over it (its
/// corners left out: on seams they match either side; the figures' random samples reach near
/// the corners too). Samples without source UVs do not count.
double grid_error(const uv::SourceAtlas& atlas, const uv::UVSurface& s, Index t, const std::array<Vec2, 3>& uvs,
                  const metrics::UVFidelityOptions& fo) {
  const Triangle& tri = s.triangles[t];
  const Vec3 &a = s.points[tri[0]], &b = s.points[tri[1]], &c = s.points[tri[2]];
  const Vec3 n = (b - a).cross(c - a).normalized();
  double worst = 0;
  constexpr int kParts = 5;
  for (int i = 0; i <= kParts; ++i)
    for (int k = 0; i + k <= kParts; ++k) {
      const double x = double(i) / kParts, y = double(k) / kParts, z = 1 - x - y;
      if (x == 1 || y == 1 || z >= 1 - 1e-12) continue;
      const Vec2 uv = x * uvs[0] + y * uvs[1] + z * uvs[2];
      const double e = metrics::sample_error(atlas, x * a + y * b + z * c, n, uv, fo);
      if (std::isfinite(e)) worst = std::max(worst, e);
    }
  return worst;
}

/// The broken and flipped faces of a surface (on the surface the source has) that one source
/// face's map serves better (uv::take_best_source_face_maps, judged by the figures' own sample
/// error over a grid on the face, grid_error). Broken: faces spanning a jump of the
/// closest-point map inside one chart that the cut did not split (the rim of a part thinner than
/// a voxel, whose corners project onto opposite sides); a map that comes out newly flipped, or no
/// better at the figures' samples, goes back. Flipped (against the source face the figures
/// judged them by; small faces over a closed gap or a fold, whose corners' closest points crossed
/// over): a map that turns them the way that face does, kept where it comes out unflipped and
/// its error is no larger than before or than half the broken-face threshold. Outside the
/// density band (judged, not finer than a texel: mostly faces over the rim of a sheet folded
/// back on itself that stage 1 rounded, whose corners' closest points all lie on the fold line,
/// so that their UV triangles collapse to a line and the texture streaks over them): a map that
/// brings their density into the band, or nearer to it, turning them the same way and with an
/// error no larger than before or than half the broken-face threshold (nor than the largest
/// error of the surface). Kept when no more faces are broken or flipped and fewer are, or fewer
/// are outside the density band (or as many and the largest error smaller). UVs only: the
/// positions, hence the verification, do not change.
/// \pre \p measured is s's fidelity
/// \return s's fidelity on return, or none when s is left as it was
std::optional<metrics::UVFidelity> map_faces_by_one_source_face(const uv::SourceAtlas& atlas, uv::UVSurface& s,
                                                                const metrics::UVFidelity& measured,
                                                                const metrics::UVFidelityOptions& fo, nlohmann::json& report) {
  const auto& before = measured.transferred;
  if (before.broken_faces + before.flipped_faces + before.density_outside == 0 || measured.faces.size() != s.triangles.size())
    return std::nullopt;
  const auto t0 = Clock::now();
  const double flip_bound = 0.5 * fo.broken_texels;
  // How far a density ratio lies outside the band, in |log ratio| beyond the limit (0: inside).
  const auto beyond_band = [&](double ratio) { return std::max(0.0, std::abs(std::log(ratio)) - std::log(fo.density_limit)); };
  std::vector<Index> faces;
  enum Class : char { kBroken, kFlipped, kDensity };
  std::vector<char> why(s.triangles.size(), kBroken);  // flipped: judged by its turn too; density: by its ratio
  std::size_t broken = 0, flipped = 0, density = 0;
  const double texels2 = 0.5 * fo.texture_width * fo.texture_height;  // per unit of signed_area2
  for (std::size_t t = 0; t < s.triangles.size(); ++t) {
    if (s.created[t] || !s.has_uv(t)) continue;
    const metrics::FaceFidelity& f = measured.faces[t];
    const double uv_area2 = std::abs(signed_area2(s.uvs[t][0], s.uvs[t][1], s.uvs[t][2]));
    if (f.max_error > fo.broken_texels) {
      faces.push_back(static_cast<Index>(t));
      ++broken;
    } else if (f.flipped && f.judged_against != kNone) {
      faces.push_back(static_cast<Index>(t));
      why[t] = kFlipped;
      ++flipped;
    } else if (!f.flipped && std::isfinite(f.density_ratio) && beyond_band(f.density_ratio) > 0 && uv_area2 > 0 &&
               // judged (as the figures judge it): the face or its expected UV area a texel or more
               std::max(uv_area2, uv_area2 / f.density_ratio) * texels2 >= fo.density_min_texels2) {
      faces.push_back(static_cast<Index>(t));
      why[t] = kDensity;
      ++density;
    }
  }
  // A density face's error may grow to half the broken-face threshold, never beyond the surface's largest.
  const auto density_error_bound = [&](Index t) {
    return std::max<double>(measured.faces[t].max_error, std::min(flip_bound, before.max));
  };
  const uv::FaceUVError error = [&](Index t, const std::array<Vec2, 3>& uvs) {
    const double e = grid_error(atlas, s, t, uvs, fo);
    if (why[t] == kBroken) return e;
    if (why[t] == kDensity) {
      const double was = signed_area2(s.uvs[t][0], s.uvs[t][1], s.uvs[t][2]), now = signed_area2(uvs[0], uvs[1], uvs[2]);
      if (uvs != s.uvs[t] && ((now > 0) != (was > 0) || e > density_error_bound(t))) return std::numeric_limits<double>::infinity();
      // The band first (its host's density and its area are the same whichever map it takes), then the error.
      return 1000 * beyond_band(measured.faces[t].density_ratio * std::abs(now / was)) + e;
    }
    // Turned against the judged source face as seen from the face (reversed over its back).
    const Index h = measured.faces[t].judged_against;
    const Triangle& f = s.triangles[t];
    const Vec3 n = (s.points[f[1]] - s.points[f[0]]).cross(s.points[f[2]] - s.points[f[0]]);
    const bool expected = (atlas.uv_area2(h) > 0) == (atlas.normal(h).dot(n) > 0);
    return (signed_area2(uvs[0], uvs[1], uvs[2]) > 0) == expected ? e : std::numeric_limits<double>::infinity();
  };
  uv::UVSurface next = s;
  std::vector<Index> changed = uv::take_best_source_face_maps(atlas, next, faces, error);
  nlohmann::json r = {{"candidates", {{"broken", broken}, {"flipped", flipped}, {"density", density}}},
                      {"broken_faces", {{"before", before.broken_faces}}},
                      {"flipped_faces", {{"before", before.flipped_faces}}}};
  const metrics::UVFidelity g =
      give_back_worse_faces(atlas, s, next, changed, fo, [&](Index t, const metrics::FaceFidelity& now) {
        const metrics::FaceFidelity& was = measured.faces[t];
        switch (why[t]) {
          case kFlipped: return now.flipped || now.max_error > std::max<double>(was.max_error, flip_bound);
          case kDensity:
            return now.flipped || now.max_error > density_error_bound(t) || !(now.max_error <= fo.broken_texels) ||
                   !(beyond_band(now.density_ratio) < beyond_band(was.density_ratio));
          default: return (now.flipped && !was.flipped) || !(now.max_error < was.max_error);
        }
      });
  r["mapped_faces"] = changed.size();
  const auto& after = g.transferred;
  const bool kept = !changed.empty() && after.broken_faces <= before.broken_faces && after.flipped_faces <= before.flipped_faces &&
                    (after.broken_faces < before.broken_faces || after.flipped_faces < before.flipped_faces ||
                     after.density_outside < before.density_outside || after.max < before.max);
  if (!changed.empty()) {
    r["broken_faces"]["after"] = after.broken_faces;
    r["flipped_faces"]["after"] = after.flipped_faces;
    r["max_texels"] = {{"before", before.max}, {"after", after.max}};
    r["density_outside"] = {{"before", before.density_outside}, {"after", after.density_outside}};
  }
  r["kept"] = kept;
  r["seconds"] = seconds_since(t0);
  report["one_source_face"] = std::move(r);
  if (!kept) return std::nullopt;
  next.seam_edges = uv::seam_edges_of(next);
  s = std::move(next);
  return g;
}

/// bisect_uv_strays works down to this fraction of --uv-tolerance (the remesh's refinement, to
/// all of it).
constexpr double kBisectTolerance = 0.5;
/// The largest UV error (texels) a transferred face may keep: the last bisection splits the faces
/// over it.
constexpr double kLargestErrorTexels = 2.0;

/// The creases and kinks of the source that the cut of \p part cuts like seams (uv::BendCuts).
uv::BendCuts bend_cuts(const Part& part, const ConvertOptions& options, std::array<double, 2> texels) {
  uv::BendCuts bends;
  bends.min_texels = options.uv_bend_texels;
  bends.voxel = part.voxel_size;
  // Only creases longer than two output edges: an output with triangles as large as the
  // source's crosses creases whichever way it is cut (on spot a cut at 4 texels changes the
  // largest error 1.8 -> 2.4 texels for nothing); the prisms of a coarse model are what it mends.
  const auto remesh = part.report.find("remesh");
  if (remesh != part.report.end() && remesh->contains("target_edge_length") && (*remesh)["target_edge_length"].is_number())
    bends.min_length = 2 * (*remesh)["target_edge_length"].get<double>();
  bends.texture_width = texels[0];
  bends.texture_height = texels[1];
  bends.edge_length = bends.min_length / 2;
  bends.kink_texels = options.uv_source_kink_texels;
  return bends;
}

/// Stage 2 for one part with the given source atlas cuts: UVs onto part.result by the chosen
/// mode. The cut mode changes the surface (cut, then remeshed with the cuts hard) and verifies
/// it again; when that result is not simulation ready it falls back to the unremeshed cut, then
/// to island labelling on the stage 1 surface, with a warning.
void transfer_part_uvs(Part& part, uv::TransferMode mode, const Mesh& tri, const ConvertOptions& options,
                       std::array<double, 2> texels, double* tetgen_seconds, const uv::BendCuts& bends) {
  const auto t0 = Clock::now();
  uv::SourceAtlas atlas(tri, part.source_parts, bends);
  nlohmann::json& j = part.report["uv"];
  j = {{"mode", uv::to_string(mode)},
       {"source_islands", atlas.num_islands()},
       {"source_sheets", atlas.num_charts()},
       {"source_seam_edges", atlas.seam_edges()},
       {"source_slit_edges", atlas.slit_edges()},
       {"source_bend_edges", atlas.bend_edges()},
       {"source_kink_edges", atlas.kink_edges()},
       {"slit_extension_edges", atlas.extension_edges()},
       {"unseparated_slit_edges", atlas.unseparated_slit_edges()},
       {"source_junctions", atlas.num_junctions()}};
  if (atlas.num_charts() == 0) {
    j["skipped"] = "the source part has no UVs";
    return;
  }
  const double voxel = part.voxel_size;
  atlas.restrict_hosts(part.result.points, part.result.triangles, 2.0 * voxel);
  j["host_triangles"] = atlas.num_hosts();
  j["source_triangles"] = atlas.size();
  uv::TransferOptions to;
  to.snap_ratio = options.snap_ratio;
  to.created_distance = kCreatedDistanceVoxels * voxel;
  to.min_edge_length = 0.02 * voxel;
  // Slits the sheets could not separate: a triangle whose corners disagree with one host's map by
  // more than 8 texels straddles one.
  to.slit_jump = atlas.unseparated_slit_edges() > 0 ? 8.0 / std::max(texels[0], texels[1]) : 0.0;
  // A UV triangle turned against its host (a sliver beside a seam) takes the host's map when
  // that moves no corner by more than half the broken-face threshold.
  to.flip_repair = 2.0 / std::max(texels[0], texels[1]);
  // Jumps of the closest-point map inside a chart: cut where the sides disagree by more than
  // --uv-jump texels.
  to.jump = options.uv_jump_texels > 0 ? options.uv_jump_texels / std::max(texels[0], texels[1]) : 0.0;
  // At an edge's end on a seam, only a jump well beyond the bends of a chart's border.
  to.seam_end_jump = 8 * to.jump;
  // Bends of the map inside a chart (creases the texture wraps around): cut where an edge's
  // linear UVs miss the map by more than --uv-kink texels (off by default: see the option).
  to.kink = options.uv_kink_texels > 0 ? options.uv_kink_texels / std::max(texels[0], texels[1]) : 0.0;
  // Chords of a bending seam farther than --uv-seam-chord voxels from the chart beyond.
  to.seam_chord = options.uv_seam_chord_voxels * voxel;
  // The slivers of the cut: a needle's tiny edge (under a quarter voxel) collapses, a seam vertex
  // only where the seam moves by under a quarter texel.
  uv::SliverOptions so;
  so.seam_uv_tolerance = 0.25 / std::max(texels[0], texels[1]);
  so.max_collapse_length = 0.25 * voxel;
  const sdf::TriangleSoup before = part.result;
  metrics::UVFidelityOptions fo;
  fo.texture_width = texels[0];
  fo.texture_height = texels[1];
  fo.match_tolerance = 0.25 * voxel;
  fo.texture_repeats = !options.texture_clamps;
  fo.random_samples_per_face = options.uv_samples;
  // Contact faces for the figures: within half a voxel of the clearance from an earlier part
  // whose disjoint cut took some of this one.
  std::function<bool(const Vec3&)> cut_against;
  if (part.cut_against_tree) {
    const TriangleBVH* earlier = part.cut_against_tree.get();
    const double reach = part_clearance(part, options) + 0.5 * voxel;
    cut_against = [earlier, reach](const Vec3& x) { return earlier->closest_point(x, reach).triangle != kNone; };
  }
  // Outside a chart as the figures judge it: no face of the chart within their match tolerance
  // of the closest distance.
  so.outside_chart = [&atlas, tolerance = fo.match_tolerance](const Vec3& x, const Vec3& n, Index chart) {
    const uv::Host h = atlas.locate(x, n);
    if (!h.found() || atlas.chart(h.triangle) == chart) return false;
    const uv::Host in = atlas.locate(x, n, chart);
    return !in.found() || (in.point - x).norm() > (h.point - x).norm() + tolerance;
  };
  if (options.compare_uv_modes) {
    // The baselines on the same stage 1 surface, measured as the chosen mode is: one run gives
    // the side-by-side table (what a separate --uv-transfer nearest / island run would report).
    for (const uv::TransferMode baseline : {uv::TransferMode::nearest, uv::TransferMode::island}) {
      const auto tb = Clock::now();
      uv::UVSurface b = baseline == uv::TransferMode::nearest ? uv::transfer_nearest(atlas, before.points, before.triangles, to)
                                                             : uv::transfer_island(atlas, before.points, before.triangles, to);
      const double transfer_seconds = seconds_since(tb);
      uv::flag_created(atlas, b, to.created_distance, true, cut_against);  // as the result's figures count it
      metrics::UVFidelity f = metrics::measure_uv_fidelity(atlas, b, fo);
      f.faces.clear();
      j["comparison"][uv::to_string(baseline)] = {{"fidelity", metrics::to_json(f)}, {"seconds", transfer_seconds}};
      part.uv_baselines[uv::to_string(baseline)] = std::move(f);
    }
  }
  // A source whose charts are as small as the target's triangles (sofa_teeth: every triangle its
  // own chart) has no continuity for a cut to keep: cutting would rebuild the source's own
  // triangulation. Island labelling keeps every output triangle inside one chart.
  if (mode == uv::TransferMode::cut && atlas.num_charts() * 4 > before.triangles.size()) {
    part.warnings.push_back(fmt::format("UV cut: the source has {} charts for {} output triangles (charts smaller than "
                                        "the triangles): used island labelling instead",
                                        atlas.num_charts(), before.triangles.size()));
    j["fallback"] = "island (charts smaller than the triangles)";
    mode = uv::TransferMode::island;
  }
  uv::UVSurface s;
  std::optional<metrics::UVFidelity> measured;  // s's fidelity, when the refinement measured it
  // The last touch of a cut that verified: its points off the source move onto it where that
  // lowers the error around them, kept only when the surface still verifies.
  auto move_onto_source = [&] {
    uv::UVSurface unmoved = s;
    uv::OntoSourceOptions oo;
    oo.reach = 0.5 * voxel;
    oo.junction_reach = 2.5 * voxel;
    oo.min_offset = 0.02 * voxel;
    if (part.contact_tree) {
      const TriangleBVH* contact = part.contact_tree.get();
      const double clearance = part_clearance(part, options);
      oo.keep_out_of = [contact, clearance](const Vec3& x) { return contact->closest_point(x, clearance).triangle != kNone; };
    }
    const std::size_t moved = uv::move_onto_source(atlas, s, fo, oo);
    if (moved == 0) return;
    // The moves are judged at ten points of each face; one can still break a face at the
    // figures' own samples: the moved points of a face broken by them go back (up to three rounds).
    std::optional<metrics::UVFidelity> after;
    std::size_t reverted = 0;
    if (measured && measured->faces.size() == s.triangles.size()) {
      for (int round = 0; round < 3 && !after; ++round) {
        metrics::UVFidelity g = metrics::measure_uv_fidelity(atlas, s, fo);
        std::vector<char> back(s.points.size(), 0);
        bool any = false;
        for (std::size_t t = 0; t < s.triangles.size(); ++t)
          if (g.faces[t].max_error > fo.broken_texels && !(measured->faces[t].max_error > fo.broken_texels))
            for (const Index v : s.triangles[t])
              if (s.points[v] != unmoved.points[v]) back[v] = 1, any = true;
        if (!any) {
          after = std::move(g);
          break;
        }
        for (std::size_t t = 0; t < s.triangles.size(); ++t)
          for (int k = 0; k < 3; ++k)
            if (back[s.triangles[t][k]]) s.uvs[t][k] = unmoved.uvs[t][k];
        for (std::size_t v = 0; v < s.points.size(); ++v)
          if (back[v]) s.points[v] = unmoved.points[v], ++reverted;
      }
    }
    nlohmann::json& record = j["cut"]["onto_source"];
    record["points_moved"] = moved - reverted;
    if (reverted > 0) record["points_moved_back"] = reverted;
    if (reverted == moved) {
      s = std::move(unmoved);
      return;
    }
    if (adopt_if_verified(part, s, options, tetgen_seconds, record)) {
      measured = after ? std::move(*after) : metrics::measure_uv_fidelity(atlas, s, fo);
      return;
    }
    s = std::move(unmoved);
  };
  // Then the chords over the source's sharp creases (uv::align_with_creases): kept when the
  // figures find fewer faces outside the density band, the faces it changed are no more often
  // broken or flipped than those they replaced, their largest error no larger (or half a texel),
  // and the surface still verifies.
  auto align_with_creases = [&] {
    // Nothing the figures count outside the band: nothing to gain (the step can only be kept
    // with fewer faces outside it).
    if (!measured || measured->faces.size() != s.triangles.size() || measured->transferred.density_outside == 0) return;
    uv::UVSurface unaligned = s;
    uv::CreaseOptions co;
    co.only_around = [&faces = measured->faces, &fo](Index t) {
      const double r = faces[t].density_ratio;
      return r < 1 / fo.density_limit || r > fo.density_limit;
    };
    co.broken = [&faces = measured->faces, &fo](Index t) { return faces[t].max_error > fo.broken_texels; };
    if (part.contact_tree) {
      const TriangleBVH* contact = part.contact_tree.get();
      const double clearance = part_clearance(part, options);
      co.keep_out_of = [contact, clearance](const Vec3& x) { return contact->closest_point(x, clearance).triangle != kNone; };
    }
    const auto ta = Clock::now();
    const uv::CreaseStats cs = uv::align_with_creases(atlas, s, fo, co);
    nlohmann::json& record = j["cut"]["creases"];
    record = {{"source_crease_edges", cs.crease_edges}, {"split_edges", cs.split_edges}, {"snapped_points", cs.snapped_points},
              {"moved_points", cs.moved_points}, {"flipped_edges", cs.flipped_edges}};
    if (cs.split_edges + cs.snapped_points + cs.moved_points + cs.flipped_edges == 0) {
      record["seconds"] = seconds_since(ta);
      return;
    }
    metrics::UVFidelity after = metrics::measure_uv_fidelity(atlas, s, fo);
    // Broken and flipped faces and the largest error are compared over the faces the step changed
    // and those they replaced: the figures' random samples move with every face's area, and an
    // unchanged broken face's sampled error with them (sofa_frog_body: one 13.4 -> 17.1 texels).
    struct Among {
      std::size_t faces = 0, broken = 0, flipped = 0;
      double max = 0;
      void add(const metrics::FaceFidelity& f, double broken_texels) {
        ++faces;
        broken += f.max_error > broken_texels;
        flipped += f.flipped;
        if (std::isfinite(f.max_error)) max = std::max(max, double(f.max_error));
      }
    } replaced, changed;
    std::set<Index> replaced_faces;
    for (std::size_t t = 0; t < s.triangles.size(); ++t) {
      if (!cs.changed[t] || s.created[t]) continue;
      changed.add(after.faces[t], fo.broken_texels);
      replaced_faces.insert(cs.replaced[t]);
    }
    for (const Index t : replaced_faces) replaced.add(measured->faces[t], fo.broken_texels);
    const auto& a = measured->transferred;
    const auto& b = after.transferred;
    record["density_outside"] = {{"before", a.density_outside}, {"after", b.density_outside}};
    record["changed_faces"] = {{"before", replaced.faces}, {"after", changed.faces}};
    record["broken_faces"] = {{"before", replaced.broken}, {"after", changed.broken}};
    record["flipped_faces"] = {{"before", replaced.flipped}, {"after", changed.flipped}};
    record["max_texels"] = {{"before", replaced.max}, {"after", changed.max}};
    bool kept = b.density_outside < a.density_outside && changed.broken <= replaced.broken &&
                changed.flipped <= replaced.flipped && changed.max <= std::max(replaced.max, 0.5) + 1e-3;
    if (kept) {
      kept = adopt_if_verified(part, s, options, tetgen_seconds, record);
    }
    record["kept"] = kept;
    record["seconds"] = seconds_since(ta);
    if (kept) measured = std::move(after);
    else s = std::move(unaligned);
  };
  switch (mode) {
    case uv::TransferMode::none: return;
    case uv::TransferMode::nearest: s = uv::transfer_nearest(atlas, before.points, before.triangles, to); break;
    case uv::TransferMode::island: s = uv::transfer_island(atlas, before.points, before.triangles, to); break;
    case uv::TransferMode::cut: {
      uv::UVSurface cut = uv::cut_along_seams(atlas, before.points, before.triangles, to);
      // What a cut did (the first one with its seams and triangles; the second pass without).
      auto cut_counters = [](const uv::UVSurface& c) {
        return nlohmann::json{{"split_edges", c.split_edges},
                              {"jump_cuts", c.jump_cuts},
                              {"kink_cuts", c.kink_cuts},
                              {"snapped_vertices", c.snapped_vertices},
                              {"folding_snaps", c.folding_snaps},
                              {"intersecting_pairs", c.intersecting_pairs},
                              {"inserted_junctions", c.inserted_junctions}};
      };
      auto first_cut_report = [&](const uv::UVSurface& c) {
        nlohmann::json r = cut_counters(c);
        r["seam_edges"] = c.seam_edges.size();
        r["triangles"] = c.triangles.size();
        return r;
      };
      j["cut"] = first_cut_report(cut);
      bool done = false;
      bool island_taken = false;  // the cut made again lost to island labelling
      std::string unremeshed_why;  // why the cut was not remeshed, when it was tried
      // A fallback cut (unremeshed, in place, or cut again avoiding its own intersections) keeps
      // slivers along the seams, or meets a thin sheet, and may serve worse than island labelling
      // does on the stage 1 surface: the one with fewer broken faces (then fewer flipped ones) is
      // kept, and both counts go into \p record. A kept cut's points then move onto the source
      // unless \p refined_later (the refinements follow, then the move). \return whether island
      // labelling was taken.
      auto keep_island_if_better = [&](nlohmann::json& record, const std::string& why, const std::string& variant,
                                       bool refined_later = false) {
        metrics::UVFidelity cut_fidelity = metrics::measure_uv_fidelity(atlas, s, fo);
        uv::UVSurface island = uv::transfer_island(atlas, before.points, before.triangles, to);
        metrics::UVFidelity by_island = metrics::measure_uv_fidelity(atlas, island, fo);
        const auto& a = cut_fidelity.transferred;
        const auto& b = by_island.transferred;
        const bool island_better = b.broken_faces < a.broken_faces ||
                                   (b.broken_faces == a.broken_faces && b.flipped_faces < a.flipped_faces);
        record["broken_faces"] = a.broken_faces;
        record["flipped_faces"] = a.flipped_faces;
        record["island_broken_faces"] = b.broken_faces;
        record["island_flipped_faces"] = b.flipped_faces;
        if (!island_better) {
          part.warnings.push_back(fmt::format("UV cut: {}; kept {}", why, variant));
          measured = std::move(cut_fidelity);
          if (!refined_later) move_onto_source();
          return false;
        }
        part.warnings.push_back(fmt::format("UV cut: {}; island labelling on the stage 1 surface left fewer broken faces "
                                            "({} against {}) than {}",
                                            why, b.broken_faces, a.broken_faces, variant));
        j["fallback"] = "island";
        s = std::move(island);
        measured = std::move(by_island);
        part.result = before;
        verify_part(part, options.run_tetgen, tetgen_seconds);
        return true;
      };
      if (part.remeshed) {
        // Remesh with the seams hard, at the part's own sizing, projecting as stage 1 did (onto
        // the source where it is trusted, else onto the isosurface).
        try {
          // A second cut on the remeshed surface: the vertices the remesh added take their
          // own charts, and the few triangles that now straddle a seam are split again.
          uv::SliverStats slivers;
          bool second_cut_careful = false;
          done = remesh_cut(part, atlas, cut, to, so, options, false, tetgen_seconds, &s, &slivers, &second_cut_careful);
          if (!done && cut.folding_snaps + s.folding_snaps + cut.intersecting_pairs + s.intersecting_pairs > 0) {
            // The cut's own moves (snaps where seams converge, the needle clean-up next to a
            // close sheet) may have pushed triangles through each other: cut and remesh again
            // avoiding that (TransferOptions::avoid_intersections); kept when it verifies.
            const std::string first_failure = part.failures.front();
            uv::TransferOptions careful = to;
            careful.avoid_intersections = true;
            uv::UVSurface careful_cut = uv::cut_along_seams(atlas, before.points, before.triangles, careful), careful_s;
            uv::SliverStats careful_slivers;
            nlohmann::json record = {{"first_failure", first_failure},
                                     {"folding_snaps", cut.folding_snaps + s.folding_snaps},
                                     {"intersecting_pairs", cut.intersecting_pairs + s.intersecting_pairs}};
            if (remesh_cut(part, atlas, careful_cut, careful, so, options, false, tetgen_seconds, &careful_s, &careful_slivers,
                           &second_cut_careful)) {
              done = true;
              to = careful;
              cut = std::move(careful_cut);
              s = std::move(careful_s);
              slivers = careful_slivers;
              j["cut"] = first_cut_report(cut);
              record["verified"] = true;
              j["cut"]["avoiding_intersections"] = std::move(record);
              island_taken = keep_island_if_better(j["cut"]["avoiding_intersections"],
                                                   "the first cut surface was not simulation ready (" + first_failure + ")",
                                                   "the cut made again avoiding its own intersections", true);
            } else {
              record["verified"] = false;
              record["failure"] = part.failures.empty() ? std::string() : part.failures.front();
              part.failures = {first_failure};
              j["cut"]["avoiding_intersections"] = std::move(record);
            }
          }
          j["cut"]["second_pass"] = cut_counters(s);
          j["cut"]["second_pass"]["slivers"] = {{"under_degrees", so.min_angle_degrees},
                                                {"before", slivers.slivers_before},
                                                {"after", slivers.slivers_after},
                                                {"flips", slivers.flips},
                                                {"collapses", slivers.collapses},
                                                {"seam_collapses", slivers.seam_collapses},
                                                {"moves", slivers.moves}};
          // The second cut made again on the last remesh refusing its folding snaps (remesh_cut).
          if (done && second_cut_careful) j["cut"]["second_pass"]["avoiding_intersections"] = true;
          if (!done)
            unremeshed_why = "the surface remeshed along the seams was not simulation ready (" + part.failures.front() + ")";
          else if (!island_taken) {
            measured = refine_uv_cut(part, atlas, s, to, so, fo, options, tetgen_seconds, j["cut"]);
            if (!measured) measured = metrics::measure_uv_fidelity(atlas, s, fo);
            if (auto bisected = bisect_uv_strays(part, atlas, s, *measured, fo, kBisectTolerance * options.uv_tolerance,
                                                 to.min_edge_length, options, tetgen_seconds, j["cut"]))
              measured = std::move(bisected);
            if (auto mended = split_off_chart_faces(part, atlas, s, *measured, fo, voxel, options, tetgen_seconds, j["cut"]))
              measured = std::move(mended);
            if (auto recut = recut_broken_faces(part, atlas, s, *measured, fo, voxel, options, tetgen_seconds, j["cut"]))
              measured = std::move(recut);
            move_onto_source();
            align_with_creases();
          }
        } catch (const std::invalid_argument& e) {
          unremeshed_why = std::string("not remeshed along the seams (") + e.what() + ")";
        }
      }
      j["cut"]["remeshed"] = done && !island_taken;
      std::string failure, in_place_failure;  // why the unremeshed cut, and the cut in place, did not verify
      if (!done) {
        s = std::move(cut);
        part.result = {s.points, s.triangles};
        done = verify_part(part, options.run_tetgen, tetgen_seconds);
        if (done && !unremeshed_why.empty()) {
          j["cut"]["kept_unremeshed"] = nlohmann::json::object();
          keep_island_if_better(j["cut"]["kept_unremeshed"], unremeshed_why, "the cut without remeshing");
        } else if (!unremeshed_why.empty()) {
          part.warnings.push_back("UV cut: " + unremeshed_why);
        }
      }
      if (!done) {
        // On a thin shell the snaps and the needle collapses can push one wall through the
        // other: cut again with the points kept where stage 1 put them around the triangles that
        // met (up to three rounds, each freezing around the pairs of the one before).
        failure = part.failures.front();
        sdf::TriangleSoup met;
        std::size_t rounds = 0, pairs_before = 0;
        for (; rounds < 3 && !done; ++rounds) {
          const std::size_t pairs = append_intersecting_triangles(part.result, met);
          if (pairs == 0) break;
          if (rounds == 0) pairs_before = pairs;
          const auto tree = std::make_shared<TriangleBVH>(met.points, met.triangles);
          const double reach = 3.0 * voxel;
          uv::TransferOptions frozen = to;
          frozen.keep_positions_at = [tree, reach](const Vec3& x) { return tree->closest_point(x, reach).triangle != kNone; };
          s = uv::cut_along_seams(atlas, before.points, before.triangles, frozen);
          part.result = {s.points, s.triangles};
          done = verify_part(part, options.run_tetgen, tetgen_seconds);
          if (!done) in_place_failure = part.failures.front();
        }
        if (done) {
          j["cut"]["kept_in_place"] = {{"rounds", rounds},
                                       {"intersecting_pairs", pairs_before},
                                       {"frozen_triangles", met.triangles.size()},
                                       {"split_edges", s.split_edges},
                                       {"snapped_vertices", s.snapped_vertices},
                                       {"seam_edges", s.seam_edges.size()},
                                       {"triangles", s.triangles.size()}};
          keep_island_if_better(j["cut"]["kept_in_place"], "the cut surface was not simulation ready (" + failure + ")",
                                "the cut again without moving the points around those triangles");
        }
      }
      if (!done) {
        part.warnings.push_back("UV cut: the cut surface was not simulation ready (" + failure + ")" +
                                (in_place_failure.empty() ? "" : ", nor was it cut in place (" + in_place_failure + ")") +
                                "; fell back to island labelling on the stage 1 surface");
        j["fallback"] = "island";
        s = uv::transfer_island(atlas, before.points, before.triangles, to);
        part.result = before;
        verify_part(part, options.run_tetgen, tetgen_seconds);
      }
      break;
    }
  }
  if (mode == uv::TransferMode::cut && !j.contains("fallback")) {
    // Broken faces along a seam that belong on its other side (relabel_seam_triangles), judged
    // at the points of a barycentric grid of fifths over the face (its corners, on seams, left
    // out): the figures' random samples reach near the corners too.
    if (!measured) measured = metrics::measure_uv_fidelity(atlas, s, fo);
    const auto& faces = measured->faces;
    const std::size_t relabelled = uv::relabel_seam_triangles(
        atlas, s, [&](Index t) { return t < faces.size() && faces[t].max_error > fo.broken_texels; },
        [&](Index t, const std::array<Vec2, 3>& uvs) { return grid_error(atlas, s, t, uvs, fo); });
    j["cut"]["relabelled_seam_triangles"] = relabelled;
    if (relabelled > 0) measured.reset();
  }
  j["same_host_triangles"] = s.same_host_triangles;
  j["seconds"] = seconds_since(t0);
  const auto t1 = Clock::now();
  // The figures count as created also the surface turned away from the source (bridges over
  // gaps stage 1 closed, rims around thin sheets) and the contact faces the disjoint cut made;
  // the decisions above used the transfers' flags.
  const std::vector<char> transfer_flags = s.created;
  uv::flag_created(atlas, s, to.created_distance, true, cut_against);
  j["contact_faces"] = std::count(s.created.begin(), s.created.end(), uv::kCreatedContact);
  j["rim_faces"] = std::count(s.created.begin(), s.created.end(), uv::kCreatedRim);
  part.uv_fidelity = measured && s.created == transfer_flags ? std::move(*measured) : metrics::measure_uv_fidelity(atlas, s, fo);
  // Last, on the faces these figures count: the broken ones are re-cut, or take the one source
  // face's map that serves them better (as do flipped ones and faces outside the density band),
  // and the flipped ones left a source face's map.
  if (mode == uv::TransferMode::cut && !j.contains("fallback")) {
    // The re-cut once more: the later steps (the move onto the source, the crease step) and the
    // flags these figures add leave other faces broken than those it saw.
    if (auto recut = recut_broken_faces(part, atlas, s, *part.uv_fidelity, fo, voxel, options, tetgen_seconds, j["cut"]["last"]))
      part.uv_fidelity = std::move(recut);
    if (auto mapped = map_faces_by_one_source_face(atlas, s, *part.uv_fidelity, fo, j["cut"]))
      part.uv_fidelity = std::move(mapped);
    if (auto mended = mend_flipped_faces(atlas, s, *part.uv_fidelity, fo, j["cut"])) part.uv_fidelity = std::move(mended);
    // The faces still off the map by more than the largest error we accept, not broken: mostly
    // faces over a kink of the source's map inside a chart (a quad whose two triangles map
    // differently), whose error halves with their size.
    if (auto bisected = bisect_uv_strays(part, atlas, s, *part.uv_fidelity, fo, kLargestErrorTexels, to.min_edge_length, options,
                                         tetgen_seconds, j["cut"]["last"], true))
      part.uv_fidelity = std::move(bisected);
    // Those left over it (across a strip of the source narrower than they are, whose map differs
    // from its neighbours'), tiled by the source under them.
    if (auto recut = recut_broken_faces(part, atlas, s, *part.uv_fidelity, fo, voxel, options, tetgen_seconds,
                                        j["cut"]["last"]["over_largest_error"], kLargestErrorTexels))
      part.uv_fidelity = std::move(recut);
  }
  j["fidelity"] = metrics::to_json(*part.uv_fidelity);
  j["fidelity_seconds"] = seconds_since(t1);
  part.uv = std::move(s);
}

/// What stage 2 changes in a part, to run it again another way.
struct UVState {
  Part::Saved shape;
  std::vector<std::string> warnings, failures;
  std::optional<uv::UVSurface> uv;
  std::optional<metrics::UVFidelity> fidelity;
  std::map<std::string, metrics::UVFidelity> baselines;
};
UVState save_uv_state(const Part& part) {
  return {part.save(), part.warnings, part.failures, part.uv, part.uv_fidelity, part.uv_baselines};
}
void restore_uv_state(Part& part, UVState state) {
  part.restore(std::move(state.shape));
  part.warnings = std::move(state.warnings);
  part.failures = std::move(state.failures);
  part.uv = std::move(state.uv);
  part.uv_fidelity = std::move(state.fidelity);
  part.uv_baselines = std::move(state.baselines);
}

/// Stage 2 for one part (see above). A cut whose atlas has bend cuts (uv::BendCuts::min_texels)
/// is made both with and without them, and the one with fewer broken faces (then the smaller
/// largest error) is kept: the cut along a crease mends a prism the texture wraps around (the
/// assimp spider's legs), but on a cage whose creases meet seams at its corners (blub) it leaves
/// slivers that the refinement cannot mend. The report's `uv.bend_cuts` has both figures.
void transfer_part_uvs(Part& part, uv::TransferMode mode, const Mesh& tri, const ConvertOptions& options,
                       std::array<double, 2> texels, double* tetgen_seconds) {
  uv::BendCuts bends = bend_cuts(part, options, texels);
  if (mode != uv::TransferMode::cut) bends = {};
  if (!(bends.min_texels > 0)) {
    transfer_part_uvs(part, mode, tri, options, texels, tetgen_seconds, bends);
    return;
  }
  const auto t0 = Clock::now();
  UVState before = save_uv_state(part);
  transfer_part_uvs(part, mode, tri, options, texels, tetgen_seconds, bends);
  const std::size_t edges = part.report["uv"].value("source_bend_edges", std::size_t{0});
  if (edges == 0 || !part.uv_fidelity) return;
  UVState with_bends = save_uv_state(part);
  restore_uv_state(part, std::move(before));
  bends.min_texels = 0;
  transfer_part_uvs(part, mode, tri, options, texels, tetgen_seconds, bends);
  if (!part.uv_fidelity) return;
  const metrics::UVErrorSummary &a = with_bends.fidelity->transferred, &b = part.uv_fidelity->transferred;
  const bool keep_bends = a.broken_faces * b.faces < b.broken_faces * a.faces ||
                          (a.broken_faces * b.faces == b.broken_faces * a.faces && a.max < b.max);
  auto figures = [](const metrics::UVErrorSummary& f) {
    return nlohmann::json{{"broken_faces_percent", f.broken_percent()}, {"max_texels", f.max}, {"faces", f.faces}};
  };
  const nlohmann::json record = {{"edges", edges}, {"kept", keep_bends}, {"with", figures(a)}, {"without", figures(b)},
                                 {"seconds", seconds_since(t0)}};
  if (keep_bends) restore_uv_state(part, std::move(with_bends));
  part.report["uv"]["bend_cuts"] = record;
}

}  // namespace

CsgStep parse_csg_step(const std::string& text) {
  const std::size_t at = text.find_first_of("+-*");
  if (at == std::string::npos || at == 0 || at + 1 >= text.size() || text.find_first_of("+-*", at + 1) != std::string::npos)
    throw InputError("--csg", "'" + text + "' is not of the form a+b, a-b or a*b (part names)");
  CsgStep step;
  step.kind = text[at] == '+' ? CsgStep::Kind::union_ : text[at] == '-' ? CsgStep::Kind::difference : CsgStep::Kind::intersection;
  step.a = text.substr(0, at);
  step.b = text.substr(at + 1);
  return step;
}

ConvertResult convert(const Mesh& source, const ConvertOptions& options) {
  ConvertResult result;
  const auto t_start = Clock::now();
  auto progress = [&](const std::string& stage, const std::string& part, double f) {
    if (options.progress) options.progress(stage, part, f);
  };
  nlohmann::json timings = nlohmann::json::object();

  // --- parts ---------------------------------------------------------------------------------
  auto t0 = Clock::now();
  const Mesh tri = triangulate(source);
  const double model_longest = bounding_box(source).diagonal().maxCoeff();
  std::vector<std::unique_ptr<Part>> parts;
  for (Index p = 0; p < source.part_names.size(); ++p) {
    auto part = std::make_unique<Part>();
    part->name = source.part_names[p];
    part->source_part = p;
    part->source_parts = {p};
    part->source = part_soup(tri, p);
    if (part->source.triangles.empty()) continue;
    const OrientationRepair oriented = orient_consistently(part->source.points, part->source.triangles);
    part->report["orientation_repair"] = {{"flipped_triangles", oriented.flipped_in_patches},
                                          {"inverted_components", oriented.inverted_components},
                                          {"cavities_kept", oriented.cavities_kept}};
    for (const Vec3& q : part->source.points) part->bbox.extend(q);
    std::map<Index, double> material_area;
    for (std::size_t f = 0; f < tri.num_faces(); ++f)
      if (tri.face_part[f] == p) {
        const Index b = tri.face_begin(f);
        const double a = 0.5 * (tri.points[tri.corner_point[b + 1]] - tri.points[tri.corner_point[b]])
                                   .cross(tri.points[tri.corner_point[b + 2]] - tri.points[tri.corner_point[b]])
                                   .norm();
        part->area += a;
        material_area[tri.face_material[f]] += a;
      }
    double best = -1;
    for (const auto& [m, a] : material_area)
      if (a > best) {
        best = a;
        part->material = m;
      }
    part->source_edge_length = average_edge_length(source, p);
    const double longest = part->bbox.diagonal().maxCoeff();
    // Each part gets `resolution` voxels along its own longest side, but no part is voxelized
    // finer than 4 x resolution across the whole model: a model's tiny helper parts (eyes, teeth,
    // joint markers) would otherwise cost as much as its body.
    part->voxel_size = options.voxel_size > 0
                           ? options.voxel_size
                           : std::max(longest, model_longest / 4.0) / std::max(options.resolution, 8);
    if (!(part->voxel_size > 0)) {
      result.warnings.push_back("part '" + part->name + "' is flat or empty (zero extent): skipped");
      continue;
    }
    parts.push_back(std::move(part));
  }
  if (parts.empty()) throw InputError("input", "no part with a non-zero extent to convert");

  // --- memory check before any allocation ------------------------------------------------------
  // Every part's level set lives until the CSG is done, so those add up; the voxelization of one
  // part at a time comes on top.
  const std::size_t max_memory = options.max_memory_bytes ? options.max_memory_bytes : default_max_memory();
  std::size_t kept_bytes = 0, largest_voxelization = 0;
  for (const auto& part : parts) {
    const std::size_t need = sdf::estimate_voxelize_bytes(part->area, part->voxel_size, options.band_voxels);
    kept_bytes += sdf::estimate_level_set_bytes(part->area, part->voxel_size, options.band_voxels);
    // The isosurfaces and their search trees (own, and copies near neighbours) coexist too:
    // about 2 triangles per voxel of area, ~400 bytes each with their trees.
    kept_bytes += static_cast<std::size_t>(800.0 * part->area / (part->voxel_size * part->voxel_size));
    largest_voxelization = std::max(largest_voxelization, need);
    if (need > max_memory)
      throw InputError("part '" + part->name + "'",
                       fmt::format("voxel size {:.4g} needs an estimated {} (limit {}, --max-memory); lower --resolution "
                                   "or raise --voxel-size",
                                   part->voxel_size, gib(need), gib(max_memory)));
  }
  const std::size_t total_need = kept_bytes + largest_voxelization;
  if (total_need > max_memory)
    throw InputError("input", fmt::format("the {} parts need an estimated {} together (limit {}, --max-memory); lower "
                                          "--resolution or raise --voxel-size",
                                          parts.size(), gib(total_need), gib(max_memory)));
  const std::size_t estimated_voxel_bytes = total_need;
  timings["prepare"] = seconds_since(t0);

  // --- signed distance fields ----------------------------------------------------------------
  t0 = Clock::now();
  for (std::size_t i = 0; i < parts.size(); ++i) {
    Part& part = *parts[i];
    progress("voxelize", part.name, double(i) / parts.size());
    sdf::VoxelizeStats stats;
    part.level_set = sdf::voxelize(part.source, part.voxel_size, options.band_voxels, &stats);
    part.report["voxel_size"] = part.voxel_size;
    part.report["active_voxels"] = stats.active_voxels;
    part.report["level_set_bytes"] = part.level_set.memory_bytes();
    part.report["timings"]["unsigned_distance"] = stats.distance_seconds;
    part.report["timings"]["winding_number_sign"] = stats.sign_seconds;
    part.report["cap_voxels"] = stats.cap_voxels;
  }
  timings["voxelize"] = seconds_since(t0);

  // --- CSG -------------------------------------------------------------------------------------
  t0 = Clock::now();
  auto find_part = [&](const std::string& name) -> Part& {
    for (auto& p : parts)
      if (p->name == name && !p->absorbed) return *p;
    throw InputError("--csg/--priority", "no part named '" + name + "'");
  };
  for (const CsgStep& step : options.csg) {
    Part& a = find_part(step.a);
    Part& b = find_part(step.b);
    if (&a == &b) throw InputError("--csg", "'" + step.a + "' combined with itself");
    switch (step.kind) {
      case CsgStep::Kind::union_:
        sdf::csg_union(a.level_set, b.level_set);
        a.source_parts.insert(a.source_parts.end(), b.source_parts.begin(), b.source_parts.end());
        a.bbox.extend(b.bbox.min);
        a.bbox.extend(b.bbox.max);
        b.absorbed = true;
        break;
      case CsgStep::Kind::difference: sdf::csg_difference(a.level_set, b.level_set); break;
      case CsgStep::Kind::intersection: sdf::csg_intersection(a.level_set, b.level_set); break;
    }
  }
  if (options.merge == MergeMode::all) {
    Part& first = *parts.front();
    for (std::size_t i = 1; i < parts.size(); ++i) {
      if (parts[i]->absorbed) continue;
      sdf::csg_union(first.level_set, parts[i]->level_set);
      first.source_parts.insert(first.source_parts.end(), parts[i]->source_parts.begin(), parts[i]->source_parts.end());
      first.bbox.extend(parts[i]->bbox.min);
      first.bbox.extend(parts[i]->bbox.max);
      parts[i]->absorbed = true;
    }
    first.name = "merged";
  }
  // Disjoint parts in priority order: each part loses what earlier parts (plus a clearance) hold.
  std::vector<Part*> order;
  for (const std::string& name : options.priority) {
    Part* p = &find_part(name);
    if (std::find(order.begin(), order.end(), p) == order.end()) order.push_back(p);
  }
  for (auto& p : parts)
    if (!p->absorbed && std::find(order.begin(), order.end(), p.get()) == order.end()) order.push_back(p.get());
  std::size_t subtractions = 0, resamplings = 0;
  if (options.merge == MergeMode::none) {
    // The subtractions (i loses j), and where an earlier part is needed in other voxels for the
    // last time. A large part next to many small ones of one voxel size (makehuman's joints
    // inside its body) is resampled once for all of them, not once for each: parts of one voxel
    // size share their voxels (voxelize's transform and band follow from the voxel size alone).
    std::vector<std::pair<std::size_t, std::size_t>> steps;
    std::map<std::pair<std::size_t, double>, std::size_t> last_use;
    for (std::size_t i = 1; i < order.size(); ++i)
      for (std::size_t j = 0; j < i; ++j) {
        const Part &part = *order[i], &earlier = *order[j];
        const double margin = part_clearance(part, options) + options.band_voxels * std::max(part.voxel_size, earlier.voxel_size);
        if (!boxes_overlap(part.bbox, earlier.bbox, margin)) continue;
        steps.emplace_back(i, j);
        if (earlier.voxel_size != part.voxel_size) last_use[{j, part.voxel_size}] = steps.size() - 1;
      }
    std::map<std::pair<std::size_t, double>, sdf::LevelSet> in_other_voxels;
    std::vector<double> current_volume(order.size(), -1.0);  // of order[i], as the cuts go
    for (std::size_t k = 0; k < steps.size(); ++k) {
      const auto [i, j] = steps[k];
      Part& part = *order[i];
      const Part& earlier = *order[j];
      progress("disjoint", part.name, double(i) / order.size());
      double& volume = current_volume[i];
      if (volume < 0) volume = part.volume_before_disjoint = part.level_set.enclosed_volume();
      const double before = volume;
      if (earlier.voxel_size == part.voxel_size) {
        sdf::csg_difference(part.level_set, earlier.level_set, part_clearance(part, options));
      } else {
        const std::pair<std::size_t, double> key{j, part.voxel_size};
        auto it = in_other_voxels.find(key);
        if (it == in_other_voxels.end()) {
          it = in_other_voxels.emplace(key, sdf::resampled(earlier.level_set, part.level_set)).first;
          ++resamplings;
        }
        sdf::csg_difference(part.level_set, it->second, part_clearance(part, options));
        if (last_use.at(key) == k) in_other_voxels.erase(it);
      }
      volume = part.level_set.enclosed_volume();
      if (volume < before * (1 - 1e-9)) part.cut_by.push_back(earlier.name);
      ++subtractions;
    }
  }
  timings["csg"] = seconds_since(t0);

  // --- isosurfaces ---------------------------------------------------------------------------
  t0 = Clock::now();
  std::vector<Part*> kept;
  std::vector<const Part*> vanished_thin, vanished_inside, mostly_inside, thin;
  for (std::size_t i = 0; i < order.size(); ++i) {
    Part& part = *order[i];
    progress("isosurface", part.name, double(i) / order.size());
    const auto t_part = Clock::now();
    part.isosurface = sdf::extract_isosurface(part.level_set);
    {
      // Where the field's values disagree with its sign (a sign that flips far from the mesh,
      // over large caps of self-intersecting thin shells) the isosurface comes out with
      // zero-area triangles and folds: the field is made a distance field again and re-meshed.
      // Kept only when it is better: closed and clean, and of about the same volume (a part
      // thinner than the voxels can come back inside out).
      bool iso_ok = false;
      const nlohmann::json first = verify_topology(part.isosurface.points, part.isosurface.triangles, &iso_ok);
      if (!iso_ok && !part.isosurface.triangles.empty()) {
        sdf::LevelSet rebuilt = part.level_set.copy();
        sdf::rebuild(rebuilt, options.band_voxels);
        sdf::TriangleSoup again = sdf::extract_isosurface(rebuilt);
        bool again_ok = false;
        const nlohmann::json second = verify_topology(again.points, again.triangles, &again_ok);
        const double before = first["enclosed_volume"].get<double>(), after = second["enclosed_volume"].get<double>();
        const bool taken = again_ok && after > 0.5 * before && after < 2.0 * before;
        part.report["level_set_rebuild"] = {{"first_isosurface", first}, {"rebuilt_isosurface", second}, {"taken", taken}};
        if (taken) {
          part.level_set = std::move(rebuilt);
          part.isosurface = std::move(again);
        }
      }
    }
    part.report["timings"]["isosurface"] = seconds_since(t_part);
    part.report["enclosed_volume_voxels"] = part.level_set.enclosed_volume();
    part.level_set = sdf::LevelSet();  // the voxels are not needed any more: free them early
    if (part.isosurface.triangles.empty()) {
      // A voxel's volume or more before the cuts and none after: the part lies inside earlier
      // parts. (An open sheet's volume is about zero, of either sign.)
      (part.volume_before_disjoint > std::pow(part.voxel_size, 3) ? vanished_inside : vanished_thin).push_back(&part);
      continue;
    }
    const std::size_t fragments = drop_fragments(part.isosurface, 27.0 * std::pow(part.voxel_size, 3));
    if (fragments > 0)
      part.warnings.push_back(fmt::format("dropped {} fragment{} smaller than 3^3 voxels (debris of the repair or the cuts)",
                                          fragments, fragments == 1 ? "" : "s"));
    part.report["dropped_fragments"] = fragments;
    const double volume = part.report["enclosed_volume_voxels"].get<double>();
    // The part's own thickness, before the disjoint cuts took away what lies inside earlier parts
    // (what is left of a joint helper poking out of a body is thin, the helper is not).
    const double own_volume = part.volume_before_disjoint >= 0 ? part.volume_before_disjoint : volume;
    const double thickness = part.area > 0 ? 2.0 * own_volume / part.area : 0.0;  // a slab's thickness
    part.report["estimated_thickness_voxels"] = thickness / part.voxel_size;
    if (part.volume_before_disjoint > std::pow(part.voxel_size, 3)) {
      part.report["volume_kept_by_disjoint_cuts"] = volume / part.volume_before_disjoint;
      if (volume < 0.5 * part.volume_before_disjoint) mostly_inside.push_back(&part);
    }
    if (thickness < 2.0 * part.voxel_size) thin.push_back(&part);
    bool iso_ok = false;
    part.report["isosurface"] = verify_topology(part.isosurface.points, part.isosurface.triangles, &iso_ok);
    part.iso_tree = std::make_unique<TriangleBVH>(part.isosurface.points, part.isosurface.triangles);
    part.source_tree = std::make_unique<TriangleBVH>(part.source.points, part.source.triangles);
    kept.push_back(&part);
  }
  warn_part_losses(vanished_thin, vanished_inside, mostly_inside, thin, result);
  timings["isosurface"] = seconds_since(t0);
  if (kept.empty()) throw InputError("input", "no part encloses a volume at this resolution: nothing to convert");

  // Each part's neighbours: the isosurfaces of the other parts near it. Near them the edge length
  // shrinks (with the gradation) so that chords cannot cross the clearance between the parts.
  for (Part* part : kept) {
    sdf::TriangleSoup near, cut_against;
    for (Part* other : kept) {
      if (other == part) continue;
      const double margin = 4.0 * std::max(part->voxel_size, other->voxel_size) + options.edge_length;
      if (!boxes_overlap(part->bbox, other->bbox, margin)) continue;
      // Only the neighbour's triangles within reach of this part.
      BoundingBox reach = part->bbox;
      reach.extend(part->bbox.min - Vec3::Constant(margin));
      reach.extend(part->bbox.max + Vec3::Constant(margin));
      const bool cut_this = std::find(part->cut_by.begin(), part->cut_by.end(), other->name) != part->cut_by.end();
      std::vector<Index> remap(other->isosurface.points.size(), kNone), cut_remap(remap.size(), kNone);
      auto append = [&](sdf::TriangleSoup& into, std::vector<Index>& map, const Triangle& t) {
        Triangle copy;
        for (int k = 0; k < 3; ++k) {
          if (map[t[k]] == kNone) {
            map[t[k]] = static_cast<Index>(into.points.size());
            into.points.push_back(other->isosurface.points[t[k]]);
          }
          copy[k] = map[t[k]];
        }
        into.triangles.push_back(copy);
      };
      for (const Triangle& t : other->isosurface.triangles) {
        bool inside = false;
        for (Index q : t) {
          const Vec3& x = other->isosurface.points[q];
          inside = inside || ((x.array() >= reach.min.array()).all() && (x.array() <= reach.max.array()).all());
        }
        if (!inside) continue;
        append(near, remap, t);
        if (cut_this) append(cut_against, cut_remap, t);
      }
    }
    if (!near.triangles.empty()) part->contact_tree = std::make_unique<TriangleBVH>(std::move(near.points), std::move(near.triangles));
    if (!cut_against.triangles.empty())
      part->cut_against_tree = std::make_unique<TriangleBVH>(std::move(cut_against.points), std::move(cut_against.triangles));
  }

  // --- remesh and verify; a part that fails is remeshed finer -----------------------------------
  double remesh_seconds = 0, verify_seconds = 0, tetgen_seconds = 0;
  std::mutex shared_mutex;  // the totals above and the progress report, for parts done side by side
  auto add_seconds = [&](double remesh, double verify, double tetgen) {
    const std::lock_guard<std::mutex> lock(shared_mutex);
    remesh_seconds += remesh;
    verify_seconds += verify;
    tetgen_seconds += tetgen;
  };
  auto process = [&](Part& part, double scale, double contact_scale, const ConvertOptions& with, bool from_result = false) {
    auto t_part = Clock::now();
    part.result = remesh_part(part, with, scale, contact_scale, from_result);
    const double remesh_time = seconds_since(t_part);
    part.report["timings"]["remesh"] = remesh_time;
    t_part = Clock::now();
    double tetgen = 0;
    const bool ok = verify_part(part, options.run_tetgen, &tetgen);
    add_seconds(remesh_time, seconds_since(t_part), tetgen);
    return ok;
  };
  // Parts side by side: each is remeshed from its own level set and sizing, and reads only the
  // (const) contact trees of the others.
  std::size_t remeshed_parts = 0;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, kept.size(), 1), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      Part& part = *kept[i];
      {
        const std::lock_guard<std::mutex> lock(shared_mutex);
        progress("remesh", part.name, double(remeshed_parts++) / kept.size());
      }
      // Remeshes; where a few triangles fold through each other, remeshes finer around them only.
      auto remesh_and_verify = [&](std::vector<std::string>& warnings, bool from_result) {
        bool ok = process(part, 1.0, 1.0, options, from_result);
        for (int round = 1; !ok && round <= 2; ++round) {
          const std::size_t pairs = add_trouble(part);
          if (pairs == 0) break;
          warnings.push_back(fmt::format("remeshed again, finer around {} self-intersecting triangle pairs", pairs));
          ok = process(part, 1.0, 1.0, options, from_result);
          part.report["remesh"]["refined_around_self_intersections"] = round;
        }
        return ok;
      };
      bool ok = remesh_and_verify(part.warnings, false);
      if (ok && part.remeshed && options.project_onto_source && !part.sizing.empty()) {
        // Finer where the result strays from the source between its vertices, up to three rounds.
        // A round is kept only when it verifies, lowers the largest error by 5% at least (it
        // cannot where the error is not the chord's: surface between two sheets that stage 1
        // joined, a source rougher than half a voxel) and the part stays within 2.5 times the
        // triangles of its first remesh; else the part keeps the surface before it.
        const std::size_t budget = 5 * part.result.triangles.size() / 2;
        OffSource off = measure_off_source(part, options);
        const std::size_t first_over = off.over;
        const double first_largest = off.largest;
        int kept = 0;
        nlohmann::json dropped_because = nullptr;
        for (int round = 1; round <= 3 && off.over > 0; ++round) {
          Part::Saved before = part.save();  // a result and the sizing that made it
          lower_sizing(part, off.wanted, options);
          std::vector<std::string> warnings;
          std::string dropped;
          OffSource next;
          if (!remesh_and_verify(warnings, true)) {
            dropped = part.failures.front();
          } else if (next = measure_off_source(part, options); next.largest > 0.95 * off.largest) {
            dropped = fmt::format("the largest error went from {:.3g} to {:.3g} voxels", off.largest / part.voxel_size,
                                  next.largest / part.voxel_size);
          } else if (part.result.triangles.size() > budget) {
            dropped = fmt::format("{} triangles, over the budget of {}", part.result.triangles.size(), budget);
          }
          if (!dropped.empty()) {
            part.restore(std::move(before));
            part.failures.clear();
            dropped_because = fmt::format("round {}: {}", round, dropped);
            break;
          }
          part.warnings.insert(part.warnings.end(), warnings.begin(), warnings.end());
          kept = round;
          off = std::move(next);
        }
        part.report["remesh"]["refined_off_source"] = {
            {"first_triangles_over_tolerance", first_over},
            {"first_largest_error_voxels", first_largest / part.voxel_size},
            {"largest_error_voxels", off.largest / part.voxel_size},
            {"tolerance_voxels", sizing_bounds(part, options).tolerance / part.voxel_size},
            {"rounds_kept", kept},
            {"dropped", dropped_because}};
      }
      if (!ok) {
        part.warnings.push_back("remeshed again at half the edge length: the first result was not simulation ready (" +
                                part.failures.front() + ")");
        ok = process(part, 0.5, 0.5, options);
      }
      if (!ok && options.project_onto_source) {
        // Where two sheets of the source run closer than the edge length (thin walls), projecting
        // onto the source can fold the remesh through itself; the isosurface is free of that.
        part.warnings.push_back("remeshed onto the isosurface instead of the source: the finer result was not simulation "
                                "ready (" + part.failures.front() + ")");
        ConvertOptions onto_isosurface = options;
        onto_isosurface.project_onto_source = false;
        ok = process(part, 0.5, 0.5, onto_isosurface);
        part.report["remesh"]["fallback"] = "onto the isosurface";
      }
      if (!ok) {
        // Last resort: the isosurface itself, closed and free of self-intersections by construction,
        // with poorer triangles than a remesh.
        part.warnings.push_back("kept the unremeshed isosurface: remeshing did not give a simulation-ready surface (" +
                                part.failures.front() + ")");
        part.result = part.isosurface;
        part.remeshed = false;
        part.report["remesh"]["fallback"] = "isosurface";
        const auto t_verify = Clock::now();
        double tetgen = 0;
        verify_part(part, options.run_tetgen, &tetgen);
        add_seconds(0, seconds_since(t_verify), tetgen);
      }
    }
  });
  // Between parts: parts whose triangles still meet are remeshed finer near their contact.
  auto cross_part_pairs = [&](std::vector<std::size_t>& per_part, std::map<std::pair<Index, Index>, std::size_t>& touching) {
    sdf::TriangleSoup all;
    std::vector<Index> triangle_part;
    for (std::size_t i = 0; i < kept.size(); ++i) {
      append_soup(all, kept[i]->result);
      triangle_part.resize(all.triangles.size(), static_cast<Index>(i));
    }
    per_part.assign(kept.size(), 0);
    touching.clear();
    std::size_t total = 0;
    for (const auto& [a, b] : intersecting_triangle_pairs(all.points, all.triangles)) {
      const Index pa = triangle_part[a], pb = triangle_part[b];
      if (pa == pb) continue;
      ++per_part[pa];
      ++per_part[pb];
      ++touching[{std::min(pa, pb), std::max(pa, pb)}];
      ++total;
    }
    return total;
  };
  t0 = Clock::now();
  progress("verify", "between parts", 0.0);
  std::vector<std::size_t> cross_pairs;
  std::map<std::pair<Index, Index>, std::size_t> touching;
  std::size_t between = kept.size() > 1 ? cross_part_pairs(cross_pairs, touching) : 0;
  cross_pairs.resize(kept.size(), 0);
  for (int round = 1; between > 0 && round <= 2; ++round) {
    for (std::size_t i = 0; i < kept.size(); ++i) {
      if (cross_pairs[i] == 0) continue;
      kept[i]->warnings.push_back("remeshed again, finer where it meets another part");
      process(*kept[i], 1.0, std::pow(0.5, round), options);
    }
    between = cross_part_pairs(cross_pairs, touching);
  }
  verify_seconds += seconds_since(t0);

  // --- stage 2: UVs ------------------------------------------------------------------------------
  const uv::TransferMode uv_mode = uv::parse_transfer_mode(options.uv_transfer);
  double uv_tetgen_seconds = 0;  // TetGen on the cut surfaces, inside the UV stage's time
  if (uv_mode != uv::TransferMode::none) {
    t0 = Clock::now();
    const auto textures = diffuse_textures(source);
    std::vector<sdf::TriangleSoup> stage1(kept.size());
    for (std::size_t i = 0; i < kept.size(); ++i) stage1[i] = kept[i]->result;
    // Parts side by side: each part's transfer reads only its own surface, its source and the
    // (const) contact trees, and most of a cut runs on one core (sofa_teeth: 32 parts).
    std::vector<double> part_tetgen_seconds(kept.size(), 0.0);
    std::mutex progress_mutex;
    std::size_t parts_done = 0;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, kept.size(), 1), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        {
          const std::lock_guard<std::mutex> lock(progress_mutex);
          progress("uv", kept[i]->name, double(parts_done) / kept.size());
        }
        transfer_part_uvs(*kept[i], uv_mode, tri, options, texture_size(*kept[i], options, source, textures),
                          &part_tetgen_seconds[i]);
        const std::lock_guard<std::mutex> lock(progress_mutex);
        ++parts_done;
      }
    });
    for (const double s : part_tetgen_seconds) uv_tetgen_seconds += s;
    // The cut moved surfaces: parts that now meet another go back to their stage 1 surface with
    // island labelling (same positions as before, which were disjoint).
    if (uv_mode == uv::TransferMode::cut && kept.size() > 1) {
      between = cross_part_pairs(cross_pairs, touching);
      for (std::size_t i = 0; i < kept.size() && between > 0; ++i) {
        if (cross_pairs[i] == 0 || !kept[i]->uv) continue;
        kept[i]->warnings.push_back("UV cut: the cut surface met another part; fell back to island labelling");
        kept[i]->result = stage1[i];
        transfer_part_uvs(*kept[i], uv::TransferMode::island, tri, options,
                          texture_size(*kept[i], options, source, textures), &uv_tetgen_seconds);
      }
      if (between > 0) between = cross_part_pairs(cross_pairs, touching);
    }
    timings["uv_transfer"] = seconds_since(t0);
  }
  for (const auto& [pp, n] : touching)
    result.failures.push_back(fmt::format("parts '{}' and '{}' intersect ({} triangle pairs)", kept[pp.first]->name,
                                          kept[pp.second]->name, n));
  for (std::size_t i = 0; i < kept.size(); ++i) {
    Part& part = *kept[i];
    part.report["verification"]["intersecting_pairs_with_other_parts"] = cross_pairs[i];
    const bool ready = part.report["verification"]["simulation_ready"].get<bool>() && cross_pairs[i] == 0;
    part.report["verification"]["simulation_ready"] = ready;
    for (const std::string& f : part.failures) result.failures.push_back("part '" + part.name + "': " + f);
    for (const std::string& w : part.warnings) result.warnings.push_back("part '" + part.name + "': " + w);
  }
  timings["remesh"] = remesh_seconds;
  timings["verify"] = verify_seconds - tetgen_seconds;
  timings["tetgen"] = tetgen_seconds;

  // --- distance to the source ----------------------------------------------------------------
  t0 = Clock::now();
  progress("distance", "", 0.0);
  sdf::TriangleSoup whole_source;
  for (const auto& p : parts) append_soup(whole_source, p->source);
  const BoundingBox source_box = bounding_box(source);
  const double diagonal = source_box.diagonal().norm();
  const double source_edge = average_edge_length(source);
  double max_voxel = 0;
  for (Part* p : kept) max_voxel = std::max(max_voxel, p->voxel_size);
  for (Part* p : kept) {
    const TriangleBVH result_tree(p->result.points, p->result.triangles);
    p->report["distance_to_source"] = metrics::to_json(metrics::surface_distance(
        p->result.points, p->result.triangles, result_tree, p->source.points, p->source.triangles, *p->source_tree, diagonal,
        p->source_edge_length, 1.5 * p->voxel_size));
  }
  sdf::TriangleSoup all;
  for (Part* p : kept) append_soup(all, p->result);
  const TriangleBVH all_tree(all.points, all.triangles);
  const TriangleBVH whole_source_tree(whole_source.points, whole_source.triangles);
  const metrics::SurfaceDistance total_distance = metrics::surface_distance(
      all.points, all.triangles, all_tree, whole_source.points, whole_source.triangles, whole_source_tree, diagonal, source_edge, 1.5 * max_voxel);
  timings["distance"] = seconds_since(t0);

  // --- output mesh: one group per part, the part's material, no UVs (stage 2 adds them) --------
  Mesh& out = result.output;
  out.material_names = source.material_names;
  out.material_libraries = source.material_libraries;
  out.source_dir = source.source_dir;
  for (Part* p : kept) {
    const Index part_index = out.part_index(p->name);
    const Index offset = static_cast<Index>(out.points.size());
    std::vector<std::vector<Index>> uv_of_point(p->uv ? p->result.points.size() : 0);  // the part's vt per point
    out.points.insert(out.points.end(), p->result.points.begin(), p->result.points.end());
    OutputFigures& fig = result.figures;
    for (const Vec3& x : p->result.points)
      fig.point_distance.push_back(static_cast<float>(std::sqrt(p->source_tree->closest_point(x).squared_distance)));
    for (std::size_t f = 0; f < p->result.triangles.size(); ++f) {
      const Triangle& t = p->result.triangles[f];
      const bool measured = p->uv_fidelity && f < p->uv_fidelity->faces.size();
      fig.face_uv_error.push_back(measured ? p->uv_fidelity->faces[f].max_error : std::numeric_limits<float>::quiet_NaN());
      fig.face_density_ratio.push_back(measured ? p->uv_fidelity->faces[f].density_ratio : std::numeric_limits<float>::quiet_NaN());
      fig.face_created.push_back(p->uv && f < p->uv->created.size() ? p->uv->created[f] : 0);
      const Index pts[3] = {t[0] + offset, t[1] + offset, t[2] + offset};
      if (p->uv && p->uv->has_uv(f)) {
        // One `vt` per distinct UV of a point: a point on a seam gets one per side.
        Index uvi[3];
        for (int k = 0; k < 3; ++k) {
          const Vec2& u = p->uv->uvs[f][k];
          auto& list = uv_of_point[t[k]];
          auto it = std::find_if(list.begin(), list.end(), [&](Index i) { return out.uvs[i] == u; });
          if (it == list.end()) {
            list.push_back(static_cast<Index>(out.uvs.size()));
            out.uvs.push_back(u);
            it = list.end() - 1;
          }
          uvi[k] = *it;
        }
        out.add_face(pts, uvi, 3, part_index, p->material);
      } else {
        out.add_face(pts, nullptr, 3, part_index, p->material);
      }
    }
  }

  // --- volume mesh (--tet) -----------------------------------------------------------------------
  nlohmann::json tet_report;
  if (options.tetrahedralize && result.failures.empty()) {
    progress("tetrahedra", "", 0.0);
    tet::PartsTetResult tets = tet::tetrahedralize_parts(out, options.tet);
    for (const std::string& f : tets.failures) result.failures.push_back("tetrahedralization of part " + f);
    for (nlohmann::json& entry : tets.report["parts"])
      for (Part* p : kept)
        if (p->name == entry["name"]) p->report["tetrahedralization"] = entry;
    timings["tetrahedralize"] = tets.seconds;
    tet_report = {{"switches", tets.report["switches"]}, {"total", tets.report["total"]}};
    result.volume = std::move(tets.mesh);
  }

  // --- report ---------------------------------------------------------------------------------
  nlohmann::json& report = result.report;
  report["options"] = {{"resolution", options.resolution},
                       {"voxel_size", options.voxel_size},
                       {"band_voxels", options.band_voxels},
                       {"edge_length", options.edge_length},
                       {"adaptive", options.adaptive},
                       {"gradation", options.gradation},
                       {"remesh_iterations", options.remesh_iterations},
                       {"project_onto_source", options.project_onto_source},
                       {"merge", options.merge == MergeMode::all ? "all" : "none"},
                       {"clearance", options.clearance},
                       {"uv_transfer", options.uv_transfer},
                       {"texture_size", options.texture_size},
                       {"texture_clamps", options.texture_clamps},
                       {"uv_compare", options.compare_uv_modes},
                       {"snap_ratio", options.snap_ratio},
                       {"uv_jump_texels", options.uv_jump_texels},
                       {"uv_tolerance", options.uv_tolerance},
                       {"uv_samples", options.uv_samples}};
  report["parts"] = nlohmann::json::array();
  for (Part* p : kept) {
    nlohmann::json j = p->report;
    j["name"] = p->name;
    j["source_triangles"] = p->source.triangles.size();
    j["source_average_edge_length"] = p->source_edge_length;
    report["parts"].push_back(j);
  }
  std::size_t triangles = 0, self_total = 0;
  for (Part* p : kept) {
    triangles += p->result.triangles.size();
    self_total += p->report["verification"]["self_intersecting_pairs"].get<std::size_t>();
  }
  std::vector<metrics::UVFidelity> fidelities;
  for (Part* p : kept)
    if (p->uv_fidelity) fidelities.push_back(*p->uv_fidelity);
  report["total"] = {{"parts", kept.size()},
                     {"triangles", triangles},
                     {"disjoint_subtractions", subtractions},
                     {"disjoint_resamplings", resamplings},
                     {"self_intersecting_pairs", self_total},
                     {"intersecting_pairs_between_parts", between},
                     {"distance_to_source", metrics::to_json(total_distance)},
                     {"simulation_ready", result.failures.empty()}};
  if (!fidelities.empty()) report["total"]["uv_fidelity"] = metrics::to_json(metrics::merge(fidelities));
  for (const char* baseline : {"nearest", "island"}) {
    std::vector<metrics::UVFidelity> of_parts;
    for (Part* p : kept)
      if (const auto it = p->uv_baselines.find(baseline); it != p->uv_baselines.end()) of_parts.push_back(it->second);
    if (!of_parts.empty()) report["total"]["uv_comparison"][baseline] = metrics::to_json(metrics::merge(of_parts));
  }
  if (!tet_report.is_null()) report["total"]["tetrahedralization"] = tet_report;
  timings["total"] = seconds_since(t_start);
  report["timings"] = timings;
  rusage usage{};
  ::getrusage(RUSAGE_SELF, &usage);
  report["memory"] = {{"estimated_voxel_bytes", estimated_voxel_bytes},
                      {"limit_bytes", max_memory},
                      {"peak_resident_bytes", static_cast<std::size_t>(usage.ru_maxrss) * 1024}};
  report["warnings"] = result.warnings;
  report["failures"] = result.failures;
  return result;
}

}  // namespace simready::pipeline
