// Preconditioned conjugate gradient for the gas's pressure equation A·p = b (A symmetric positive
// definite, p [Pa]), stopping at ‖b − A·p‖ ≤ tol·‖b‖. The incomplete-Cholesky preconditioner M ≈ A
// is kept across solves: its fill-reducing ordering is computed once per sparsity pattern, and the
// factor is rebuilt only when A's diagonal has moved by more than `refactor_change` (relative, the
// largest over the rows) since it was built. A stale factor changes the iteration count, never the
// answer: every solve iterates with the current A to the same residual.
#pragma once
#include <memory>

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace demcal::dem {

class PressureSolver {
public:
  struct Result {
    bool converged = false;
    int iterations = 0;
    double relative_residual = 0.0;
  };

  explicit PressureSolver(double refactor_change = 0.1);
  ~PressureSolver();
  PressureSolver(PressureSolver&&) noexcept;
  PressureSolver& operator=(PressureSolver&&) noexcept;

  // x holds the initial guess on entry and the solution on return.
  Result solve(const Eigen::SparseMatrix<double>& a, const Eigen::VectorXd& b, Eigen::VectorXd& x, double tolerance,
               int max_iterations);
  // Forget the ordering (the caller's sparsity pattern changed: cells turned solid, boundaries moved).
  void reset();
  long factorizations() const { return factorizations_; }
  long solves() const { return solves_; }

private:
  struct Factor;
  std::unique_ptr<Factor> factor_;
  double refactor_change_;
  long factorizations_ = 0, solves_ = 0;
};

}  // namespace demcal::dem
