#include "simready/pipeline/check.hpp"

#include "simready/error.hpp"
#include "simready/io/textures.hpp"
#include "simready/mesh/intersections.hpp"
#include "simready/mesh/triangle_bvh.hpp"
#include "simready/mesh/triangulate.hpp"
#include "simready/mesh/weld.hpp"
#include "simready/metrics/surface_distance.hpp"
#include "simready/metrics/uv_fidelity.hpp"
#include "simready/pipeline/verify.hpp"
#include "simready/uv/source_atlas.hpp"
#include "simready/uv/transfer.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>

namespace simready::pipeline {
namespace {

/// One part of a triangle mesh with its own point numbering and its corner UVs.
struct PartSurface {
  std::vector<Vec3> points;
  std::vector<Triangle> triangles;
  std::vector<std::array<Vec2, 3>> uvs;  ///< NaN without UVs
  Index material = kNone;                ///< of its first face
};

PartSurface extract_part(const Mesh& tri, Index part) {
  PartSurface s;
  std::vector<Index> remap(tri.points.size(), kNone);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t f = 0; f < tri.num_faces(); ++f) {
    if (tri.face_part[f] != part) continue;
    if (s.triangles.empty()) s.material = tri.face_material[f];
    Triangle t;
    std::array<Vec2, 3> uv;
    for (int k = 0; k < 3; ++k) {
      const Index c = tri.face_begin(f) + k, p = tri.corner_point[c];
      if (remap[p] == kNone) {
        remap[p] = static_cast<Index>(s.points.size());
        s.points.push_back(tri.points[p]);
      }
      t[k] = remap[p];
      uv[k] = tri.face_has_uv(f) ? tri.uvs[tri.corner_uv[c]] : Vec2(nan, nan);
    }
    s.triangles.push_back(t);
    s.uvs.push_back(uv);
  }
  return s;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

CheckResult check(const Mesh& result_in, const Mesh* source, const CheckOptions& options) {
  if (result_in.num_faces() == 0) throw InputError("check", "the mesh has no faces");
  const auto t_start = std::chrono::steady_clock::now();
  Mesh result = triangulate(result_in);
  const std::size_t welded = weld_points(result);
  CheckResult out;
  nlohmann::json& report = out.report;
  report["welded_points"] = welded;
  report["parts"] = nlohmann::json::array();

  // The source: one soup and tree for distances, one atlas for UVs.
  std::unique_ptr<Mesh> tri_source;
  std::unique_ptr<TriangleBVH> source_tree;
  double diagonal = 0, source_edge = 0, voxel = 0;
  std::map<std::string, std::string> textures;
  if (source) {
    tri_source = std::make_unique<Mesh>(triangulate(*source));
    std::vector<Triangle> triangles;
    for (std::size_t f = 0; f < tri_source->num_faces(); ++f) {
      const Index c = tri_source->face_begin(f);
      triangles.push_back({tri_source->corner_point[c], tri_source->corner_point[c + 1], tri_source->corner_point[c + 2]});
    }
    source_tree = std::make_unique<TriangleBVH>(tri_source->points, std::move(triangles));
    const BoundingBox box = bounding_box(*source);
    diagonal = box.diagonal().norm();
    voxel = box.diagonal().maxCoeff() / 256;
    source_edge = average_edge_length(*source);
    textures = diffuse_textures(*source);
  }

  std::vector<PartSurface> parts;
  std::vector<metrics::UVFidelity> fidelities;
  std::size_t triangles_total = 0;
  bool ready = true;
  std::vector<std::string> failures;
  for (Index p = 0; p < result.part_names.size(); ++p) {
    PartSurface s = extract_part(result, p);
    if (s.triangles.empty()) continue;
    nlohmann::json j;
    j["name"] = result.part_names[p];
    const SurfaceVerification v = verify_surface(s.points, s.triangles, options.run_tetgen);
    j["verification"] = v.verification;
    j["quality"] = v.quality;
    for (const std::string& f : v.failures) failures.push_back("part '" + result.part_names[p] + "': " + f);
    ready = ready && v.ready();
    triangles_total += s.triangles.size();
    if (source) {
      const TriangleBVH tree(s.points, s.triangles);
      j["distance_to_source"] = metrics::to_json(metrics::surface_distance(s.points, s.triangles, tree, source_tree->points(),
                                                                           source_tree->triangles(), *source_tree, diagonal,
                                                                           source_edge, 1.5 * voxel));
      const bool has_uv = std::any_of(s.uvs.begin(), s.uvs.end(), [](const auto& u) { return !std::isnan(u[0].x()); });
      if (has_uv && !tri_source->uvs.empty()) {
        // UVs against the source part of the same name (as convert measures its parts), else
        // against the whole source.
        std::vector<Index> source_parts;
        for (Index q = 0; q < tri_source->part_names.size(); ++q)
          if (tri_source->part_names[q] == result.part_names[p]) source_parts = {q};
        j["uv_source_parts"] = source_parts.empty() ? "all" : result.part_names[p];
        if (source_parts.empty()) {
          source_parts.resize(tri_source->part_names.size());
          std::iota(source_parts.begin(), source_parts.end(), Index(0));
        }
        const auto atlas = std::make_unique<uv::SourceAtlas>(*tri_source, source_parts);
        uv::UVSurface surface;
        surface.points = s.points;
        surface.triangles = s.triangles;
        surface.uvs = s.uvs;
        surface.chart.assign(s.triangles.size(), kNone);
        // Surface stage 1 created (farther than two voxels from every source face, or facing away
        // from its closest one), as convert flags it: its figures are reported apart.
        uv::flag_created(*atlas, surface, 2 * voxel);
        metrics::UVFidelityOptions fo;
        std::array<double, 2> texels{1024, 1024};
        if (options.texture_size > 0) {
          texels = {options.texture_size, options.texture_size};
        } else if (s.material != kNone && s.material < result.material_names.size()) {
          const auto it = textures.find(result.material_names[s.material]);
          if (it != textures.end())
            if (const auto size = image_size(it->second)) texels = {double((*size)[0]), double((*size)[1])};
        }
        fo.texture_width = texels[0];
        fo.texture_height = texels[1];
        fo.match_tolerance = options.match_tolerance > 0 ? options.match_tolerance : 0.25 * voxel;
        fo.texture_repeats = !options.texture_clamps;
        fo.random_samples_per_face = options.uv_samples;
        fidelities.push_back(metrics::measure_uv_fidelity(*atlas, surface, fo));
        j["uv"] = {{"fidelity", metrics::to_json(fidelities.back())}};
      }
    }
    report["parts"].push_back(j);
    parts.push_back(std::move(s));
  }

  // Intersections between parts.
  std::vector<Vec3> all_points;
  std::vector<Triangle> all_triangles;
  std::vector<Index> triangle_part;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const Index offset = static_cast<Index>(all_points.size());
    all_points.insert(all_points.end(), parts[i].points.begin(), parts[i].points.end());
    for (Triangle t : parts[i].triangles) {
      for (Index& q : t) q += offset;
      all_triangles.push_back(t);
      triangle_part.push_back(static_cast<Index>(i));
    }
  }
  std::size_t between = 0;
  if (parts.size() > 1) {
    std::vector<std::size_t> per_part(parts.size(), 0);
    for (const auto& [a, b] : intersecting_triangle_pairs(all_points, all_triangles))
      if (triangle_part[a] != triangle_part[b]) ++between, ++per_part[triangle_part[a]], ++per_part[triangle_part[b]];
    for (std::size_t i = 0; i < parts.size(); ++i) report["parts"][i]["verification"]["intersecting_pairs_with_other_parts"] = per_part[i];
    if (between > 0) failures.push_back(std::to_string(between) + " triangle pairs of different parts intersect");
  }
  ready = ready && between == 0 && !parts.empty();
  report["total"] = {{"parts", parts.size()},
                     {"triangles", triangles_total},
                     {"intersecting_pairs_between_parts", between},
                     {"simulation_ready", ready}};
  if (source && !all_triangles.empty()) {
    const TriangleBVH tree(all_points, all_triangles);
    report["total"]["distance_to_source"] = metrics::to_json(metrics::surface_distance(
        all_points, all_triangles, tree, source_tree->points(), source_tree->triangles(), *source_tree, diagonal, source_edge, 1.5 * voxel));
  }
  if (!fidelities.empty()) report["total"]["uv_fidelity"] = metrics::to_json(metrics::merge(fidelities));
  report["failures"] = failures;
  report["seconds"] = seconds_since(t_start);
  out.simulation_ready = ready;
  return out;
}

}  // namespace simready::pipeline
