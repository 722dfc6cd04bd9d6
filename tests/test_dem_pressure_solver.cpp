// The gas's pressure solver: preconditioned CG reaches the requested residual on the current matrix
// whether its incomplete-Cholesky factor is fresh or reused, and it refactors only when the matrix's
// diagonal moves past the threshold.
#include <doctest/doctest.h>

#include <vector>

#include "demcal/dem/pressure_solver.hpp"

using demcal::dem::PressureSolver;

namespace {
// The 2-D five-point Laplacian on an n × n grid with a Dirichlet rim, plus `shift` on the diagonal.
Eigen::SparseMatrix<double> laplacian(int n, double shift) {
  std::vector<Eigen::Triplet<double>> t;
  auto id = [n](int i, int j) { return i + n * j; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      t.emplace_back(id(i, j), id(i, j), 4.0 + shift);
      if (i + 1 < n) t.emplace_back(id(i, j), id(i + 1, j), -1.0), t.emplace_back(id(i + 1, j), id(i, j), -1.0);
      if (j + 1 < n) t.emplace_back(id(i, j), id(i, j + 1), -1.0), t.emplace_back(id(i, j + 1), id(i, j), -1.0);
    }
  Eigen::SparseMatrix<double> a(n * n, n * n);
  a.setFromTriplets(t.begin(), t.end());
  return a;
}
}  // namespace

TEST_CASE("pressure solver: a reused factor changes the iterations, not the answer, and refactors past the threshold") {
  const int n = 30;
  const Eigen::VectorXd exact = Eigen::VectorXd::LinSpaced(n * n, -1.0, 2.0);
  PressureSolver solver(0.1);
  const double tolerance = 1e-10;
  auto residual = [&](const Eigen::SparseMatrix<double>& a, const Eigen::VectorXd& x) { return (a * exact - a * x).norm() / (a * exact).norm(); };

  const auto a0 = laplacian(n, 0.0);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n * n);
  const auto first = solver.solve(a0, a0 * exact, x, tolerance, 1000);
  CHECK(first.converged);
  CHECK(residual(a0, x) <= tolerance * 1.0001);
  CHECK(solver.factorizations() == 1);

  // Diagonal up 5 % (0.2 of 4): within the threshold, the factor of a0 preconditions a1.
  const auto a1 = laplacian(n, 0.2);
  x.setZero();
  const auto reused = solver.solve(a1, a1 * exact, x, tolerance, 1000);
  CHECK(reused.converged);
  CHECK(residual(a1, x) <= tolerance * 1.0001);
  CHECK((x - exact).norm() / exact.norm() < 1e-8);
  CHECK(solver.factorizations() == 1);

  // Diagonal up 50 %: refactored.
  const auto a2 = laplacian(n, 2.0);
  x.setZero();
  const auto fresh = solver.solve(a2, a2 * exact, x, tolerance, 1000);
  CHECK(fresh.converged);
  CHECK(residual(a2, x) <= tolerance * 1.0001);
  CHECK(solver.factorizations() == 2);

  // A different pattern (another grid) starts over; a zero right-hand side gives zero.
  const auto a3 = laplacian(n + 1, 0.0);
  Eigen::VectorXd y = Eigen::VectorXd::Ones((n + 1) * (n + 1));
  const auto zero = solver.solve(a3, Eigen::VectorXd::Zero((n + 1) * (n + 1)), y, tolerance, 1000);
  CHECK(zero.converged);
  CHECK(y.norm() == 0.0);
  CHECK(solver.solves() == 4);
}
