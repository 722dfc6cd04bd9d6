#include <doctest/doctest.h>

#include <cmath>

#include "demcal/core/error.hpp"
#include "demcal/core/json_field.hpp"

using demcal::core::InputError;
using demcal::core::require_in_range;

TEST_CASE("require_in_range names the field and the range") {
  CHECK_NOTHROW(require_in_range("x", 0.5, 0.0, 1.0));
  try {
    require_in_range("materials.seed.poisson", 0.7, 0.0, 0.5);
    FAIL("expected an InputError");
  } catch (const InputError& e) {
    CHECK(e.field() == "materials.seed.poisson");
    CHECK(std::string(e.what()).find("[0, 0.5]") != std::string::npos);
  }
  CHECK_THROWS_AS(require_in_range("x", std::nan(""), 0.0, 1.0), InputError);
  CHECK_THROWS_AS(require_in_range("n", 3LL, 4LL, 7LL), InputError);
}

TEST_CASE("get_as: a count or a seed takes only a whole number in its range, a flag only true or false") {
  using demcal::core::get_as;
  using nlohmann::json;
  CHECK(get_as<int>(json(3), "jobs") == 3);
  CHECK(get_as<std::uint64_t>(json(18446744073709551615ULL), "seed") == 18446744073709551615ULL);
  CHECK_THROWS_WITH_AS(get_as<int>(json(2.5), "jobs"), doctest::Contains("jobs: must be a whole number, not 2.5"), InputError);
  CHECK_THROWS_WITH_AS(get_as<int>(json(2.0), "jobs"), doctest::Contains("whole number"), InputError);
  CHECK_THROWS_WITH_AS(get_as<int>(json(true), "jobs"), doctest::Contains("whole number"), InputError);
  CHECK_THROWS_WITH_AS(get_as<std::uint64_t>(json(-1), "seed"), doctest::Contains("seed: value -1 is outside the allowed range [0, "), InputError);
  CHECK_THROWS_WITH_AS(get_as<int>(json(3000000000LL), "jobs"), doctest::Contains("outside the allowed range"), InputError);
  CHECK_THROWS_WITH_AS(get_as<bool>(json(1), "progress"), doctest::Contains("progress: must be true or false"), InputError);
  CHECK(get_as<double>(json(2), "x") == 2.0);
}

TEST_CASE("read_number_fields: a whole-number field refuses a fraction instead of truncating it") {
  double n = 0, x = 0;
  const std::vector<demcal::core::NumberField> f{{"orientations", &n, 1, 10, 1, true}, {"height", &x, 0, 1, 1}};
  demcal::core::read_number_fields(nlohmann::json{{"orientations", 4}, {"height", 0.5}}, "rebound", f);
  CHECK(n == 4);
  CHECK_THROWS_WITH_AS(demcal::core::read_number_fields(nlohmann::json{{"orientations", 2.5}}, "rebound", f),
                       doctest::Contains("rebound.orientations: must be a whole number, not 2.5"), InputError);
}
