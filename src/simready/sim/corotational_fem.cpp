#include "simready/sim/corotational_fem.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SVD>
#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace simready::sim {

struct CorotationalFem::DirectSolver {
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> llt;
};

namespace {

using Mat3 = Eigen::Matrix3d;

/// The rotation closest to F (polar decomposition by SVD); for an inverted F the proper rotation
/// that flips the weakest direction, so an inverted element pushes back out (Irving et al. 2004).
/// The figures of the state (energies, volumes) from \p measured, the solver's kept.
void take_state(StepStats& into, const StepStats& measured) {
  into.kinetic_energy = measured.kinetic_energy;
  into.elastic_energy = measured.elastic_energy;
  into.gravity_energy = measured.gravity_energy;
  into.min_volume_ratio = measured.min_volume_ratio;
  into.inverted_tets = measured.inverted_tets;
}

Mat3 closest_rotation(const Mat3& F) {
  Eigen::JacobiSVD<Mat3> svd(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 U = svd.matrixU();
  const Mat3 V = svd.matrixV();
  if ((U * V.transpose()).determinant() < 0) U.col(2) = -U.col(2);
  return U * V.transpose();
}

}  // namespace

CorotationalFem::CorotationalFem(const tet::TetMesh& rest, const Material& material, std::vector<char> fixed)
    : tets_(rest.tets), X_(rest.points), x_(rest.points), v_(rest.points.size(), Vec3::Zero()), damping_(material.damping) {
  if (!(material.young > 0)) throw std::invalid_argument(fmt::format("Young's modulus must be positive (got {})", material.young));
  if (!(material.poisson >= 0 && material.poisson < 0.5))
    throw std::invalid_argument(fmt::format("Poisson's ratio must lie in [0, 0.5) (got {})", material.poisson));
  if (!(material.density > 0)) throw std::invalid_argument(fmt::format("density must be positive (got {})", material.density));
  if (!(material.damping >= 0)) throw std::invalid_argument("damping must not be negative");
  if (fixed.size() != X_.size()) throw std::invalid_argument("one fixed flag per point is needed");
  if (tets_.empty()) throw std::invalid_argument("the mesh has no tetrahedra");
  const double E = material.young, nu = material.poisson;
  lambda_ = E * nu / ((1 + nu) * (1 - 2 * nu));
  mu_ = E / (2 * (1 + nu));

  const std::size_t n = X_.size();
  for (std::size_t t = 0; t < tets_.size(); ++t)
    for (Index p : tets_[t])
      if (p >= n) throw std::invalid_argument(fmt::format("tet {} names point {} of {}", t, p, n));
  // Tets without volume (a needle of the surface forces one on TetGen -Y) carry no mass and no
  // stiffness: they are left out, and counted.
  double mean_volume = 0;
  for (const tet::Tet& v : tets_) mean_volume += std::abs(tet::signed_volume6(X_[v[0]], X_[v[1]], X_[v[2]], X_[v[3]])) / 6.0;
  mean_volume /= static_cast<double>(tets_.size());
  {
    std::vector<tet::Tet> usable;
    usable.reserve(tets_.size());
    for (const tet::Tet& v : tets_) {
      const double volume = tet::signed_volume6(X_[v[0]], X_[v[1]], X_[v[2]], X_[v[3]]) / 6.0;
      if (volume > 1e-10 * mean_volume)
        usable.push_back(v);
      else if (volume < -1e-10 * mean_volume)
        throw std::invalid_argument("a tet is inverted in the rest shape (negative volume)");
      else
        ++degenerate_tets_;
    }
    if (usable.empty()) throw std::invalid_argument("no tet has a volume: not a usable mesh");
    tets_ = std::move(usable);
  }
  mass_.assign(n, 0.0);
  rest_inverse_.resize(tets_.size());
  gradients_.resize(tets_.size());
  rest_volume_.resize(tets_.size());
  for (std::size_t t = 0; t < tets_.size(); ++t) {
    const tet::Tet& v = tets_[t];
    Mat3 Dm;
    Dm << X_[v[1]] - X_[v[0]], X_[v[2]] - X_[v[0]], X_[v[3]] - X_[v[0]];
    rest_volume_[t] = Dm.determinant() / 6.0;
    rest_inverse_[t] = Dm.inverse();
    std::array<Vec3, 4>& g = gradients_[t];
    for (int i = 0; i < 3; ++i) g[i + 1] = rest_inverse_[t].row(i).transpose();
    g[0] = -(g[1] + g[2] + g[3]);
    for (Index p : v) mass_[p] += material.density * rest_volume_[t] / 4.0;
  }

  dof_.assign(n, -1);
  for (std::size_t p = 0; p < n; ++p)
    if (!fixed[p] && mass_[p] > 0)  // a point no tet uses has no mass and no stiffness: it stays
      dof_[p] = static_cast<Eigen::Index>(3 * free_points_++);
  const Eigen::Index dofs = static_cast<Eigen::Index>(3 * free_points_);

  // The sparsity pattern once; then, per tet, where each 3x3 block lives in the value array.
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(tets_.size() * 144);
  for (const tet::Tet& v : tets_)
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) {
        const Eigen::Index da = dof_[v[a]], db = dof_[v[b]];
        if (da < 0 || db < 0) continue;
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) triplets.emplace_back(da + r, db + c, 0.0);
      }
  for (std::size_t p = 0; p < n; ++p)
    if (dof_[p] >= 0)
      for (int r = 0; r < 3; ++r) triplets.emplace_back(dof_[p] + r, dof_[p] + r, 0.0);
  matrix_.resize(dofs, dofs);
  matrix_.setFromTriplets(triplets.begin(), triplets.end());
  matrix_.makeCompressed();
  slots_.resize(tets_.size());
  const auto* outer = matrix_.outerIndexPtr();
  const auto* inner = matrix_.innerIndexPtr();
  for (std::size_t t = 0; t < tets_.size(); ++t) {
    const tet::Tet& v = tets_[t];
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        for (int c = 0; c < 3; ++c) {
          Eigen::Index& slot = slots_[t][(a * 4 + b) * 3 + c];
          const Eigen::Index da = dof_[v[a]], db = dof_[v[b]];
          if (da < 0 || db < 0) {
            slot = -1;
            continue;
          }
          const Eigen::Index col = db + c;
          const auto* at = std::lower_bound(inner + outer[col], inner + outer[col + 1], static_cast<int>(da));
          slot = at - inner;
        }
  }
}

double CorotationalFem::total_mass() const {
  double m = 0;
  for (double w : mass_) m += w;
  return m;
}

Eigen::Matrix3d CorotationalFem::rotation(std::size_t t) const {
  const tet::Tet& v = tets_[t];
  Mat3 Ds;
  Ds << x_[v[1]] - x_[v[0]], x_[v[2]] - x_[v[0]], x_[v[3]] - x_[v[0]];
  return closest_rotation(Ds * rest_inverse_[t]);
}

std::vector<double> CorotationalFem::volume_ratios() const {
  std::vector<double> ratio(tets_.size());
  for (std::size_t t = 0; t < tets_.size(); ++t) {
    const tet::Tet& v = tets_[t];
    ratio[t] = tet::signed_volume6(x_[v[0]], x_[v[1]], x_[v[2]], x_[v[3]]) / (6.0 * rest_volume_[t]);
  }
  return ratio;
}

void CorotationalFem::assemble(const Vec3& gravity, double stiffness_scale, bool with_mass, Eigen::VectorXd& force,
                               double* elastic_energy) {
  // Rotations in parallel (the SVDs are the cost), then one serial pass that scatters.
  std::vector<Mat3> R(tets_.size());
  tbb::parallel_for(std::size_t(0), tets_.size(), [&](std::size_t t) { R[t] = rotation(t); });
  force.setZero(static_cast<Eigen::Index>(3 * free_points_));
  double* values = matrix_.valuePtr();
  if (stiffness_scale != 0 || with_mass) std::fill(values, values + matrix_.nonZeros(), 0.0);
  double energy = 0;
  for (std::size_t t = 0; t < tets_.size(); ++t) {
    const tet::Tet& v = tets_[t];
    const std::array<Vec3, 4>& g = gradients_[t];
    const double V = rest_volume_[t];
    Mat3 F = Mat3::Zero();
    for (int b = 0; b < 4; ++b) F += x_[v[b]] * g[b].transpose();
    // Small strain in the element's rotated frame: H = R^T F - I, sigma = lambda tr(e) I + 2 mu e.
    const Mat3 H = R[t].transpose() * F - Mat3::Identity();
    const Mat3 e = 0.5 * (H + H.transpose());
    const Mat3 sigma = lambda_ * e.trace() * Mat3::Identity() + 2 * mu_ * e;
    energy += 0.5 * V * (e.cwiseProduct(sigma)).sum();
    const Mat3 RS = R[t] * sigma;
    std::array<Vec3, 4> h;
    for (int a = 0; a < 4; ++a) {
      h[a] = R[t] * g[a];
      if (dof_[v[a]] >= 0) force.segment<3>(dof_[v[a]]) -= V * (RS * g[a]);
    }
    if (stiffness_scale == 0) continue;
    // K_ab rotated: V (lambda h_a h_b^T + mu h_b h_a^T + mu (h_a . h_b) I), with h = R g.
    const double s = stiffness_scale * V;
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) {
        const Eigen::Index* slot = &slots_[t][(a * 4 + b) * 3];
        if (slot[0] < 0) continue;
        const Mat3 K = s * (lambda_ * h[a] * h[b].transpose() + mu_ * h[b] * h[a].transpose() +
                            mu_ * h[a].dot(h[b]) * Mat3::Identity());
        for (int c = 0; c < 3; ++c)
          for (int r = 0; r < 3; ++r) values[slot[c] + r] += K(r, c);
      }
  }
  for (std::size_t p = 0; p < x_.size(); ++p) {
    if (dof_[p] < 0) continue;
    force.segment<3>(dof_[p]) += mass_[p] * gravity;
    if (with_mass) {
      // The diagonal entry of each of the point's three columns.
      for (int c = 0; c < 3; ++c) {
        const Eigen::Index col = dof_[p] + c;
        const auto* inner = matrix_.innerIndexPtr();
        const auto* at = std::lower_bound(inner + matrix_.outerIndexPtr()[col], inner + matrix_.outerIndexPtr()[col + 1],
                                          static_cast<int>(col));
        values[at - inner] += mass_[p];
      }
    }
  }
  if (elastic_energy) *elastic_energy = energy;
}

StepStats CorotationalFem::measure(const Vec3& gravity) const {
  StepStats s;
  std::vector<double> energy(tets_.size()), ratio(tets_.size());
  tbb::parallel_for(std::size_t(0), tets_.size(), [&](std::size_t t) {
    const tet::Tet& v = tets_[t];
    const std::array<Vec3, 4>& g = gradients_[t];
    Mat3 F = Mat3::Zero();
    for (int b = 0; b < 4; ++b) F += x_[v[b]] * g[b].transpose();
    const Mat3 H = closest_rotation(F).transpose() * F - Mat3::Identity();
    const Mat3 e = 0.5 * (H + H.transpose());
    const Mat3 sigma = lambda_ * e.trace() * Mat3::Identity() + 2 * mu_ * e;
    energy[t] = 0.5 * rest_volume_[t] * (e.cwiseProduct(sigma)).sum();
    ratio[t] = F.determinant();
  });
  for (std::size_t t = 0; t < tets_.size(); ++t) {
    s.elastic_energy += energy[t];
    s.min_volume_ratio = std::min(s.min_volume_ratio, ratio[t]);
    if (!(ratio[t] > 0)) ++s.inverted_tets;
  }
  for (std::size_t p = 0; p < x_.size(); ++p) {
    s.kinetic_energy += 0.5 * mass_[p] * v_[p].squaredNorm();
    s.gravity_energy -= mass_[p] * gravity.dot(x_[p]);
  }
  return s;
}

StepStats CorotationalFem::step(const StepOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const double dt = options.dt;
  Eigen::VectorXd force;
  assemble(options.gravity, dt * (dt + damping_), true, force, nullptr);
  const Eigen::Index dofs = static_cast<Eigen::Index>(3 * free_points_);
  Eigen::VectorXd rhs(dofs), guess(dofs);
  for (std::size_t p = 0; p < x_.size(); ++p) {
    if (dof_[p] < 0) continue;
    rhs.segment<3>(dof_[p]) = mass_[p] * v_[p] + dt * force.segment<3>(dof_[p]);
    guess.segment<3>(dof_[p]) = v_[p];
  }
  StepStats stats;
  if (dofs > 0) {
    Eigen::VectorXd velocity;
    const bool direct = options.solver == Solver::direct ||
                        (options.solver == Solver::automatic && dofs <= options.direct_solver_max_dofs);
    if (direct) {
      // The pattern never changes: its ordering and symbolic factorization are done once.
      if (!direct_) {
        direct_ = std::make_shared<DirectSolver>();
        direct_->llt.analyzePattern(matrix_);
      }
      direct_->llt.factorize(matrix_);
      stats.converged = direct_->llt.info() == Eigen::Success;
      if (stats.converged) velocity = direct_->llt.solve(rhs);
      stats.iterations = 0;
    }
    if (!direct || !stats.converged) {
      Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper, Eigen::DiagonalPreconditioner<double>> cg;
      cg.setTolerance(options.tolerance);
      cg.setMaxIterations(options.max_iterations);
      cg.compute(matrix_);
      velocity = cg.solveWithGuess(rhs, guess);
      stats.iterations = static_cast<int>(cg.iterations());
      stats.converged = cg.info() == Eigen::Success;
    }
    const double norm = rhs.norm();
    stats.residual = norm > 0 ? (matrix_ * velocity - rhs).norm() / norm : 0.0;
    for (std::size_t p = 0; p < x_.size(); ++p) {
      if (dof_[p] < 0) continue;
      v_[p] = velocity.segment<3>(dof_[p]);
      x_[p] += dt * v_[p];
    }
  }
  take_state(stats, measure(options.gravity));
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return stats;
}

StepStats CorotationalFem::solve_static(const Vec3& gravity, double tolerance, int max_newton_iterations) {
  const auto t0 = std::chrono::steady_clock::now();
  bool any_fixed = false;
  for (std::size_t p = 0; p < x_.size(); ++p) any_fixed = any_fixed || (dof_[p] < 0 && mass_[p] > 0);
  if (!any_fixed) throw std::invalid_argument("a static solve needs fixed points (the body would be free)");
  StepStats stats;
  stats.converged = false;
  const Eigen::Index dofs = static_cast<Eigen::Index>(3 * free_points_);
  const double weight = std::max(total_mass() * gravity.norm(), 1e-300);
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper, Eigen::DiagonalPreconditioner<double>> cg;
  cg.setTolerance(1e-12);
  cg.setMaxIterations(20000);
  for (int it = 0; it < max_newton_iterations && dofs > 0; ++it) {
    Eigen::VectorXd force;
    assemble(gravity, 1.0, false, force, nullptr);
    stats.residual = force.norm() / weight;
    cg.compute(matrix_);
    const Eigen::VectorXd delta = cg.solve(force);
    stats.iterations += static_cast<int>(cg.iterations());
    for (std::size_t p = 0; p < x_.size(); ++p)
      if (dof_[p] >= 0) x_[p] += delta.segment<3>(dof_[p]);
    if (delta.lpNorm<Eigen::Infinity>() <= tolerance) {
      stats.converged = true;
      break;
    }
  }
  std::fill(v_.begin(), v_.end(), Vec3::Zero());
  take_state(stats, measure(gravity));
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return stats;
}

std::vector<char> points_below(const tet::TetMesh& mesh, const Vec3& up, double height) {
  std::vector<char> fixed(mesh.points.size(), 0);
  for (std::size_t p = 0; p < mesh.points.size(); ++p) fixed[p] = up.dot(mesh.points[p]) <= height;
  return fixed;
}

std::vector<char> points_of_part(const tet::TetMesh& mesh, const std::string& name) {
  const auto it = std::find(mesh.region_names.begin(), mesh.region_names.end(), name);
  if (it == mesh.region_names.end()) {
    std::string known;
    for (const std::string& n : mesh.region_names) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("no part named '" + name + "' (parts: " + known + ")");
  }
  const Index region = static_cast<Index>(it - mesh.region_names.begin());
  std::vector<char> fixed(mesh.points.size(), 0);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    if (mesh.tet_region[t] == region)
      for (Index p : mesh.tets[t]) fixed[p] = 1;
  return fixed;
}

}  // namespace simready::sim
