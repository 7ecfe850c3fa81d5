// Cost of the simulation-readiness proof: TetGen's tetrahedralization and one implicit FEM step
// (co-rotational, CHOLMOD or CG) per tet count, on boxes of growing size. Google Benchmark's
// complexity fit says how the step grows with the tet count; the counters give seconds per 10k tets.
#include "simready/mesh/mesh.hpp"
#include "simready/sim/corotational_fem.hpp"
#include "simready/tet/tet_mesh.hpp"
#include "simready/tet/tetrahedralize.hpp"

#include <benchmark/benchmark.h>

#include <cmath>

namespace {

using simready::Vec3;

/// A 4 : 2 : 1 box of about \p tets tetrahedra (6 per cube).
simready::tet::TetMesh box_of(std::int64_t tets) {
  const int n = std::max(1, static_cast<int>(std::round(std::cbrt(tets / 6.0 / 8.0))));
  return simready::tet::box_mesh(Vec3(0, 0, 0), Vec3(0.4, 0.2, 0.1), {4 * n, 2 * n, n});
}

void fem_step(benchmark::State& state, simready::sim::Solver solver) {
  const simready::tet::TetMesh box = box_of(state.range(0));
  std::vector<char> fixed(box.points.size(), 0);
  for (std::size_t p = 0; p < box.points.size(); ++p) fixed[p] = box.points[p].x() <= 1e-12;
  simready::sim::Material material;
  material.young = 1e5;
  simready::sim::CorotationalFem fem(box, material, fixed);
  simready::sim::StepOptions options;
  options.solver = solver;
  fem.step(options);  // the direct solver's ordering and symbolic analysis happen once, here
  int iterations = 0;
  for (auto _ : state) iterations += fem.step(options).iterations;
  const double tets = static_cast<double>(box.tets.size());
  state.SetComplexityN(static_cast<std::int64_t>(tets));
  state.counters["tets"] = tets;
  state.counters["cg_iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  state.counters["s_per_10k_tets"] =
      benchmark::Counter(tets / 1e4, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_FemStepDirect(benchmark::State& state) { fem_step(state, simready::sim::Solver::direct); }
void BM_FemStepCG(benchmark::State& state) { fem_step(state, simready::sim::Solver::conjugate_gradient); }
BENCHMARK(BM_FemStepDirect)->RangeMultiplier(2)->Range(10000, 160000)->Unit(benchmark::kMillisecond)->UseRealTime()->Complexity(benchmark::oN);
BENCHMARK(BM_FemStepCG)->RangeMultiplier(2)->Range(10000, 80000)->Unit(benchmark::kMillisecond)->UseRealTime()->Complexity(benchmark::oN);

void BM_Tetrahedralize(benchmark::State& state) {
  // The box's surface, filled with quality tets of a bounded volume (TetGen -pYq2a).
  const simready::tet::TetMesh box = simready::tet::box_mesh(Vec3(0, 0, 0), Vec3(0.4, 0.2, 0.1), {16, 8, 4});
  simready::Mesh surface;
  surface.points = box.points;
  const simready::Index part = surface.part_index("box");
  for (const simready::Triangle& t : box.boundary) surface.add_face(t.data(), nullptr, 3, part, simready::kNone);
  // Drop the unused interior points (TetGen must keep every surface point in place).
  simready::Mesh compact;
  std::vector<simready::Index> local(surface.points.size(), simready::kNone);
  for (simready::Index p : surface.corner_point) local[p] = 0;
  for (std::size_t p = 0; p < surface.points.size(); ++p)
    if (local[p] == 0) {
      local[p] = static_cast<simready::Index>(compact.points.size());
      compact.points.push_back(surface.points[p]);
    }
  const simready::Index cpart = compact.part_index("box");
  for (const simready::Triangle& t : box.boundary) {
    const simready::Index c[3] = {local[t[0]], local[t[1]], local[t[2]]};
    compact.add_face(c, nullptr, 3, cpart, simready::kNone);
  }
  simready::tet::TetOptions options;
  options.max_volume = 0.4 * 0.2 * 0.1 / static_cast<double>(state.range(0)) * 1.5;
  std::size_t tets = 0;
  for (auto _ : state) tets = simready::tet::tetrahedralize_parts(compact, options).mesh.tets.size();
  state.SetComplexityN(static_cast<std::int64_t>(tets));
  state.counters["tets"] = static_cast<double>(tets);
  state.counters["s_per_10k_tets"] = benchmark::Counter(static_cast<double>(tets) / 1e4,
                                                         benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Tetrahedralize)->RangeMultiplier(2)->Range(10000, 160000)->Unit(benchmark::kMillisecond)->UseRealTime()->Complexity(benchmark::oN);

}  // namespace

BENCHMARK_MAIN();
