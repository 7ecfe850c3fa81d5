// Our remesher (simready::remesh, Botsch & Kobbelt 2004 with Dunyach 2013 sizing) against CGAL 5.5
// Polygon_mesh_processing::isotropic_remeshing on the same inputs, target length and iteration
// count. Both project onto the input surface (CGAL through its AABB tree, ours through
// ReferenceSurface, a TriangleBVH), both single-threaded. Counters: output triangles, smallest angle, the
// share of angles >= 25 degrees (the TetGen-readiness bar) and the largest distance from the output to the
// input (dist_max_pct: % of the bbox diagonal; rsd_max: over the input's mean edge length).
//
// The femur and makehuman body cases remesh the clean source itself, with no voxels in between: they
// show how close an isotropic remesh of that density can come to those sources at all (issue 3 asks
// for 0.1% of the diagonal and RSD 0.10 after stage 1).
#include "simready/io/read_mesh.hpp"
#include "simready/mesh/topology.hpp"
#include "simready/mesh/triangulate.hpp"
#include "simready/mesh/triangle_bvh.hpp"
#include "simready/mesh/weld.hpp"
#include "simready/metrics/surface_distance.hpp"
#include "simready/remesh/remesh.hpp"
#include "../tests/shapes.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Surface_mesh.h>

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>

namespace {

using simready::Index;
using simready::Triangle;
using simready::TriangleSurface;
using simready::Vec3;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;
namespace PMP = CGAL::Polygon_mesh_processing;

constexpr int kIterations = 10;

std::filesystem::path data_dir() {
  if (const char* env = std::getenv("SIMREADY_DATA_DIR"); env && *env) return env;
  return SIMREADY_DEFAULT_DATA_DIR;
}

/// Geodesic sphere with 20 n^2 triangles (n = 50: 50,000).
TriangleSurface icosphere(int n) { return simready::test::as<TriangleSurface>(simready::test::geodesic_sphere(n)); }

double mean_edge_length(const TriangleSurface& s) {
  double sum = 0;
  for (const Triangle& t : s.triangles)
    for (int i = 0; i < 3; ++i) sum += (s.points[t[i]] - s.points[t[(i + 1) % 3]]).norm();
  return sum / (3.0 * s.triangles.size());
}

struct Quality {
  double min_angle = 180, pct_ge_25 = 0;
};

Quality quality(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles) {
  Quality q;
  std::size_t good = 0;
  for (const Triangle& t : triangles)
    for (int i = 0; i < 3; ++i) {
      const Vec3 a = points[t[(i + 1) % 3]] - points[t[i]], b = points[t[(i + 2) % 3]] - points[t[i]];
      const double deg = std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / M_PI;
      q.min_angle = std::min(q.min_angle, deg);
      good += deg >= 25;
    }
  q.pct_ge_25 = 100.0 * good / (3.0 * triangles.size());
  return q;
}

void report(benchmark::State& state, const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
            const TriangleSurface& input, double length) {
  const Quality q = quality(points, triangles);
  const simready::TriangleBVH out_tree(points, triangles), in_tree(input.points, input.triangles);
  simready::BoundingBox box;
  for (const Vec3& p : input.points) box.extend(p);
  const double diagonal = box.diagonal().norm();
  const simready::metrics::SurfaceDistance d =
      simready::metrics::surface_distance(points, triangles, out_tree, input.points, input.triangles, in_tree, diagonal,
                                          mean_edge_length(input), diagonal);
  state.counters["dist_max_pct"] = 100.0 * d.result_to_source.all.max / diagonal;
  state.counters["rsd_max"] = d.result_to_source.all.max / mean_edge_length(input);
  state.counters["in_triangles"] = static_cast<double>(input.triangles.size());
  state.counters["triangles"] = static_cast<double>(triangles.size());
  state.counters["min_angle"] = q.min_angle;
  state.counters["pct_ge_25"] = q.pct_ge_25;
  state.counters["target_L"] = length;
}

/// The input models: the icosphere, or a real model read and welded as the CLI does.
bool load(const std::string& which, TriangleSurface& s, std::string& error) {
  if (which == "icosphere50k") {
    s = icosphere(50);
    return true;
  }
  const std::string path = (data_dir() / which).string();
  if (!std::filesystem::exists(path)) {
    error = "model not found: " + path + " (set SIMREADY_DATA_DIR)";
    return false;
  }
  simready::Mesh mesh = simready::triangulate(simready::io::read_mesh(path));
  simready::weld_points(mesh);
  s.points = mesh.points;
  s.triangles = simready::mesh_triangles(mesh);
  return true;
}

/// Target length: the input's mean edge length times a factor (1: same resolution).
void BM_Ours(benchmark::State& state, const std::string& which, double factor) {
  TriangleSurface in;
  std::string error;
  if (!load(which, in, error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  const double L = factor * mean_edge_length(in);
  TriangleSurface out;
  for (auto _ : state) {
    const simready::ReferenceSurface ref(in.points, in.triangles);
    simready::RemeshOptions o;
    o.iterations = kIterations;
    o.target_edge_length = [L](const Vec3&) { return L; };
    o.project = [&ref](const Vec3& x) { return ref.closest_point(x); };
    out = simready::remesh(in, o);
    benchmark::DoNotOptimize(out.points.data());
  }
  report(state, out.points, out.triangles, in, L);
}

void BM_CGAL(benchmark::State& state, const std::string& which, double factor) {
  TriangleSurface in;
  std::string error;
  if (!load(which, in, error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  const double L = factor * mean_edge_length(in);
  std::vector<Vec3> points;
  std::vector<Triangle> triangles;
  for (auto _ : state) {
    SurfaceMesh sm;
    std::vector<SurfaceMesh::Vertex_index> v;
    v.reserve(in.points.size());
    for (const Vec3& p : in.points) v.push_back(sm.add_vertex(Kernel::Point_3(p.x(), p.y(), p.z())));
    for (const Triangle& t : in.triangles) sm.add_face(v[t[0]], v[t[1]], v[t[2]]);
    PMP::isotropic_remeshing(faces(sm), L, sm, CGAL::parameters::number_of_iterations(kIterations));
    benchmark::DoNotOptimize(sm.number_of_faces());
    state.PauseTiming();
    sm.collect_garbage();
    points.clear();
    triangles.clear();
    for (auto vi : sm.vertices()) {
      const auto& p = sm.point(vi);
      points.emplace_back(p.x(), p.y(), p.z());
    }
    for (auto f : sm.faces()) {
      Triangle t;
      int i = 0;
      for (auto vi : vertices_around_face(sm.halfedge(f), sm)) t[i++] = static_cast<Index>(vi);
      triangles.push_back(t);
    }
    state.ResumeTiming();
  }
  report(state, points, triangles, in, L);
}

void BM_OursAnalyticSphere(benchmark::State& state) {
  const TriangleSurface in = icosphere(50);
  const double L = mean_edge_length(in);
  TriangleSurface out;
  simready::RemeshStats stats;
  for (auto _ : state) {
    simready::RemeshOptions o;
    o.iterations = kIterations;
    o.target_edge_length = [L](const Vec3&) { return L; };
    o.project = [](const Vec3& x) { return Vec3(x.normalized()); };
    out = simready::remesh(in, o, &stats);
    benchmark::DoNotOptimize(out.points.data());
  }
  report(state, out.points, out.triangles, in, L);
  state.counters["splits"] = static_cast<double>(stats.splits);
  state.counters["collapses"] = static_cast<double>(stats.collapses);
  state.counters["flips"] = static_cast<double>(stats.flips);
}

}  // namespace

BENCHMARK_CAPTURE(BM_Ours, icosphere50k, std::string("icosphere50k"), 1.0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CGAL, icosphere50k, std::string("icosphere50k"), 1.0)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OursAnalyticSphere)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Ours, icosphere50k_double_length, std::string("icosphere50k"), 2.0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CGAL, icosphere50k_double_length, std::string("icosphere50k"), 2.0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Ours, spot_half_length, std::string("classic_uv/spot_triangulated.obj"), 0.5)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CGAL, spot_half_length, std::string("classic_uv/spot_triangulated.obj"), 0.5)->Unit(benchmark::kMillisecond);

// Clean sources remeshed directly, at their own mean edge length and at about the density of
// simready's stage 1 output at --resolution 256 (femur 13.9k, body 46k triangles).
BENCHMARK_CAPTURE(BM_Ours, femur, std::string("anatomical_nouv/cgal_femur.off"), 1.0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CGAL, femur, std::string("anatomical_nouv/cgal_femur.off"), 1.0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Ours, femur_0_76_length, std::string("anatomical_nouv/cgal_femur.off"), 0.76)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CGAL, femur_0_76_length, std::string("anatomical_nouv/cgal_femur.off"), 0.76)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Ours, femur_half_length, std::string("anatomical_nouv/cgal_femur.off"), 0.5)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CGAL, femur_half_length, std::string("anatomical_nouv/cgal_femur.off"), 0.5)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Ours, body, std::string("anatomical_uv/makehuman_body_only_EXTRACTED.obj"), 1.0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CGAL, body, std::string("anatomical_uv/makehuman_body_only_EXTRACTED.obj"), 1.0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Ours, body_0_7_length, std::string("anatomical_uv/makehuman_body_only_EXTRACTED.obj"), 0.7)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CGAL, body_0_7_length, std::string("anatomical_uv/makehuman_body_only_EXTRACTED.obj"), 0.7)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
