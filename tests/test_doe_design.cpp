#include <doctest/doctest.h>

#include <algorithm>
#include <map>
#include <numeric>

#include "demcal/core/error.hpp"
#include "demcal/doe/design.hpp"
#include "demcal/doe/response_surface.hpp"

using demcal::core::InputError;
using namespace demcal::doe;

namespace {
Coding table5_bcg() {
  return Coding({{"B", 0.7, 0.9, "-"}, {"C", 0.25, 0.45, "-"}, {"G", 0.1, 0.3, "J/m^2"}});
}

bool is_permutation_of_indices(std::vector<std::size_t> order) {
  std::sort(order.begin(), order.end());
  for (std::size_t i = 0; i < order.size(); ++i)
    if (order[i] != i) return false;
  return true;
}
}  // namespace

TEST_CASE("a new design is in standard order with no seed") {
  const Design d = box_behnken(table5_bcg(), 5);
  std::vector<std::size_t> identity(d.runs());
  std::iota(identity.begin(), identity.end(), std::size_t{0});
  CHECK(d.run_order() == identity);
  CHECK_FALSE(d.seed().has_value());
  CHECK(d.in_run_order(d.coded()) == d.coded());
  CHECK(d.natural()(0, 0) == doctest::Approx(0.7));
  CHECK(d.dummies().cols() == 0);
}

TEST_CASE("randomized run order is a seeded, reproducible permutation") {
  const Design d = box_behnken(table5_bcg(), 5);
  const Design a = randomize_run_order(d, 42);
  const Design b = randomize_run_order(d, 42);
  const Design c = randomize_run_order(d, 43);
  CHECK(is_permutation_of_indices(a.run_order()));
  CHECK(a.run_order() == b.run_order());
  CHECK(a.run_order() != c.run_order());
  CHECK(a.run_order() != d.run_order());
  REQUIRE(a.seed().has_value());
  CHECK(*a.seed() == 42);
  CHECK(a.coded() == d.coded());  // standard-order matrix untouched
  const Eigen::MatrixXd in_order = a.in_run_order(a.coded());
  for (std::size_t r = 0; r < a.runs(); ++r)
    CHECK(in_order.row(static_cast<Eigen::Index>(r)) ==
          a.coded().row(static_cast<Eigen::Index>(a.run_order()[r])));
}

TEST_CASE("randomization draws every permutation about equally often") {
  // 3 runs: 6 permutations, 6000 seeds → 1000 expected each; 4σ ≈ 115.
  Design small("test", Coding({{"x", 0, 1, "-"}}), Eigen::MatrixXd::Zero(3, 1),
               std::vector<bool>(3, false));
  std::map<std::vector<std::size_t>, int> counts;
  for (std::uint64_t seed = 0; seed < 6000; ++seed)
    ++counts[randomize_run_order(small, seed).run_order()];
  CHECK(counts.size() == 6);
  for (const auto& [order, n] : counts) CHECK(std::abs(n - 1000) < 115);
}

TEST_CASE("design construction and run order are validated") {
  const Coding c = table5_bcg();
  CHECK_THROWS_WITH_AS(Design("x", c, Eigen::MatrixXd::Zero(2, 2), {false, false}),
                       doctest::Contains("coded:"), InputError);
  CHECK_THROWS_WITH_AS(Design("x", c, Eigen::MatrixXd::Zero(2, 3), {false}),
                       doctest::Contains("center:"), InputError);
  CHECK_THROWS_WITH_AS(
      Design("x", c, Eigen::MatrixXd::Zero(2, 3), {false, false}, Eigen::MatrixXd::Zero(3, 1)),
      doctest::Contains("dummies:"), InputError);
  Design d("x", c, Eigen::MatrixXd::Zero(3, 3), {true, true, true});
  CHECK(d.n_center() == 3);
  CHECK_THROWS_WITH_AS(d.set_run_order({0, 0, 1}, std::nullopt), doctest::Contains("run_order[1]:"),
                       InputError);
  CHECK_THROWS_WITH_AS(d.set_run_order({0, 1}, std::nullopt), doctest::Contains("run_order:"),
                       InputError);
  d.set_run_order({2, 0, 1}, std::nullopt);
  CHECK(d.run_order() == std::vector<std::size_t>{2, 0, 1});
}

TEST_CASE("latin hypercube: one point per slice of every factor, repeatable by seed, spread better than one random draw") {
  const Coding c({{"a", 0, 1, "-"}, {"b", 10, 20, "-"}, {"c", -1, 1, "-"}});
  const Design d = latin_hypercube(c, 8, 3);
  REQUIRE(d.runs() == 8);
  for (Eigen::Index f = 0; f < 3; ++f) {
    std::vector<int> hits(8, 0);
    for (Eigen::Index r = 0; r < 8; ++r) {
      const double v = d.coded()(r, f);
      REQUIRE(v >= -1);
      REQUIRE(v < 1);
      ++hits[static_cast<std::size_t>((v + 1) / 2 * 8)];
    }
    CHECK(std::all_of(hits.begin(), hits.end(), [](int h) { return h == 1; }));
  }
  CHECK(latin_hypercube(c, 8, 3).coded() == d.coded());
  CHECK(latin_hypercube(c, 8, 4).coded() != d.coded());
  auto min_gap = [](const Eigen::MatrixXd& x) {
    double g = 1e300;
    for (Eigen::Index a = 0; a < x.rows(); ++a)
      for (Eigen::Index b = 0; b < a; ++b) g = std::min(g, (x.row(a) - x.row(b)).norm());
    return g;
  };
  CHECK(min_gap(d.coded()) >= min_gap(latin_hypercube(c, 8, 3, 1).coded()));
  CHECK_THROWS_AS(latin_hypercube(c, 1, 3), InputError);
}
