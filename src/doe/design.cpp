#include "demcal/doe/design.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "demcal/core/error.hpp"

namespace demcal::doe {

using core::InputError;

Design::Design(std::string kind, Coding coding, Eigen::MatrixXd coded, std::vector<bool> center,
               Eigen::MatrixXd dummies)
    : kind_(std::move(kind)),
      coding_(std::move(coding)),
      coded_(std::move(coded)),
      dummies_(std::move(dummies)),
      center_(std::move(center)) {
  if (coded_.cols() != static_cast<Eigen::Index>(coding_.size()))
    throw InputError("coded", fmt::format("needs one column per factor ({}), got {}",
                                          coding_.size(), coded_.cols()));
  if (!coded_.allFinite()) throw InputError("coded", "entries must be finite numbers");
  if (center_.size() != runs())
    throw InputError("center",
                     fmt::format("needs one flag per run ({}), got {}", runs(), center_.size()));
  if (dummies_.size() == 0)
    dummies_.resize(coded_.rows(), 0);
  else if (dummies_.rows() != coded_.rows())
    throw InputError("dummies",
                     fmt::format("needs one row per run ({}), got {}", runs(), dummies_.rows()));
  run_order_.resize(runs());
  std::iota(run_order_.begin(), run_order_.end(), std::size_t{0});
}

std::vector<std::string> Design::dummy_names() const {
  std::vector<std::string> out;
  for (Eigen::Index j = 0; j < dummies_.cols(); ++j) out.push_back(fmt::format("dummy{}", j + 1));
  return out;
}

std::size_t Design::n_center() const {
  return static_cast<std::size_t>(std::count(center_.begin(), center_.end(), true));
}

void Design::set_run_order(std::vector<std::size_t> order, std::optional<std::uint64_t> seed) {
  std::vector<bool> used(runs(), false);
  if (order.size() != runs())
    throw InputError("run_order",
                     fmt::format("needs one entry per run ({}), got {}", runs(), order.size()));
  for (std::size_t r = 0; r < order.size(); ++r) {
    if (order[r] >= runs() || used[order[r]])
      throw InputError(fmt::format("run_order[{}]", r),
                       fmt::format("must be a permutation of 0..{}; got {} (out of range or "
                                   "repeated)",
                                   runs() - 1, order[r]));
    used[order[r]] = true;
  }
  run_order_ = std::move(order);
  seed_ = seed;
}

Eigen::MatrixXd Design::in_run_order(const Eigen::MatrixXd& by_std_order) const {
  if (by_std_order.rows() != coded_.rows())
    throw InputError("by_std_order", fmt::format("needs one row per run ({}), got {}", runs(),
                                                 by_std_order.rows()));
  Eigen::MatrixXd out(by_std_order.rows(), by_std_order.cols());
  for (std::size_t r = 0; r < run_order_.size(); ++r)
    out.row(static_cast<Eigen::Index>(r)) =
        by_std_order.row(static_cast<Eigen::Index>(run_order_[r]));
  return out;
}

Design with_center_points(std::string kind, Coding coding, const Eigen::MatrixXd& points,
                          int n_center, const Eigen::MatrixXd& dummies) {
  core::require_in_range("n_center", static_cast<long long>(n_center), 0LL,
                         static_cast<long long>(max_center_points));
  const Eigen::Index n = points.rows(), c = static_cast<Eigen::Index>(n_center);
  Eigen::MatrixXd coded = Eigen::MatrixXd::Zero(n + c, points.cols());
  coded.topRows(n) = points;
  Eigen::MatrixXd extra;
  if (dummies.size() > 0) {
    if (dummies.rows() != n)
      throw InputError("dummies",
                       fmt::format("needs one row per point ({}), got {}", n, dummies.rows()));
    extra = Eigen::MatrixXd::Zero(n + c, dummies.cols());
    extra.topRows(dummies.rows()) = dummies;
  }
  std::vector<bool> center(static_cast<std::size_t>(n + c), false);
  std::fill(center.begin() + n, center.end(), true);
  return Design(std::move(kind), std::move(coding), std::move(coded), std::move(center),
                std::move(extra));
}

namespace {

// Uniform integer in [0, bound) by rejection on raw engine output. std::shuffle and
// std::uniform_int_distribution are implementation-defined, so they would make a recorded seed
// reproduce a different order under another standard library.
std::uint64_t uniform_below(std::mt19937_64& engine, std::uint64_t bound) {
  const std::uint64_t limit =
      std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % bound;
  std::uint64_t draw = engine();
  while (draw >= limit) draw = engine();
  return draw % bound;
}

}  // namespace

Design randomize_run_order(Design design, std::uint64_t seed) {
  std::vector<std::size_t> order(design.runs());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::mt19937_64 engine(seed);
  // Fisher–Yates: every permutation equally likely.
  for (std::size_t i = order.size(); i > 1; --i)
    std::swap(order[i - 1], order[uniform_below(engine, i)]);
  design.set_run_order(std::move(order), seed);
  return design;
}

Design latin_hypercube(Coding coding, int runs, std::uint64_t seed, int tries) {
  core::require_in_range("latin hypercube runs", static_cast<long long>(runs), 2, 10000);
  core::require_in_range("latin hypercube tries", static_cast<long long>(tries), 1, 10000);
  const auto k = static_cast<Eigen::Index>(coding.size());
  std::mt19937_64 engine(seed);
  auto uniform01 = [&] { return static_cast<double>(engine() >> 11) * 0x1.0p-53; };
  Eigen::MatrixXd best;
  double best_gap = -1;
  for (int t = 0; t < tries; ++t) {
    Eigen::MatrixXd x(runs, k);
    for (Eigen::Index d = 0; d < k; ++d) {
      std::vector<std::size_t> slice(static_cast<std::size_t>(runs));
      std::iota(slice.begin(), slice.end(), std::size_t{0});
      for (std::size_t i = slice.size(); i > 1; --i) std::swap(slice[i - 1], slice[uniform_below(engine, i)]);
      for (Eigen::Index r = 0; r < runs; ++r)
        x(r, d) = -1 + 2 * (static_cast<double>(slice[static_cast<std::size_t>(r)]) + uniform01()) / runs;
    }
    double gap = INFINITY;
    for (Eigen::Index a = 0; a < runs; ++a)
      for (Eigen::Index b = 0; b < a; ++b) gap = std::min(gap, (x.row(a) - x.row(b)).squaredNorm());
    if (gap > best_gap) best_gap = gap, best = x;
  }
  return Design("Latin hypercube", std::move(coding), best, std::vector<bool>(static_cast<std::size_t>(runs), false));
}

}  // namespace demcal::doe
