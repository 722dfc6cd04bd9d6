// An experimental design: a coded run matrix X (runs × factors, standard order) with its Coding,
// so the natural-unit run matrix is ξ_rj = c_j + h_j·X_rj; plus an execution order of the runs.
#pragma once
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "demcal/doe/coding.hpp"

namespace demcal::doe {

class Design {
 public:
  // coded: runs × coding.size(), rows in standard order. center[r] marks replicated centre
  // runs (the source of pure error). dummies: coded columns assigned to no factor (a
  // Plackett–Burman design uses them to estimate error); empty or runs × d.
  Design(std::string kind, Coding coding, Eigen::MatrixXd coded, std::vector<bool> center,
         Eigen::MatrixXd dummies = {});

  const std::string& kind() const noexcept { return kind_; }
  const Coding& coding() const noexcept { return coding_; }
  std::size_t runs() const noexcept { return static_cast<std::size_t>(coded_.rows()); }
  std::size_t factors() const noexcept { return coding_.size(); }

  const Eigen::MatrixXd& coded() const noexcept { return coded_; }
  Eigen::MatrixXd natural() const { return coding_.to_natural(coded_); }

  const Eigen::MatrixXd& dummies() const noexcept { return dummies_; }
  // "dummy1", "dummy2", ... one per dummy column.
  std::vector<std::string> dummy_names() const;

  bool is_center(std::size_t std_index) const { return center_.at(std_index); }
  const std::vector<bool>& center() const noexcept { return center_; }
  std::size_t n_center() const;

  // run_order()[r] is the standard-order index of the r-th run executed (0-based).
  const std::vector<std::size_t>& run_order() const noexcept { return run_order_; }
  // Seed of the randomization that produced run_order(); empty for standard order.
  const std::optional<std::uint64_t>& seed() const noexcept { return seed_; }
  // Throws InputError unless order is a permutation of 0..runs()−1.
  void set_run_order(std::vector<std::size_t> order, std::optional<std::uint64_t> seed);
  // Rows of a per-run matrix (e.g. natural()) rearranged from standard order into run order.
  Eigen::MatrixXd in_run_order(const Eigen::MatrixXd& by_std_order) const;

 private:
  std::string kind_;
  Coding coding_;
  Eigen::MatrixXd coded_;
  Eigen::MatrixXd dummies_;
  std::vector<bool> center_;
  std::vector<std::size_t> run_order_;
  std::optional<std::uint64_t> seed_;
};

// Upper bound on replicated centre points a generator accepts; more is almost surely a typo.
inline constexpr int max_center_points = 100;

// Design from non-centre points (rows, standard order) followed by n_center centre runs
// (0 ≤ n_center ≤ max_center_points); dummies, if given, has one row per point and is 0 at
// the centre runs.
Design with_center_points(std::string kind, Coding coding, const Eigen::MatrixXd& points,
                          int n_center, const Eigen::MatrixXd& dummies = {});

// Returns the design with a run order drawn from std::mt19937_64 seeded with `seed`; the same
// seed gives the same order on every platform, and the design records the seed.
Design randomize_run_order(Design design, std::uint64_t seed);

// A maximin Latin hypercube of `runs` points in the coded box: each factor's range cut into `runs`
// equal slices, one point per slice (at a uniform place inside it), slices paired by seeded random
// permutations; of `tries` such designs the one whose closest two points are farthest apart.
// The same seed gives the same design on every platform. InputError unless 2 ≤ runs ≤ 10,000.
Design latin_hypercube(Coding coding, int runs, std::uint64_t seed, int tries = 50);

}  // namespace demcal::doe
