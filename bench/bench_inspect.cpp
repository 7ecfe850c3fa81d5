// Speed of read + inspect (issue 2 targets: < 1 s for 50k triangles, < 10 s for the 184k heart).
#include "simready/io/read_mesh.hpp"
#include "simready/mesh/inspect.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

namespace {

std::filesystem::path data_dir() {
  if (const char* env = std::getenv("SIMREADY_DATA_DIR"); env && *env) return env;
  return SIMREADY_DEFAULT_DATA_DIR;
}

/// Closed lat-long sphere with 2 * segments * (rings - 1) triangles, as OBJ text.
std::string sphere_obj(int segments, int rings) {
  std::ostringstream s;
  const double pi = std::acos(-1.0);
  s << "v 0 0 1\n";
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double t = pi * i / rings, p = 2 * pi * j / segments;
      s << "v " << std::sin(t) * std::cos(p) << ' ' << std::sin(t) * std::sin(p) << ' ' << std::cos(t) << '\n';
    }
  s << "v 0 0 -1\n";
  auto pt = [&](int i, int j) { return 2 + (i - 1) * segments + j % segments; };
  const int south = 2 + (rings - 1) * segments;
  for (int j = 0; j < segments; ++j) s << "f 1 " << pt(1, j) << ' ' << pt(1, j + 1) << '\n';
  for (int i = 1; i + 1 < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      s << "f " << pt(i, j) << ' ' << pt(i + 1, j) << ' ' << pt(i + 1, j + 1) << '\n';
      s << "f " << pt(i, j) << ' ' << pt(i + 1, j + 1) << ' ' << pt(i, j + 1) << '\n';
    }
  for (int j = 0; j < segments; ++j) s << "f " << pt(rings - 1, j) << ' ' << south << ' ' << pt(rings - 1, j + 1) << '\n';
  return s.str();
}

void BM_InspectSphere50k(benchmark::State& state) {
  const std::string text = sphere_obj(125, 201);  // 2 * 125 * 200 = 50,000 triangles
  for (auto _ : state) {
    const simready::Mesh mesh = simready::io::read_obj_text(text, "sphere50k.obj");
    benchmark::DoNotOptimize(simready::inspect(mesh, "sphere50k.obj"));
  }
  state.counters["triangles"] = 50000;
}
BENCHMARK(BM_InspectSphere50k)->Unit(benchmark::kMillisecond);

void BM_InspectModel(benchmark::State& state, const char* relative) {
  const std::string path = (data_dir() / relative).string();
  if (!std::filesystem::exists(path)) {
    state.SkipWithError(("model not found: " + path + " (set SIMREADY_DATA_DIR)").c_str());
    return;
  }
  std::size_t triangles = 0;
  for (auto _ : state) {
    const simready::Mesh mesh = simready::io::read_mesh(path);  // reading is part of what a user waits for
    const simready::InspectReport r = simready::inspect(mesh, path);
    triangles = r.total.triangles;
    benchmark::DoNotOptimize(r);
  }
  state.counters["triangles"] = static_cast<double>(triangles);
}
BENCHMARK_CAPTURE(BM_InspectModel, spot, "classic_uv/spot_triangulated.obj")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_InspectModel, makehuman_helpers, "anatomical_uv/makehuman_base_with_helpers.obj")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_InspectModel, mannequin_devil, "broken_nouv/cgal_mannequin-devil.off")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_InspectModel, chai3d_heart_184k, "anatomical_nouv/chai3d_heart_CONVERTED_from3ds.obj")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
