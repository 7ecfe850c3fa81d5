#include "simready/tet/tetrahedralize.hpp"

#include "simready/mesh/triangulate.hpp"

#include <fmt/format.h>

#include <chrono>
#include <limits>

namespace simready::tet {

PartsTetResult tetrahedralize_parts(const Mesh& surface, const TetOptions& options) {
  PartsTetResult result;
  const auto t0 = std::chrono::steady_clock::now();
  const Mesh tri = triangulate(surface);
  result.report["switches"] = tetgen_switches(options);
  result.report["parts"] = nlohmann::json::array();
  for (Index part = 0; part < tri.part_names.size(); ++part) {
    const std::string& name = tri.part_names[part];
    // The part's own points, compact and in their order in the surface (TetGen's result depends
    // on the order; this is the order the verification of convert used), with one UV each.
    std::vector<Index> local(tri.points.size(), kNone);
    for (std::size_t f = 0; f < tri.num_faces(); ++f)
      if (tri.face_part[f] == part)
        for (Index c = tri.face_begin(f); c < tri.face_end(f); ++c) local[tri.corner_point[c]] = 0;
    std::vector<Vec3> points;
    for (std::size_t p = 0; p < tri.points.size(); ++p)
      if (local[p] == 0) {
        local[p] = static_cast<Index>(points.size());
        points.push_back(tri.points[p]);
      }
    std::vector<Vec2> uvs(points.size(), Vec2::Constant(std::numeric_limits<double>::quiet_NaN()));
    std::vector<Triangle> triangles;
    bool any_uv = false;
    for (std::size_t f = 0; f < tri.num_faces(); ++f) {
      if (tri.face_part[f] != part) continue;
      Triangle t;
      for (int k = 0; k < 3; ++k) {
        const Index c = tri.face_begin(f) + k;
        t[k] = local[tri.corner_point[c]];
        if (tri.corner_uv[c] != kNone && std::isnan(uvs[t[k]].x())) {
          uvs[t[k]] = tri.uvs[tri.corner_uv[c]];
          any_uv = true;
        }
      }
      triangles.push_back(t);
    }
    if (triangles.empty()) continue;
    nlohmann::json entry = {{"name", name}, {"surface_triangles", triangles.size()}};
    const TopologyStats topo = analyze_topology(triangles, points.size());
    std::string refused;
    if (topo.boundary_edges || topo.non_manifold_edges || topo.non_manifold_vertices || topo.inconsistent_edges ||
        topo.collapsed_triangles)
      refused = fmt::format("not a closed, consistently oriented 2-manifold ({} open, {} non-manifold and {} "
                            "inconsistently oriented edges, {} non-manifold vertices); run `simready convert` first",
                            topo.boundary_edges, topo.non_manifold_edges, topo.inconsistent_edges,
                            topo.non_manifold_vertices);
    else if (enclosed_volume(points, triangles) <= 0)
      refused = "oriented inward or encloses no volume";
    TetResult tets;
    if (refused.empty()) {
      tets = tetrahedralize_surface(points, triangles, options);
      if (!tets.ok) refused = "TetGen refused it: " + tets.message;
    }
    entry["seconds"] = tets.seconds;
    if (!refused.empty()) {
      entry["ok"] = false;
      entry["message"] = refused;
      result.failures.push_back(name + ": " + refused);
      result.report["parts"].push_back(entry);
      continue;
    }
    tets.mesh.region_names = {name};
    if (any_uv) {
      tets.mesh.point_uv.assign(tets.mesh.points.size(), Vec2::Constant(std::numeric_limits<double>::quiet_NaN()));
      std::copy(uvs.begin(), uvs.end(), tets.mesh.point_uv.begin());
    }
    const TetQuality q = measure_tet_quality(tets.mesh);
    entry["ok"] = true;
    entry["quality"] = to_json(q);
    entry["tets_per_second"] = tets.seconds > 0 ? q.tets / tets.seconds : 0.0;
    result.report["parts"].push_back(entry);
    result.mesh.append(tets.mesh);
  }
  const TetQuality total = measure_tet_quality(result.mesh);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  result.report["total"] = to_json(total);
  result.report["total"]["parts"] = result.mesh.region_names.size();
  result.report["seconds"] = result.seconds;
  return result;
}

}  // namespace simready::tet
