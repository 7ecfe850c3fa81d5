// Stage 1 speed: our robust voxelization (winding-number sign, hole caps) + isosurface, against raw
// OpenVDB meshToVolume (flood-fill sign) + volumeToMesh at the same voxel size (issue 3: ours may
// cost at most 1.5x). Voxel size = longest bounding-box side / 256, the default resolution.
#include "simready/io/read_mesh.hpp"
#include "simready/mesh/orientation.hpp"
#include "simready/mesh/topology.hpp"
#include "simready/mesh/triangulate.hpp"
#include "simready/mesh/weld.hpp"
#include "simready/sdf/level_set.hpp"

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <map>

namespace {

std::filesystem::path data_dir() {
  if (const char* env = std::getenv("SIMREADY_DATA_DIR"); env && *env) return env;
  return SIMREADY_DEFAULT_DATA_DIR;
}

struct Model {
  simready::sdf::TriangleSoup soup;
  double voxel = 0;
};

/// The whole model as one welded, consistently oriented soup (as convert prepares a part).
const Model* load(const char* relative) {
  static std::map<std::string, Model> cache;
  auto it = cache.find(relative);
  if (it != cache.end()) return &it->second;
  const std::string path = (data_dir() / relative).string();
  if (!std::filesystem::exists(path)) return nullptr;
  simready::Mesh mesh = simready::triangulate(simready::io::read_mesh(path));
  simready::weld_points(mesh);
  Model m;
  m.soup.points = mesh.points;
  m.soup.triangles = simready::mesh_triangles(mesh);
  simready::orient_consistently(m.soup.points, m.soup.triangles);
  simready::BoundingBox box;
  for (const auto& p : m.soup.points) box.extend(p);
  m.voxel = box.diagonal().maxCoeff() / 256.0;
  return &cache.emplace(relative, std::move(m)).first->second;
}

void BM_RawOpenVdb(benchmark::State& state, const char* relative) {
  const Model* m = load(relative);
  if (!m) return state.SkipWithError("model not found (set SIMREADY_DATA_DIR)");
  std::size_t triangles = 0;
  for (auto _ : state) {
    const auto ls = simready::sdf::voxelize_with_flood_fill_sign(m->soup, m->voxel);
    triangles = simready::sdf::extract_isosurface(ls).triangles.size();
  }
  state.counters["output_triangles"] = static_cast<double>(triangles);
}

void BM_RobustSign(benchmark::State& state, const char* relative) {
  const Model* m = load(relative);
  if (!m) return state.SkipWithError("model not found (set SIMREADY_DATA_DIR)");
  std::size_t triangles = 0;
  simready::sdf::VoxelizeStats stats;
  for (auto _ : state) {
    const auto ls = simready::sdf::voxelize(m->soup, m->voxel, 3.0, &stats);
    triangles = simready::sdf::extract_isosurface(ls).triangles.size();
  }
  state.counters["output_triangles"] = static_cast<double>(triangles);
  state.counters["active_voxels"] = static_cast<double>(stats.active_voxels);
  state.counters["winding_evaluations"] = static_cast<double>(stats.winding_evaluations);
  state.counters["cap_voxels"] = static_cast<double>(stats.cap_voxels);
  state.counters["distance_s"] = stats.distance_seconds;
  state.counters["sign_s"] = stats.sign_seconds;
  state.counters["caps_s"] = stats.caps_seconds;
  state.counters["repair_s"] = stats.repair_seconds;
  state.counters["repair_rounds"] = stats.repair_rounds;
  state.counters["leaves_by_crossings"] = static_cast<double>(stats.leaves_by_crossings);
}

BENCHMARK_CAPTURE(BM_RawOpenVdb, spot, "classic_uv/spot_triangulated.obj")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RobustSign, spot, "classic_uv/spot_triangulated.obj")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RawOpenVdb, heart, "anatomical_nouv/chai3d_heart_CONVERTED_from3ds.obj")->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_RobustSign, heart, "anatomical_nouv/chai3d_heart_CONVERTED_from3ds.obj")->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
