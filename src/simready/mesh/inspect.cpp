#include "simready/mesh/inspect.hpp"

#include "simready/mesh/intersections.hpp"
#include "simready/mesh/triangulate.hpp"
#include "simready/mesh/weld.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <numeric>
#include <set>

namespace simready {
namespace {

/// Faces, polygon sizes, materials, edge lengths and bounding box of the faces of \p part.
void count_faces(const Mesh& mesh, Index part, DefectReport& r) {
  std::set<Index> materials;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    if (part != kNone && mesh.face_part[f] != part) continue;
    ++r.faces;
    const Index n = mesh.face_size(f);
    r.triangles += n - 2;
    if (n == 4) ++r.quads;
    if (n > 4) ++r.ngons;
    if (!mesh.face_has_uv(f)) ++r.faces_without_uv;
    if (mesh.face_material[f] != kNone) materials.insert(mesh.face_material[f]);
    for (Index c = mesh.face_begin(f); c < mesh.face_end(f); ++c) r.bbox.extend(mesh.points[mesh.corner_point[c]]);
  }
  for (Index m : materials) r.materials.push_back(mesh.material_names[m]);
  r.average_edge_length = average_edge_length(mesh, part);
}

/// Faces whose set of points (after mapping through \p rep) repeats an earlier face's, per face.
std::vector<char> duplicate_face_flags(const Mesh& mesh, const std::vector<Index>& rep) {
  std::vector<std::pair<std::vector<Index>, Index>> keys(mesh.num_faces());
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    auto& key = keys[f].first;
    for (Index c = mesh.face_begin(f); c < mesh.face_end(f); ++c) key.push_back(rep[mesh.corner_point[c]]);
    std::sort(key.begin(), key.end());
    keys[f].second = f;
  }
  std::sort(keys.begin(), keys.end());
  std::vector<char> dup(mesh.num_faces(), 0);
  for (std::size_t i = 1; i < keys.size(); ++i)
    if (keys[i].first == keys[i - 1].first) dup[keys[i].second] = 1;
  return dup;
}

void add_welded_topology(const std::vector<Triangle>& welded, std::size_t num_points, DefectReport& r) {
  const TopologyStats w = analyze_topology(welded, num_points);
  r.welded_boundary_edges = w.boundary_edges;
  r.welded_boundary_loops = w.boundary_loops;
  r.welded_non_manifold_edges = w.non_manifold_edges;
  r.welded_non_manifold_vertices = w.non_manifold_vertices;
  r.welded_components = w.components;
}

nlohmann::json report_json(const DefectReport& r) {
  const TopologyStats& t = r.topology;
  nlohmann::json j;
  j["name"] = r.name;
  j["points"] = r.points;
  j["faces"] = r.faces;
  j["triangles"] = r.triangles;
  j["quads"] = r.quads;
  j["ngons"] = r.ngons;
  j["materials"] = r.materials;
  j["components"] = t.components;
  j["edges"] = t.edges;
  j["boundary_edges"] = t.boundary_edges;
  j["boundary_loops"] = t.boundary_loops;
  j["non_manifold_edges"] = t.non_manifold_edges;
  j["non_manifold_vertices"] = t.non_manifold_vertices;
  j["inconsistently_oriented_edges"] = t.inconsistent_edges;
  j["degenerate_triangles"] = r.degenerate_triangles;
  j["duplicate_faces"] = r.duplicate_faces;
  j["coincident_faces"] = r.coincident_faces;
  j["duplicated_positions"] = r.duplicated_positions;
  j["unreferenced_points"] = t.unreferenced_points;
  j["self_intersecting_pairs"] = r.self_intersecting_pairs;
  j["intersecting_pairs_with_other_parts"] = r.intersecting_pairs_with_other_parts;
  j["euler_characteristic"] = t.euler_characteristic;
  j["genus"] = t.genus ? nlohmann::json(*t.genus) : nlohmann::json(nullptr);
  j["welded"] = {{"components", r.welded_components},
                 {"boundary_edges", r.welded_boundary_edges},
                 {"boundary_loops", r.welded_boundary_loops},
                 {"non_manifold_edges", r.welded_non_manifold_edges},
                 {"non_manifold_vertices", r.welded_non_manifold_vertices}};
  j["uv"] = {{"faces_without_uv", r.faces_without_uv},
             {"triangles_with_uv", r.uv.triangles_with_uv},
             {"islands", r.uv.islands},
             {"uv_space_islands", r.uv.uv_space_islands},
             {"seam_edges", r.uv.seam_edges},
             {"zero_area_uv_triangles", r.uv.zero_area_uv_triangles},
             {"flipped_uv_triangles", r.uv.flipped_uv_triangles},
             {"mirrored_islands", r.uv.mirrored_islands},
             {"corners_outside_unit_square", r.uv.corners_outside_unit_square},
             {"min", {r.uv.uv_min.x(), r.uv.uv_min.y()}},
             {"max", {r.uv.uv_max.x(), r.uv.uv_max.y()}}};
  if (r.bbox.empty()) {
    j["bbox"] = nullptr;
  } else {
    j["bbox"] = {{"min", {r.bbox.min.x(), r.bbox.min.y(), r.bbox.min.z()}},
                 {"max", {r.bbox.max.x(), r.bbox.max.y(), r.bbox.max.z()}},
                 {"diagonal", r.bbox.diagonal().norm()}};
  }
  j["average_edge_length"] = r.average_edge_length;
  return j;
}

}  // namespace

InspectReport inspect(const Mesh& mesh, const std::string& file_name) {
  const auto t0 = std::chrono::steady_clock::now();
  InspectReport report;
  report.file = file_name;

  std::vector<Index> triangle_face;
  const Mesh tri = triangulate(mesh, &triangle_face);
  const std::vector<Triangle> triangles = mesh_triangles(tri);
  const std::vector<Index> rep = coincident_point_map(mesh);
  std::vector<Triangle> welded = triangles;
  for (Triangle& t : welded)
    for (Index& p : t) p = rep[p];

  const std::vector<char> degenerate = degenerate_triangles(mesh.points, triangles);
  std::vector<Index> identity(mesh.points.size());
  std::iota(identity.begin(), identity.end(), Index{0});
  const std::vector<char> duplicate = duplicate_face_flags(mesh, identity);
  const std::vector<char> coincident = duplicate_face_flags(mesh, rep);
  const auto pairs = intersecting_triangle_pairs(mesh.points, welded);

  const std::size_t num_parts = mesh.part_names.size();
  std::vector<std::size_t> self_pairs(num_parts, 0), cross_pairs(num_parts, 0);
  std::size_t total_self = 0, total_cross = 0;
  for (const auto& [i, j] : pairs) {
    const Index pi = tri.face_part[i], pj = tri.face_part[j];
    if (pi == pj) {
      ++self_pairs[pi];
      ++total_self;
    } else {
      ++cross_pairs[pi];
      ++cross_pairs[pj];
      ++total_cross;
    }
  }

  auto fill = [&](Index part, DefectReport& r) {
    r.name = part == kNone ? std::string("(total)") : mesh.part_names[part];
    count_faces(mesh, part, r);
    std::vector<Triangle> own, own_welded;
    std::vector<char> point_used(mesh.points.size(), 0);
    for (std::size_t t = 0; t < triangles.size(); ++t) {
      if (part != kNone && tri.face_part[t] != part) continue;
      own.push_back(triangles[t]);
      own_welded.push_back(welded[t]);
      r.degenerate_triangles += degenerate[t];
      for (Index p : triangles[t]) point_used[p] = 1;
    }
    r.topology = analyze_topology(own, mesh.points.size());
    add_welded_topology(own_welded, mesh.points.size(), r);
    for (std::size_t f = 0; f < mesh.num_faces(); ++f)
      if (part == kNone || mesh.face_part[f] == part) {
        r.duplicate_faces += duplicate[f];
        r.coincident_faces += coincident[f] && !duplicate[f];
      }
    for (Index p = 0; p < mesh.points.size(); ++p) {
      r.points += point_used[p];
      if (rep[p] != p && (part == kNone || point_used[p])) ++r.duplicated_positions;
    }
    r.uv = analyze_uv_charts(tri, part);
  };

  fill(kNone, report.total);
  // A part's unreferenced-point count is meaningless (the points belong to other parts).
  report.total.self_intersecting_pairs = total_self;
  report.total.intersecting_pairs_with_other_parts = total_cross;
  for (Index p = 0; p < num_parts; ++p) {
    DefectReport r;
    fill(p, r);
    if (r.faces == 0) continue;
    r.topology.unreferenced_points = 0;
    r.self_intersecting_pairs = self_pairs[p];
    r.intersecting_pairs_with_other_parts = cross_pairs[p];
    report.parts.push_back(std::move(r));
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

nlohmann::json to_json(const InspectReport& report) {
  nlohmann::json j;
  j["file"] = report.file;
  j["seconds"] = report.seconds;
  j["total"] = report_json(report.total);
  j["total"]["parts"] = report.parts.size();
  j["parts"] = nlohmann::json::array();
  for (const DefectReport& r : report.parts) j["parts"].push_back(report_json(r));
  return j;
}

std::string format_report(const InspectReport& report) {
  const DefectReport& r = report.total;
  const TopologyStats& t = r.topology;
  std::string out;
  auto row = [&](const std::string& label, const std::string& value) { out += fmt::format("  {:<34} {}\n", label, value); };
  auto num = [](std::size_t v) { return std::to_string(v); };
  out += fmt::format("simready inspect: {}  ({:.2f} s)\n", report.file, report.seconds);
  row("points (referenced)", num(r.points));
  row("faces", fmt::format("{}  ({} triangles after triangulation; {} quads, {} n-gons)", r.faces, r.triangles, r.quads, r.ngons));
  row("parts", num(report.parts.size()));
  row("materials", r.materials.empty() ? std::string("none") : fmt::format("{}  ({})", r.materials.size(), fmt::join(r.materials, ", ")));
  row("connected components", num(t.components));
  row("boundary edges / loops (holes)", fmt::format("{} / {}", t.boundary_edges, t.boundary_loops));
  row("non-manifold edges / vertices", fmt::format("{} / {}", t.non_manifold_edges, t.non_manifold_vertices));
  row("inconsistently oriented edges", num(t.inconsistent_edges));
  row("degenerate (zero-area) triangles", num(r.degenerate_triangles));
  row("duplicate faces", fmt::format("{} on the same points, {} more on the same positions", r.duplicate_faces, r.coincident_faces));
  row("duplicated positions", num(r.duplicated_positions));
  row("unreferenced points", num(t.unreferenced_points));
  row("self-intersecting triangle pairs", fmt::format("{} within parts, {} between parts", r.self_intersecting_pairs,
                                                       r.intersecting_pairs_with_other_parts));
  row("Euler characteristic / genus", fmt::format("{} / {}", t.euler_characteristic, t.genus ? std::to_string(*t.genus) : "undefined (non-manifold or non-orientable)"));
  row("after welding coincident positions", fmt::format("{} components, {} boundary edges in {} loops, {} non-manifold edges, {} non-manifold vertices",
                                                        r.welded_components, r.welded_boundary_edges, r.welded_boundary_loops,
                                                        r.welded_non_manifold_edges, r.welded_non_manifold_vertices));
  row("UV charts / seam edges", fmt::format("{} / {}  ({} islands in UV space)", r.uv.islands, r.uv.seam_edges, r.uv.uv_space_islands));
  row("faces without UVs", num(r.faces_without_uv));
  row("zero-area / flipped UV triangles", fmt::format("{} / {}  ({} mirrored islands)", r.uv.zero_area_uv_triangles,
                                                      r.uv.flipped_uv_triangles, r.uv.mirrored_islands));
  if (r.uv.triangles_with_uv > 0)
    row("UV range", fmt::format("[{:.4g}, {:.4g}] x [{:.4g}, {:.4g}]  ({} corners outside [0,1]^2)", r.uv.uv_min.x(), r.uv.uv_max.x(),
                                r.uv.uv_min.y(), r.uv.uv_max.y(), r.uv.corners_outside_unit_square));
  if (!r.bbox.empty())
    row("bounding box", fmt::format("[{:.6g} {:.6g} {:.6g}] .. [{:.6g} {:.6g} {:.6g}]  (diagonal {:.6g})", r.bbox.min.x(), r.bbox.min.y(),
                                    r.bbox.min.z(), r.bbox.max.x(), r.bbox.max.y(), r.bbox.max.z(), r.bbox.diagonal().norm()));
  row("average edge length", fmt::format("{:.6g}", r.average_edge_length));

  out += "\nper part:\n";
  out += fmt::format("  {:<28} {:>8} {:>6} {:>7} {:>6} {:>5} {:>5} {:>6} {:>6} {:>7} {:>6} {:>6}\n", "part", "tris", "comps", "b.edges", "holes",
                     "nm-e", "nm-v", "SI", "x-part", "islands", "seams", "no-UV");
  for (const DefectReport& p : report.parts) {
    std::string name = p.name.size() > 28 ? p.name.substr(0, 25) + "..." : p.name;
    out += fmt::format("  {:<28} {:>8} {:>6} {:>7} {:>6} {:>5} {:>5} {:>6} {:>6} {:>7} {:>6} {:>6}\n", name, p.triangles,
                       p.topology.components, p.topology.boundary_edges, p.topology.boundary_loops, p.topology.non_manifold_edges,
                       p.topology.non_manifold_vertices, p.self_intersecting_pairs, p.intersecting_pairs_with_other_parts,
                       p.uv.islands, p.uv.seam_edges, p.faces_without_uv);
  }
  return out;
}

}  // namespace simready
