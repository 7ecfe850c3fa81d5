// A soft-body run that decides whether a tet mesh is simulation ready: it is when every step
// leaves no inverted tetrahedron and the total energy stays bounded.
#pragma once

#include "simready/sim/corotational_fem.hpp"

#include <nlohmann/json.hpp>

#include <functional>
#include <string>
#include <vector>

namespace simready::sim {

struct SimulationReport {
  std::vector<StepStats> steps;  ///< steps[0] is the initial state
  bool ready = false;
  std::string verdict;  ///< "simulation ready", or what went wrong and at which step
  double seconds = 0;
  double energy_bound = 0;  ///< the most the total energy may exceed its initial value by
};

/// Runs \p steps implicit Euler steps; \p on_step (may be empty) sees every step after it is taken.
/// Bounded energy: finite, and never more than 1% of m |g| L (L: the bounding-box diagonal) above
/// the initial total energy — implicit Euler only dissipates, so growth means a broken run.
SimulationReport run_simulation(CorotationalFem& fem, const StepOptions& options, int steps,
                                const std::function<void(int, const StepStats&)>& on_step = {});

nlohmann::json to_json(const StepStats& s);
nlohmann::json to_json(const SimulationReport& r);

}  // namespace simready::sim
