#include "demcal/dem/pressure_solver.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <algorithm>
#include <cmath>

namespace demcal::dem {

struct PressureSolver::Factor {
  Eigen::IncompleteCholesky<double> cholesky;
  Eigen::VectorXd diagonal;          // A's diagonal when the factor was built
  Eigen::VectorXd inverse_diagonal;  // the Jacobi fallback when incomplete Cholesky breaks down
  Eigen::Index rows = -1, nonzeros = -1;
  bool analysed = false, factored = false, jacobi = false;
};

PressureSolver::PressureSolver(double refactor_change) : factor_(std::make_unique<Factor>()), refactor_change_(refactor_change) {}
PressureSolver::~PressureSolver() = default;
PressureSolver::PressureSolver(PressureSolver&&) noexcept = default;
PressureSolver& PressureSolver::operator=(PressureSolver&&) noexcept = default;

void PressureSolver::reset() { factor_ = std::make_unique<Factor>(); }

PressureSolver::Result PressureSolver::solve(const Eigen::SparseMatrix<double>& a, const Eigen::VectorXd& b, Eigen::VectorXd& x,
                                             double tolerance, int max_iterations) {
  ++solves_;
  if (a.rows() != factor_->rows || a.nonZeros() != factor_->nonzeros) {
    reset();
    factor_->rows = a.rows();
    factor_->nonzeros = a.nonZeros();
  }
  Factor& f = *factor_;
  const Eigen::VectorXd diagonal = a.diagonal();
  bool refactor = !f.factored;
  if (!refactor)
    refactor = ((diagonal - f.diagonal).cwiseAbs().array() / f.diagonal.cwiseAbs().array()).maxCoeff() > refactor_change_;
  if (refactor) {
    if (!f.analysed) {
      f.cholesky.analyzePattern(a);
      f.analysed = true;
    }
    f.cholesky.factorize(a);
    f.jacobi = f.cholesky.info() != Eigen::Success;
    f.inverse_diagonal = diagonal.cwiseInverse();
    f.diagonal = diagonal;
    f.factored = true;
    ++factorizations_;
  }
  auto precondition = [&](const Eigen::VectorXd& r) -> Eigen::VectorXd {
    if (f.jacobi) return f.inverse_diagonal.cwiseProduct(r);
    return f.cholesky.solve(r);
  };

  Result out;
  const double b_norm = b.norm();
  if (b_norm == 0.0) {
    x.setZero();
    out.converged = true;
    return out;
  }
  Eigen::VectorXd r = b - a * x;
  double r_norm = r.norm();
  Eigen::VectorXd z = precondition(r), p = z, ap(x.size());
  double rz = r.dot(z);
  while (r_norm > tolerance * b_norm && out.iterations < max_iterations) {
    ap.noalias() = a * p;
    const double alpha = rz / p.dot(ap);
    x += alpha * p;
    r -= alpha * ap;
    r_norm = r.norm();
    ++out.iterations;
    if (r_norm <= tolerance * b_norm) break;
    z = precondition(r);
    const double rz_next = r.dot(z);
    p = z + (rz_next / rz) * p;
    rz = rz_next;
  }
  out.relative_residual = r_norm / b_norm;
  out.converged = out.relative_residual <= tolerance;
  return out;
}

}  // namespace demcal::dem
