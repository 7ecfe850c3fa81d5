// Speed of TriangleBVH (build, closest point) and of the fast winding number against the exact one,
// on an icosphere of 81,920 triangles and on the real model spot when the data folder is present.
// Throughput is items_per_second (queries/s); the *_Parallel variants use every core through oneTBB.
#include "simready/io/read_mesh.hpp"
#include "simready/mesh/topology.hpp"
#include "simready/mesh/triangle_bvh.hpp"
#include "simready/mesh/triangulate.hpp"
#include "simready/sdf/winding_number.hpp"
#include "../tests/shapes.hpp"

#include <benchmark/benchmark.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <string>

namespace {

using simready::Index;
using simready::Triangle;
using simready::Vec3;

std::filesystem::path data_dir() {
  if (const char* env = std::getenv("SIMREADY_DATA_DIR"); env && *env) return env;
  return SIMREADY_DEFAULT_DATA_DIR;
}

struct Model {
  std::vector<Vec3> points;
  std::vector<Triangle> triangles;
  Vec3 centre = Vec3::Zero();  ///< of the bounding box
  double radius = 1;           ///< half the bounding box diagonal
};

/// The named model, loaded once; null when it is a real model that is not on this machine.
const Model* model(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Model>> cache;
  if (auto it = cache.find(name); it != cache.end()) return it->second.get();
  std::unique_ptr<Model> m;
  if (name == "icosphere82k") {
    m = std::make_unique<Model>(simready::test::as<Model>(simready::test::icosphere(6)));
  } else {
    const std::string path = (data_dir() / name).string();
    if (std::filesystem::exists(path)) {
      const simready::Mesh mesh = simready::triangulate(simready::io::read_obj(path));
      m = std::make_unique<Model>();
      m->points = mesh.points;
      m->triangles = simready::mesh_triangles(mesh);
    }
  }
  if (m) {
    simready::BoundingBox box;
    for (const Vec3& p : m->points) box.extend(p);
    m->centre = 0.5 * (box.min + box.max);
    m->radius = 0.5 * box.diagonal().norm();
  }
  return (cache[name] = std::move(m)).get();
}

/// Queries near the surface (points projected during remeshing or UV transfer): mesh points
/// jittered by 2% of the model radius. Queries in the volume (SDF grids): uniform in the box
/// of twice the model radius.
std::vector<Vec3> queries(const Model& m, bool near_surface, std::size_t count = 1 << 14) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1, 1);
  std::uniform_int_distribution<std::size_t> pick(0, m.points.size() - 1);
  std::vector<Vec3> q(count);
  for (Vec3& p : q)
    p = near_surface ? Vec3(m.points[pick(rng)] + 0.02 * m.radius * Vec3(u(rng), u(rng), u(rng)))
                     : Vec3(m.centre + m.radius * Vec3(u(rng), u(rng), u(rng)));
  return q;
}

#define REQUIRE_MODEL(state, name)                                                            \
  const Model* m = model(name);                                                               \
  if (!m) {                                                                                   \
    (state).SkipWithError(("model not found: " + data_dir().string() + "/" + (name)).c_str()); \
    return;                                                                                   \
  }

void BM_BvhBuild(benchmark::State& state, const char* name) {
  REQUIRE_MODEL(state, name);
  for (auto _ : state) {
    simready::TriangleBVH bvh(m->points, m->triangles);
    benchmark::DoNotOptimize(bvh.nodes().data());
  }
  state.counters["triangles"] = static_cast<double>(m->triangles.size());
}

void BM_FastWindingNumberBuild(benchmark::State& state, const char* name) {
  REQUIRE_MODEL(state, name);
  for (auto _ : state) {
    simready::FastWindingNumber fwn(m->points, m->triangles);
    benchmark::DoNotOptimize(&fwn);
  }
  state.counters["triangles"] = static_cast<double>(m->triangles.size());
}

void BM_ClosestPoint(benchmark::State& state, const char* name, bool near_surface) {
  REQUIRE_MODEL(state, name);
  const simready::TriangleBVH bvh(m->points, m->triangles);
  const std::vector<Vec3> q = queries(*m, near_surface);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(bvh.closest_point(q[i]));
    i = (i + 1) & (q.size() - 1);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_ClosestPointParallel(benchmark::State& state, const char* name, bool near_surface) {
  REQUIRE_MODEL(state, name);
  const simready::TriangleBVH bvh(m->points, m->triangles);
  const std::vector<Vec3> q = queries(*m, near_surface);
  std::vector<double> d(q.size());
  for (auto _ : state) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, q.size(), 256), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t i = r.begin(); i < r.end(); ++i) d[i] = bvh.closest_point(q[i]).squared_distance;
    });
    benchmark::DoNotOptimize(d.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(q.size()));
}

void BM_FastWindingNumber(benchmark::State& state, const char* name, bool near_surface) {
  REQUIRE_MODEL(state, name);
  const simready::FastWindingNumber fwn(m->points, m->triangles);
  const std::vector<Vec3> q = queries(*m, near_surface);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(fwn(q[i]));
    i = (i + 1) & (q.size() - 1);
  }
  state.SetItemsProcessed(state.iterations());
  // Accuracy on a sample, so the speed figure comes with the error it buys.
  double max_error = 0;
  for (std::size_t k = 0; k < q.size(); k += q.size() / 64)
    max_error = std::max(max_error, std::abs(fwn(q[k]) - simready::exact_winding_number(m->points, m->triangles, q[k])));
  state.counters["max_abs_error"] = max_error;
}

void BM_FastWindingNumberParallel(benchmark::State& state, const char* name, bool near_surface) {
  REQUIRE_MODEL(state, name);
  const simready::FastWindingNumber fwn(m->points, m->triangles);
  const std::vector<Vec3> q = queries(*m, near_surface);
  std::vector<double> w;
  for (auto _ : state) {
    fwn.evaluate(q, w);
    benchmark::DoNotOptimize(w.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(q.size()));
}

void BM_ExactWindingNumber(benchmark::State& state, const char* name, bool near_surface) {
  REQUIRE_MODEL(state, name);
  const std::vector<Vec3> q = queries(*m, near_surface);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(simready::exact_winding_number(m->points, m->triangles, q[i]));
    i = (i + 1) & (q.size() - 1);
  }
  state.SetItemsProcessed(state.iterations());
}

constexpr const char* kSphere = "icosphere82k";
constexpr const char* kSpot = "classic_uv/spot_triangulated.obj";

BENCHMARK_CAPTURE(BM_BvhBuild, icosphere82k, kSphere)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BvhBuild, spot, kSpot)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FastWindingNumberBuild, icosphere82k, kSphere)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FastWindingNumberBuild, spot, kSpot)->Unit(benchmark::kMillisecond);

BENCHMARK_CAPTURE(BM_ClosestPoint, icosphere82k_near, kSphere, true);
BENCHMARK_CAPTURE(BM_ClosestPoint, icosphere82k_volume, kSphere, false);
BENCHMARK_CAPTURE(BM_ClosestPoint, spot_near, kSpot, true);
BENCHMARK_CAPTURE(BM_ClosestPoint, spot_volume, kSpot, false);
BENCHMARK_CAPTURE(BM_ClosestPointParallel, icosphere82k_near, kSphere, true)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_ClosestPointParallel, icosphere82k_volume, kSphere, false)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_CAPTURE(BM_FastWindingNumber, icosphere82k_near, kSphere, true);
BENCHMARK_CAPTURE(BM_FastWindingNumber, icosphere82k_volume, kSphere, false);
BENCHMARK_CAPTURE(BM_FastWindingNumber, spot_near, kSpot, true);
BENCHMARK_CAPTURE(BM_FastWindingNumber, spot_volume, kSpot, false);
BENCHMARK_CAPTURE(BM_FastWindingNumberParallel, icosphere82k_volume, kSphere, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_ExactWindingNumber, icosphere82k_volume, kSphere, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ExactWindingNumber, spot_volume, kSpot, false)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
