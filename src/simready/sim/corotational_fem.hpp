// Soft-body dynamics on a tet mesh: co-rotational linear elasticity on linear tetrahedra
// (Müller & Gross 2004, "Interactive virtual materials"; Sifakis & Barbič 2012, "FEM simulation
// of 3D deformable solids", SIGGRAPH course), lumped mass, gravity, implicit (backward) Euler
// with the stiffness linearized at the current rotations, solved by Jacobi-preconditioned
// conjugate gradients (Eigen). The simulation that proves a converted model simulation ready.
#pragma once

#include "simready/tet/tet_mesh.hpp"

#include <Eigen/Sparse>

#include <memory>

#include <functional>
#include <string>
#include <vector>

namespace simready::sim {

struct Material {
  double young = 5e4;     ///< Young's modulus E (Pa): soft tissue is 1e3 to 1e6
  double poisson = 0.45;  ///< Poisson's ratio nu in [0, 0.5)
  double density = 1000;  ///< kg / m^3 (per model unit cubed)
  double damping = 0;     ///< stiffness-proportional (Rayleigh) damping, seconds
};

/// How the step's linear system is solved: supernodal sparse Cholesky (SuiteSparse CHOLMOD, the
/// ordering and symbolic analysis done once) while its fill-in is affordable, else
/// Jacobi-preconditioned conjugate gradients.
enum class Solver { automatic, direct, conjugate_gradient };

struct StepOptions {
  double dt = 0.01;
  Vec3 gravity{0, -9.81, 0};
  Solver solver = Solver::automatic;
  Eigen::Index direct_solver_max_dofs = 1500000;  ///< automatic: direct up to this many unknowns
  double tolerance = 1e-8;  ///< CG: relative residual
  int max_iterations = 5000;
};

/// The state after a step (or a static solve), as reported per step.
struct StepStats {
  int iterations = 0;          ///< CG iterations, 0 for a direct solve (summed over Newton steps for a static solve)
  double residual = 0;         ///< CG's relative residual (static: force residual / weight)
  bool converged = true;
  double kinetic_energy = 0;
  double elastic_energy = 0;
  double gravity_energy = 0;   ///< -sum m g.x
  double min_volume_ratio = 1; ///< smallest current / rest tet volume
  std::size_t inverted_tets = 0;
  double seconds = 0;
  double total_energy() const { return kinetic_energy + elastic_energy + gravity_energy; }
};

class CorotationalFem {
 public:
  /// \param fixed per point: held in place (Dirichlet)
  /// \throw std::invalid_argument for a rest shape with an inverted tet or no volume at all, an
  ///        unusable material or sizes that disagree
  CorotationalFem(const tet::TetMesh& rest, const Material& material, std::vector<char> fixed);

  /// One implicit Euler step: (M + (dt^2 + dt*damping) K(R)) v' = M v + dt (f(x) + M g), x' = x + dt v'.
  StepStats step(const StepOptions& options);

  /// Static equilibrium under \p gravity with the fixed points held where they are now (move
  /// them first with set_position to prescribe displacements): Newton-like iterations with the
  /// co-rotated stiffness until the update is below \p tolerance (model units).
  StepStats solve_static(const Vec3& gravity, double tolerance, int max_newton_iterations = 50);

  /// Energies and volume figures of the current state, without stepping.
  StepStats measure(const Vec3& gravity) const;

  const std::vector<Vec3>& positions() const { return x_; }
  const std::vector<Vec3>& velocities() const { return v_; }
  const std::vector<Vec3>& rest_positions() const { return X_; }
  void set_position(std::size_t point, const Vec3& p) { x_[point] = p; }
  const std::vector<double>& masses() const { return mass_; }
  double total_mass() const;
  std::size_t num_free_points() const { return free_points_; }
  /// Current over rest volume of every tet the simulation uses (see num_degenerate_tets).
  std::vector<double> volume_ratios() const;
  /// Tets of the input left out because they have no volume (below 1e-10 of the mean).
  std::size_t num_degenerate_tets() const { return degenerate_tets_; }
  /// The tets the simulation uses, in the input's order without the degenerate ones.
  const std::vector<tet::Tet>& tets() const { return tets_; }

 private:
  void assemble(const Vec3& gravity, double stiffness_scale, bool with_mass, Eigen::VectorXd& force,
                double* elastic_energy);
  Eigen::Matrix3d rotation(std::size_t t) const;

  std::vector<tet::Tet> tets_;
  std::vector<Vec3> X_, x_, v_;
  std::vector<double> mass_;
  std::vector<Eigen::Matrix3d> rest_inverse_;   ///< Dm^-1 per tet
  std::vector<std::array<Vec3, 4>> gradients_;  ///< rest shape-function gradients per tet
  std::vector<double> rest_volume_;
  std::vector<Eigen::Index> dof_;               ///< first DOF of a free point, -1 when fixed
  std::size_t free_points_ = 0;
  std::size_t degenerate_tets_ = 0;
  double lambda_ = 0, mu_ = 0;
  double damping_ = 0;
  Eigen::SparseMatrix<double> matrix_;           ///< pattern fixed at construction
  std::vector<std::array<Eigen::Index, 48>> slots_;  ///< per tet, (a, b, column): value index of the block's first row
  struct DirectSolver;
  std::shared_ptr<DirectSolver> direct_;  ///< analysed once, on the first direct solve
};

/// Points to hold: height along \p up (a unit vector) at most \p height.
std::vector<char> points_below(const tet::TetMesh& mesh, const Vec3& up, double height);
/// Points of the tets of region \p name. \throw std::invalid_argument when no region has that name.
std::vector<char> points_of_part(const tet::TetMesh& mesh, const std::string& name);

}  // namespace simready::sim
