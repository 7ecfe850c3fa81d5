#include "simready/sim/simulate.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>

namespace simready::sim {

SimulationReport run_simulation(CorotationalFem& fem, const StepOptions& options, int steps,
                                const std::function<void(int, const StepStats&)>& on_step) {
  const auto t0 = std::chrono::steady_clock::now();
  SimulationReport report;
  BoundingBox box;
  for (const Vec3& p : fem.rest_positions()) box.extend(p);
  report.energy_bound = 0.01 * fem.total_mass() * options.gravity.norm() * box.diagonal().norm() + 1e-12;
  report.steps.push_back(fem.measure(options.gravity));
  const double initial = report.steps[0].total_energy();
  report.ready = true;
  report.verdict = "simulation ready";
  for (int s = 1; s <= steps; ++s) {
    const StepStats stats = fem.step(options);
    report.steps.push_back(stats);
    if (on_step) on_step(s, stats);
    if (!report.ready) continue;
    const double energy = stats.total_energy();
    if (stats.inverted_tets > 0) {
      report.ready = false;
      report.verdict = fmt::format("{} inverted tetrahedra at step {}", stats.inverted_tets, s);
    } else if (!std::isfinite(energy) || energy > initial + report.energy_bound) {
      report.ready = false;
      report.verdict = fmt::format("the energy grew without bound at step {} ({:.6g} above the start)", s, energy - initial);
    }
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

nlohmann::json to_json(const StepStats& s) {
  return {{"iterations", s.iterations},         {"residual", s.residual},
          {"converged", s.converged},           {"kinetic_energy", s.kinetic_energy},
          {"elastic_energy", s.elastic_energy}, {"gravity_energy", s.gravity_energy},
          {"min_volume_ratio", s.min_volume_ratio}, {"inverted_tets", s.inverted_tets},
          {"seconds", s.seconds}};
}

nlohmann::json to_json(const SimulationReport& r) {
  nlohmann::json steps = nlohmann::json::array();
  for (const StepStats& s : r.steps) steps.push_back(to_json(s));
  double min_ratio = 1, step_seconds = 0;
  std::size_t inverted = 0;
  int iterations = 0;
  for (std::size_t i = 1; i < r.steps.size(); ++i) {
    min_ratio = std::min(min_ratio, r.steps[i].min_volume_ratio);
    inverted = std::max(inverted, r.steps[i].inverted_tets);
    iterations += r.steps[i].iterations;
    step_seconds += r.steps[i].seconds;
  }
  const std::size_t n = r.steps.size() > 1 ? r.steps.size() - 1 : 1;
  return {{"simulation_ready", r.ready},
          {"verdict", r.verdict},
          {"steps_run", r.steps.size() - 1},
          {"seconds", r.seconds},
          {"seconds_per_step", step_seconds / n},
          {"mean_iterations", double(iterations) / n},
          {"min_volume_ratio", min_ratio},
          {"max_inverted_tets", inverted},
          {"energy_bound", r.energy_bound},
          {"steps", steps}};
}

}  // namespace simready::sim
