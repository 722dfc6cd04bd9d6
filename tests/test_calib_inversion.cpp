#include <doctest/doctest.h>

#include <cmath>

#include "demcal/calib/inversion.hpp"
#include "demcal/core/error.hpp"

using namespace demcal;

TEST_CASE("one target, two factors: the solution closest to the centre and the solution set") {
  calib::ResponseTarget t{"sum", [](const Eigen::VectorXd& x) { return x[0] + x[1]; }, 0.5, 1};
  calib::InversionOptions o;
  o.seed = 42;
  o.solution_samples = 50;
  const auto r = calib::invert({t}, 2, o);
  REQUIRE(r.target_reached);
  CHECK(r.chosen[0] == doctest::Approx(0.25).epsilon(1e-4));
  CHECK(r.chosen[1] == doctest::Approx(0.25).epsilon(1e-4));
  CHECK(r.solution_set.size() == 50);
  for (const auto& x : r.solution_set) CHECK(std::abs(x[0] + x[1] - 0.5) <= o.tolerance);
  CHECK(r.solution_max[0] - r.solution_min[0] > 0.5);  // the set is a line, not a point
  const auto again = calib::invert({t}, 2, o);
  CHECK(again.solution_set.front() == r.solution_set.front());  // same seed, same sample
}

TEST_CASE("a reference point moves the chosen solution, two targets make it unique") {
  calib::ResponseTarget sum{"sum", [](const Eigen::VectorXd& x) { return x[0] + x[1]; }, 0.5, 1};
  calib::InversionOptions o;
  o.reference = Eigen::Vector2d(1, 0);
  const auto r = calib::invert({sum}, 2, o);
  CHECK(r.chosen[0] == doctest::Approx(0.75).epsilon(1e-4));
  calib::ResponseTarget diff{"diff", [](const Eigen::VectorXd& x) { return x[0] - x[1]; }, 0.1, 1};
  const auto u = calib::invert({sum, diff}, 2, {});
  REQUIRE(u.target_reached);
  CHECK(u.chosen[0] == doctest::Approx(0.3).epsilon(1e-4));
  CHECK(u.chosen[1] == doctest::Approx(0.2).epsilon(1e-4));
}

TEST_CASE("an unreachable target is reported, with the active bounds") {
  calib::ResponseTarget t{"lin", [](const Eigen::VectorXd& x) { return 2 * x[0]; }, 5, 1};
  const auto r = calib::invert({t}, 1, {});
  CHECK_FALSE(r.target_reached);
  CHECK(r.chosen[0] == doctest::Approx(1));
  CHECK(r.active_bounds == std::vector<int>{0});
  CHECK(r.misfit == doctest::Approx(3));
  CHECK(r.solution_set.empty());
}

TEST_CASE("inversion input errors name the field") {
  calib::ResponseTarget t{"x", [](const Eigen::VectorXd& x) { return x[0]; }, 0, -1};
  CHECK_THROWS_WITH_AS(calib::invert({t}, 1, {}), doctest::Contains("targets[0].weight"), core::InputError);
  CHECK_THROWS_AS(calib::invert({}, 1, {}), core::InputError);
  calib::InversionOptions o;
  o.reference = Eigen::Vector3d::Zero();
  t.weight = 1;
  CHECK_THROWS_WITH_AS(calib::invert({t}, 1, o), doctest::Contains("inversion.reference"), core::InputError);
}
