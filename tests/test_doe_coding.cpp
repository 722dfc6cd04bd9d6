#include <doctest/doctest.h>

#include <cmath>
#include <limits>

#include "demcal/core/error.hpp"
#include "demcal/doe/coding.hpp"

using demcal::core::InputError;
using namespace demcal::doe;

namespace {
// Table 5 of the paper: the three factors kept after screening.
Coding table5_bcg() {
  return Coding({{"B", 0.7, 0.9, "-"}, {"C", 0.25, 0.45, "-"}, {"G", 0.1, 0.3, "J/m^2"}});
}
}  // namespace

TEST_CASE("coding maps low, centre, high to -1, 0, +1 and back") {
  const Coding c = table5_bcg();
  CHECK(c.size() == 3);
  CHECK(c.to_coded(0, 0.7) == doctest::Approx(-1.0));
  CHECK(c.to_coded(0, 0.8) == doctest::Approx(0.0));
  CHECK(c.to_coded(0, 0.9) == doctest::Approx(1.0));
  CHECK(c.to_coded(2, 0.14) == doctest::Approx(-0.6));
  CHECK(c.to_natural(1, 1.0) == doctest::Approx(0.45));
  CHECK(c.to_natural(1, -2.0) == doctest::Approx(0.15));  // outside the cube: no clamping
  CHECK(c.centre(2) == doctest::Approx(0.2));
  CHECK(c.half_range(2) == doctest::Approx(0.1));
  CHECK(c.index_of("G") == 2);
  CHECK(c.names() == std::vector<std::string>{"B", "C", "G"});
}

TEST_CASE("coding round trip on matrices and points") {
  const Coding c = table5_bcg();
  Eigen::MatrixXd natural(4, 3);
  natural << 0.7, 0.25, 0.1, 0.83, 0.31, 0.27, 1.3, -0.2, 0.0, 0.9, 0.45, 0.3;
  const Eigen::MatrixXd coded = c.to_coded(natural);
  CHECK(coded(1, 0) == doctest::Approx((0.83 - 0.8) / 0.1));
  CHECK((c.to_natural(coded) - natural).cwiseAbs().maxCoeff() < 1e-14);
  const Eigen::Vector3d p(0.2, -0.7, 1.5);
  CHECK((c.point_to_coded(c.point_to_natural(p)) - p).norm() < 1e-14);
  CHECK_THROWS_WITH_AS(c.to_natural(Eigen::MatrixXd::Zero(2, 2)),
                       doctest::Contains("coded matrix:"), InputError);
}

TEST_CASE("bad factors are rejected with the field named") {
  CHECK_THROWS_WITH_AS(Coding({{"B", 0.9, 0.7}}), doctest::Contains("factors[0].high:"),
                       InputError);
  CHECK_THROWS_WITH_AS(Coding({{"B", 0.7, 0.7}}), doctest::Contains("greater than low"),
                       InputError);
  CHECK_THROWS_WITH_AS(Coding({{"B", 0.7, 0.9}, {"B", 0.1, 0.3}}),
                       doctest::Contains("factors[1].name:"), InputError);
  CHECK_THROWS_WITH_AS(Coding({{"", 0.7, 0.9}}), doctest::Contains("factors[0].name:"), InputError);
  CHECK_THROWS_WITH_AS(Coding({{"B", std::numeric_limits<double>::quiet_NaN(), 0.9}}),
                       doctest::Contains("factors[0].low:"), InputError);
  CHECK_THROWS_WITH_AS(Coding({{"B", 0.0, std::numeric_limits<double>::infinity()}}),
                       doctest::Contains("factors[0].high:"), InputError);
  CHECK_THROWS_WITH_AS(table5_bcg().index_of("Z"), doctest::Contains("known factors are"),
                       InputError);
}

TEST_CASE("coding: a coded bound or centre reached with round-off maps to the bound or centre exactly") {
  const Coding c({{"gamma", 0.0, 0.4, "J/m^2"}});
  double coded = 0.0;
  for (int s = 0; s < 10; ++s) coded -= 0.1;  // ten steps of 0.1 from the centre: −0.9999999999999999
  REQUIRE(coded != -1.0);
  CHECK(c.to_natural(0, coded) == 0.0);
  CHECK(c.to_natural(0, 1.0 - 1e-15) == 0.4);
  CHECK(c.to_natural(0, 1e-14) == 0.2);
  CHECK(c.to_natural(0, -0.5) == doctest::Approx(0.1));
}
