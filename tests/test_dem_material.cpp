#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "demcal/core/error.hpp"
#include "demcal/dem/material.hpp"
#include "demcal/dem/time_step.hpp"

using namespace demcal::dem;
using demcal::core::InputError;

namespace {
std::string message_of(auto&& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("material: E from G and nu, effective pair quantities as the issue states") {
  const Material powder{"powder", 3e7, 0.296, 1833};
  CHECK(powder.youngs_modulus() == doctest::Approx(7.776e7));  // paper: 7.78e7
  const Material seed{"seed", 1.25e7, 0.3, 1279};
  const double e1 = powder.youngs_modulus(), e2 = seed.youngs_modulus();
  const double es = 1.0 / ((1 - 0.296 * 0.296) / e1 + (1 - 0.09) / e2);
  CHECK(effective_youngs_modulus(powder, seed) == doctest::Approx(es).epsilon(1e-14));
  const double gs = 1.0 / ((2 - 0.296) / 3e7 + (2 - 0.3) / 1.25e7);
  CHECK(effective_shear_modulus(powder, seed) == doctest::Approx(gs).epsilon(1e-14));
  CHECK(effective_radius(1.0, 3.0) == doctest::Approx(0.75));
  CHECK(effective_radius(2.0, INFINITY) == 2.0);
  CHECK(effective_mass(2.0, 2.0) == doctest::Approx(1.0));
  CHECK(effective_mass(2.0, INFINITY) == doctest::Approx(2.0));
  CHECK(effective_mass(INFINITY, INFINITY) == 0.0);
  CHECK(damping_ratio_beta(1.0) == 0.0);
  const double b = damping_ratio_beta(0.5);
  CHECK(b == doctest::Approx(std::log(0.5) / std::sqrt(std::log(0.5) * std::log(0.5) + M_PI * M_PI)));
}

TEST_CASE("material: validation names the field and the allowed range") {
  CHECK(message_of([] { validate(Material{"m", 1e7, 0.5, 1000}, "materials[0]"); })
            .find("materials[0].poisson_ratio") != std::string::npos);
  CHECK(message_of([] { validate(Material{"m", 1e7, -1.0, 1000}, "m"); }).find("(-1, 0.5)") != std::string::npos);
  CHECK_NOTHROW(validate(Material{"m", 1e7, 0.499, 1000}, "m"));
  CHECK_NOTHROW(validate(Material{"m", 1e7, -0.99, 1000}, "m"));
  CHECK_THROWS_AS(validate(Material{"m", -1.0, 0.3, 1000}, "m"), InputError);
  CHECK_THROWS_AS(validate(Material{"m", 1e7, 0.3, 0.0}, "m"), InputError);

  PairParams p;
  p.restitution = 0.0;
  CHECK(message_of([&] { validate(p, "pair"); }).find("pair.restitution") != std::string::npos);
  CHECK(message_of([&] { validate(p, "pair"); }).find("(0, 1]") != std::string::npos);
  p.restitution = 1.0;
  CHECK_NOTHROW(validate(p, "pair"));
  p.restitution = 1.01;
  CHECK_THROWS_AS(validate(p, "pair"), InputError);
  p.restitution = 0.5;
  p.static_friction = -0.1;
  CHECK(message_of([&] { validate(p, "pair"); }).find("pair.static_friction") != std::string::npos);
  p.static_friction = 0.0;
  p.rolling_friction = -1e-3;
  CHECK_THROWS_AS(validate(p, "pair"), InputError);
  p.rolling_friction = 0.0;
  p.surface_energy = -0.1;
  CHECK(message_of([&] { validate(p, "pair"); }).find("pair.surface_energy") != std::string::npos);
}

TEST_CASE("material: model keywords come from one registry") {
  CHECK(normal_model_from_keyword("jkr") == NormalModel::jkr);
  CHECK(rolling_model_from_keyword("type_c") == RollingModel::epsd);
  CHECK(keyword(RollingModel::constant_torque) == "type_a");
  CHECK(message_of([] { rolling_model_from_keyword("type_b"); }).find("none, type_a, type_c") != std::string::npos);
}

TEST_CASE("interaction table: symmetric, validated, derived constants") {
  InteractionTable t({Material{"a", 1e7, 0.3, 1000}, Material{"b", 7e10, 0.3, 7800}});
  PairParams p;
  p.restitution = 0.5;
  t.set_pair(0, 1, p);
  CHECK(t.is_set(1, 0));
  CHECK(t.pair(1, 0).damping_factor == doctest::Approx(-2 * std::sqrt(5.0 / 6.0) * damping_ratio_beta(0.5)));
  CHECK(t.pair(0, 1).e_star == doctest::Approx(effective_youngs_modulus(t.material(0), t.material(1))));
  CHECK_THROWS_AS(t.set_pair(0, 2, p), InputError);
  CHECK_THROWS_AS(InteractionTable({Material{"bad", 1e7, 0.6, 1000}}), InputError);
}

TEST_CASE("rayleigh time of the paper's scaled powder") {
  const Material powder{"powder", 3e7, 0.296, 1833};
  const double tr = rayleigh_time(0.635e-3, powder);
  CHECK(tr == doctest::Approx(M_PI * 0.635e-3 * std::sqrt(1833 / 3e7) / (0.1631 * 0.296 + 0.8766)));
  CHECK(0.2 * tr == doctest::Approx(3.37e-6).epsilon(0.01));  // the bench's 3.3e-6 s is 20 %
}
