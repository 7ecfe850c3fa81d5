// Physics tests of the co-rotational FEM: each compares with a result known in closed form, so
// a wrong stiffness, mass, rotation or time integration fails them.
#include "simready/sim/corotational_fem.hpp"
#include "simready/sim/simulate.hpp"
#include "simready/tet/tet_mesh.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace simready {
namespace {

using sim::CorotationalFem;
using sim::Material;
using sim::StepOptions;

std::vector<char> fix_x_below(const tet::TetMesh& m, double x) {
  std::vector<char> fixed(m.points.size(), 0);
  for (std::size_t p = 0; p < m.points.size(); ++p) fixed[p] = m.points[p].x() <= x;
  return fixed;
}

double tip_deflection(const CorotationalFem& fem, double length) {
  // Mean vertical displacement of the points at the free end.
  double sum = 0;
  int n = 0;
  for (std::size_t p = 0; p < fem.positions().size(); ++p)
    if (fem.rest_positions()[p].x() >= length - 1e-9) {
      sum += fem.positions()[p].y() - fem.rest_positions()[p].y();
      ++n;
    }
  return sum / n;
}

TEST(Fem, CantileverUnderGravityMatchesEulerBernoulli) {
  // A clamped square beam, L = 1 m, h = 0.1 m, under its own weight: delta = q L^4 / (8 E I),
  // q = rho g h^2, I = h^4 / 12. Poisson's ratio 0, as in the beam theory. Linear tets are stiff in
  // bending, so the mesh must be fine enough; at 6 x 6 x 60 cubes it is within 10%.
  const double L = 1.0, h = 0.1;
  Material mat;
  mat.young = 1e8;
  mat.poisson = 0.0;
  mat.density = 1000;
  const double g = 9.81, I = std::pow(h, 4) / 12, q = mat.density * g * h * h;
  const double expected = -q * std::pow(L, 4) / (8 * mat.young * I);
  double previous_error = 1e9;
  for (int n : {3, 6}) {
    const tet::TetMesh beam = tet::box_mesh(Vec3(0, -h / 2, -h / 2), Vec3(L, h / 2, h / 2), {10 * n, n, n});
    CorotationalFem fem(beam, mat, fix_x_below(beam, 1e-9));
    const sim::StepStats s = fem.solve_static(Vec3(0, -g, 0), 1e-12 * L);
    ASSERT_TRUE(s.converged);
    EXPECT_EQ(s.inverted_tets, 0u);
    const double delta = tip_deflection(fem, L);
    const double error = std::abs(delta - expected) / std::abs(expected);
    RecordProperty("tip_deflection_n" + std::to_string(n), std::to_string(delta));
    std::cout << "  cantilever " << 10 * n << "x" << n << "x" << n << ": tip " << delta << " m, Euler-Bernoulli " << expected
              << " m, error " << 100 * error << "%\n";
    EXPECT_LT(delta, 0.0);            // it sags
    EXPECT_LT(error, previous_error); // and converges as the mesh is refined
    previous_error = error;
  }
  EXPECT_LT(previous_error, 0.10);
}

TEST(Fem, FreeFallKeepsItsShapeAndFallsWithG) {
  // No fixed point: every point accelerates with g, exactly as implicit Euler integrates it
  // (v_n = n g dt, x_n - x_0 = g dt^2 n (n + 1) / 2), and no strain appears.
  const tet::TetMesh box = tet::box_mesh(Vec3(0, 0, 0), Vec3(0.3, 0.2, 0.1), {6, 4, 2});
  Material mat;
  CorotationalFem fem(box, mat, std::vector<char>(box.points.size(), 0));
  StepOptions o;
  o.dt = 0.01;
  o.gravity = Vec3(0, -9.81, 0);
  o.tolerance = 1e-13;  // exactness up to the solver's tolerance
  const int steps = 50;
  const sim::SimulationReport r = sim::run_simulation(fem, o, steps);
  ASSERT_TRUE(r.ready) << r.verdict;
  const Vec3 expected = o.gravity * o.dt * o.dt * steps * (steps + 1) / 2.0;
  double worst = 0;
  for (std::size_t p = 0; p < box.points.size(); ++p) {
    worst = std::max(worst, (fem.positions()[p] - box.points[p] - expected).norm());
    EXPECT_NEAR(fem.velocities()[p].y(), o.gravity.y() * o.dt * steps, 1e-9);
  }
  EXPECT_LT(worst, 1e-9 * expected.norm());
  // The continuous fall, 1/2 g t^2, is within the scheme's first-order error (n+1)/n.
  const double t = steps * o.dt;
  EXPECT_NEAR(expected.y() / (0.5 * o.gravity.y() * t * t), 1.0 + 1.0 / steps, 1e-12);
  EXPECT_LT(r.steps.back().elastic_energy, 1e-12 * fem.total_mass() * 9.81 * 0.3);
  EXPECT_NEAR(r.steps.back().min_volume_ratio, 1.0, 1e-9);
  // Mass is the body's: rho V.
  EXPECT_NEAR(fem.total_mass(), mat.density * 0.3 * 0.2 * 0.1, 1e-9);
}

TEST(Fem, PatchTestReproducesALinearFieldExactly) {
  // Irregular tets (the box with its interior points shaken), boundary points moved by an affine
  // map u = A X + b with A symmetric: the static solution must be that map at every interior point.
  tet::TetMesh m = tet::box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1), {4, 4, 4});
  std::vector<char> on_boundary(m.points.size(), 0);
  for (const Triangle& t : m.boundary)
    for (Index p : t) on_boundary[p] = 1;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> shake(-0.06, 0.06);
  for (std::size_t p = 0; p < m.points.size(); ++p)
    if (!on_boundary[p]) m.points[p] += Vec3(shake(rng), shake(rng), shake(rng));
  Eigen::Matrix3d A;
  A << 1e-3, 2e-4, -3e-4, 2e-4, -5e-4, 1e-4, -3e-4, 1e-4, 7e-4;
  const Vec3 b(0.01, -0.02, 0.005);
  Material mat;
  mat.poisson = 0.3;
  CorotationalFem fem(m, mat, on_boundary);
  for (std::size_t p = 0; p < m.points.size(); ++p)
    if (on_boundary[p]) fem.set_position(p, m.points[p] + A * m.points[p] + b);
  const sim::StepStats s = fem.solve_static(Vec3::Zero(), 1e-14);
  ASSERT_TRUE(s.converged);
  double worst = 0;
  std::size_t interior = 0;
  for (std::size_t p = 0; p < m.points.size(); ++p) {
    if (on_boundary[p]) continue;
    ++interior;
    worst = std::max(worst, (fem.positions()[p] - (m.points[p] + A * m.points[p] + b)).norm());
  }
  EXPECT_GT(interior, 20u);
  EXPECT_LT(worst, 1e-10);
  // The strain energy is that of the uniform strain: 1/2 V (lambda tr(A)^2 + 2 mu A:A).
  const double E = mat.young, nu = mat.poisson, lambda = E * nu / ((1 + nu) * (1 - 2 * nu)), mu = E / (2 * (1 + nu));
  EXPECT_NEAR(s.elastic_energy, 0.5 * (lambda * A.trace() * A.trace() + 2 * mu * A.cwiseProduct(A).sum()), 1e-9 * s.elastic_energy);
}

TEST(Fem, RigidRotationCostsNoEnergy) {
  // Co-rotation: a body turned by 90 degrees is unstrained (linear FEM would see large strain).
  const tet::TetMesh box = tet::box_mesh(Vec3(0, 0, 0), Vec3(1, 0.5, 0.25), {4, 2, 1});
  CorotationalFem fem(box, Material(), std::vector<char>(box.points.size(), 0));
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 2, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  for (std::size_t p = 0; p < box.points.size(); ++p) fem.set_position(p, R * box.points[p] + Vec3(3, 0, 0));
  const sim::StepStats s = fem.measure(Vec3::Zero());
  EXPECT_LT(s.elastic_energy, 1e-15 * Material().young);
  EXPECT_NEAR(s.min_volume_ratio, 1.0, 1e-12);
  // And it stays at rest: one step moves nothing.
  StepOptions o;
  o.gravity = Vec3::Zero();
  const sim::StepStats after = fem.step(o);
  EXPECT_LT(after.kinetic_energy, 1e-20);
}

TEST(Fem, StretchedBodyOscillatesAndImplicitEulerDampsIt) {
  // A bar released from a stretch: it moves, its energy never grows, and it comes to rest.
  const tet::TetMesh bar = tet::box_mesh(Vec3(0, 0, 0), Vec3(1, 0.1, 0.1), {10, 1, 1});
  Material mat;
  mat.young = 1e5;
  CorotationalFem fem(bar, mat, fix_x_below(bar, 1e-9));
  for (std::size_t p = 0; p < bar.points.size(); ++p) fem.set_position(p, bar.points[p] + Vec3(0.05 * bar.points[p].x(), 0, 0));
  StepOptions o;
  o.gravity = Vec3::Zero();
  o.dt = 1e-3;
  const sim::StepStats start = fem.measure(o.gravity);
  const sim::SimulationReport r = sim::run_simulation(fem, o, 400);
  ASSERT_TRUE(r.ready) << r.verdict;
  double peak_kinetic = 0;
  for (std::size_t i = 1; i < r.steps.size(); ++i) {
    EXPECT_LE(r.steps[i].total_energy(), r.steps[i - 1].total_energy() * (1 + 1e-9) + 1e-12);
    peak_kinetic = std::max(peak_kinetic, r.steps[i].kinetic_energy);
  }
  EXPECT_GT(peak_kinetic, 0.1 * start.elastic_energy);
  EXPECT_LT(r.steps.back().total_energy(), 0.5 * start.elastic_energy);
}

TEST(Fem, RefusesDegenerateTetsAndBadMaterials) {
  tet::TetMesh m = tet::box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1), {1, 1, 1});
  EXPECT_THROW(CorotationalFem(m, Material{1e5, 0.5, 1000, 0}, std::vector<char>(m.points.size(), 0)), std::invalid_argument);
  EXPECT_THROW(CorotationalFem(m, Material{-1, 0.3, 1000, 0}, std::vector<char>(m.points.size(), 0)), std::invalid_argument);
  // A tet without volume is left out (it has no mass or stiffness to give); no volume at all is refused.
  tet::TetMesh flat = tet::box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1), {2, 1, 1});
  flat.tets.push_back({0, 1, 2, 2});
  flat.tet_region.push_back(0);
  const CorotationalFem fem(flat, Material(), std::vector<char>(flat.points.size(), 0));
  EXPECT_EQ(fem.num_degenerate_tets(), 1u);
  EXPECT_EQ(fem.tets().size(), 12u);
  EXPECT_NEAR(fem.total_mass(), Material().density, 1e-9);  // the unit box
  for (Vec3& p : m.points) p.z() = 0;  // every tet flat
  EXPECT_THROW(CorotationalFem(m, Material(), std::vector<char>(m.points.size(), 0)), std::invalid_argument);
}

}  // namespace
}  // namespace simready
