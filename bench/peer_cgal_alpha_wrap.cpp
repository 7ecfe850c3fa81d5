// Peer baseline for bench/run_all.sh: CGAL 5.5's own route to a watertight remeshed surface,
// alpha_wrap_3 (Portaneri et al., "Alpha Wrapping with an Offset", SIGGRAPH 2022) followed by
// Polygon_mesh_processing::isotropic_remeshing, per part, at the voxel size simready would use.
// UVs are lost (neither step carries them). The output goes through `simready check` like any
// other tool's.
//
//   peer_cgal_alpha_wrap IN OUT.obj [--resolution N] [--alpha-voxels A] [--offset-voxels O]
//                        [--edge-length L] [--iterations K]
// Prints one JSON object: per-part and total seconds for the wrap and the remesh.
#include "simready/error.hpp"
#include "simready/io/read_mesh.hpp"
#include "simready/io/write_mesh.hpp"
#include "simready/mesh/triangulate.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/alpha_wrap_3.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <string>

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

int usage() {
  std::cerr << "usage: peer_cgal_alpha_wrap IN OUT.obj [--resolution N] [--alpha-voxels A] [--offset-voxels O] "
               "[--edge-length L] [--iterations K]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace simready;
  if (argc < 3) return usage();
  const std::string in = argv[1], out = argv[2];
  double resolution = 256, alpha_voxels = 2, offset_voxels = 0.5, edge_length = 0;
  int iterations = 10;
  for (int i = 3; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    const double value = std::atof(argv[i + 1]);
    if (key == "--resolution") resolution = value;
    else if (key == "--alpha-voxels") alpha_voxels = value;
    else if (key == "--offset-voxels") offset_voxels = value;
    else if (key == "--edge-length") edge_length = value;
    else if (key == "--iterations") iterations = static_cast<int>(value);
    else return usage();
    if (!(value > 0)) return usage();
  }
  try {
    const Mesh source = triangulate(io::read_mesh(in));
    Mesh result;
    nlohmann::json report = {{"tool", "CGAL 5.5 alpha_wrap_3 + isotropic_remeshing"}, {"parts", nlohmann::json::array()}};
    double wrap_total = 0, remesh_total = 0;
    for (Index part = 0; part < source.part_names.size(); ++part) {
      std::vector<Point> points;
      std::vector<std::array<std::size_t, 3>> faces;
      std::vector<Index> remap(source.points.size(), kNone);
      BoundingBox box;
      for (std::size_t f = 0; f < source.num_faces(); ++f) {
        if (source.face_part[f] != part) continue;
        std::array<std::size_t, 3> face;
        for (int k = 0; k < 3; ++k) {
          const Index p = source.corner_point[source.face_begin(f) + k];
          if (remap[p] == kNone) {
            remap[p] = static_cast<Index>(points.size());
            points.emplace_back(source.points[p].x(), source.points[p].y(), source.points[p].z());
            box.extend(source.points[p]);
          }
          face[k] = remap[p];
        }
        faces.push_back(face);
      }
      if (faces.empty()) continue;
      const double voxel = box.diagonal().maxCoeff() / resolution;
      SurfaceMesh wrap;
      auto t0 = std::chrono::steady_clock::now();
      CGAL::alpha_wrap_3(points, faces, alpha_voxels * voxel, offset_voxels * voxel, wrap);
      const double wrap_seconds = seconds_since(t0);
      // simready's default edge length: the source's average, within one to eight voxels.
      double length = edge_length;
      if (length <= 0) length = std::clamp(average_edge_length(source, part), voxel, 8 * voxel);
      t0 = std::chrono::steady_clock::now();
      PMP::isotropic_remeshing(CGAL::faces(wrap), length, wrap, CGAL::parameters::number_of_iterations(iterations));
      const double remesh_seconds = seconds_since(t0);
      wrap_total += wrap_seconds;
      remesh_total += remesh_seconds;
      report["parts"].push_back({{"name", source.part_names[part]},
                                 {"alpha", alpha_voxels * voxel},
                                 {"offset", offset_voxels * voxel},
                                 {"edge_length", length},
                                 {"triangles", wrap.number_of_faces()},
                                 {"wrap_seconds", wrap_seconds},
                                 {"remesh_seconds", remesh_seconds}});
      const Index out_part = result.part_index(source.part_names[part]);
      std::vector<Index> index(wrap.number_of_vertices() + wrap.number_of_removed_vertices(), kNone);
      for (auto v : wrap.vertices()) {
        index[v.idx()] = static_cast<Index>(result.points.size());
        const Point& p = wrap.point(v);
        result.points.emplace_back(p.x(), p.y(), p.z());
      }
      for (auto f : wrap.faces()) {
        Index corners[3];
        int k = 0;
        for (auto v : CGAL::vertices_around_face(wrap.halfedge(f), wrap)) corners[k++] = index[v.idx()];
        result.add_face(corners, nullptr, 3, out_part, kNone);
      }
    }
    io::write_obj(result, out);
    report["wrap_seconds"] = wrap_total;
    report["remesh_seconds"] = remesh_total;
    report["seconds"] = wrap_total + remesh_total;
    std::cout << report.dump(2) << "\n";
  } catch (const InputError& e) {
    std::cerr << "peer_cgal_alpha_wrap: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "peer_cgal_alpha_wrap: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
