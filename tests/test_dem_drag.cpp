// Air drag (the paper's Eq. 13–15) against its limits and the analytic terminal velocities.
#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "demcal/core/error.hpp"
#include "demcal/dem/clump.hpp"
#include "demcal/dem/drag.hpp"
#include "demcal/dem/system.hpp"

using namespace demcal::dem;

TEST_CASE("drag coefficient: Stokes, Allen and Newton branches, continuous where they meet") {
  CHECK(drag::paper_drag_coefficient(0.1) == doctest::Approx(240.0));
  CHECK(drag::paper_drag_coefficient(100.0) == doctest::Approx(1.0));
  CHECK(drag::paper_drag_coefficient(1e4) == doctest::Approx(0.44));
  for (double re : {drag::stokes_allen_reynolds, drag::allen_newton_reynolds}) {
    const double below = drag::paper_drag_coefficient(re * (1 - 1e-9)), above = drag::paper_drag_coefficient(re * (1 + 1e-9));
    CHECK(below == doctest::Approx(above).epsilon(1e-3));
  }
}

TEST_CASE("terminal velocity: Stokes and Newton limits of the law") {
  AirDrag air;
  air.enabled = true;
  const double g = 9.81;
  // 20 µm glass bead: Stokes, v = g·d²·(ρs − ρ)/(18μ).
  const double d1 = 20e-6, rho1 = 2500;
  const double stokes = g * d1 * d1 * (rho1 - air.density) / (18 * air.viscosity);
  CHECK(terminal_velocity(air, d1, rho1) == doctest::Approx(stokes).epsilon(1e-6));
  // 5 mm steel ball: Newton, v = √(4·g·d·(ρs − ρ)/(3·ρ·0.44)).
  const double d2 = 5e-3, rho2 = 7800;
  const double newton = std::sqrt(4 * g * d2 * (rho2 - air.density) / (3 * air.density * 0.44));
  CHECK(terminal_velocity(air, d2, rho2) == doctest::Approx(newton).epsilon(1e-6));
  // The shape factor scales C_D: in the Newton regime v ∝ factor^(−1/2).
  air.factor = 4;
  CHECK(terminal_velocity(air, d2, rho2) == doctest::Approx(newton / 2).epsilon(1e-6));
  MESSAGE(fmt::format("Stokes {:.4g} m/s, Newton {:.4g} m/s", stokes, newton));
}

TEST_CASE("a sphere and a seed clump falling in still air reach the law's terminal velocity") {
  const Material powder{"powder", 3e5, 0.296, 1833};  // soft: no contacts, a longer Rayleigh step
  InteractionTable t({powder});
  t.set_pair(0, 0, PairParams{});
  SystemOptions o;
  o.air.enabled = true;
  o.max_time_step_fraction = 10;  // no contacts: only the drag time scale matters
  SUBCASE("powder particle, 0.212 mm (Allen regime)") {
    System s(t, o);
    const double d = 0.212e-3;
    s.add_sphere(SphereSpec{Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), d / 2, 0});
    s.set_time_step(1e-4);
    s.run(20000);  // 2 s ≈ 8 relaxation times v_t/g
    const double vt = terminal_velocity(o.air, d, powder.density);
    MESSAGE(fmt::format("sphere: {:.4f} m/s, law {:.4f} m/s", -s.velocity(0).z(), vt));
    CHECK(-s.velocity(0).z() == doctest::Approx(vt).epsilon(0.005));
  }
  SUBCASE("red clover seed clump: its volume-equivalent sphere") {
    InteractionTable ts({Material{"seed", 1e5, 0.4, 1279}});
    ts.set_pair(0, 0, PairParams{});
    System s(ts, o);
    const ClumpTemplate seed = red_clover_seed_template();
    s.add_clump(seed, ClumpSpec{});
    s.set_time_step(5e-4);
    s.run(12000);  // 6 s ≈ 8 relaxation times
    const double d = std::cbrt(6 * seed.properties.volume / std::numbers::pi);
    const double vt = terminal_velocity(o.air, d, 1279);
    MESSAGE(fmt::format("clump: {:.4f} m/s, law {:.4f} m/s (d_eq {:.3f} mm)", -s.body_velocity(0).z(), vt, d * 1e3));
    CHECK(-s.body_velocity(0).z() == doctest::Approx(vt).epsilon(0.005));
  }
}

TEST_CASE("air drag settings are checked") {
  AirDrag air;
  air.enabled = true;
  air.factor = 0;
  CHECK_THROWS_AS(validate(air, "air"), demcal::core::InputError);
  InteractionTable t({Material{"m", 1e7, 0.3, 1000}});
  t.set_pair(0, 0, PairParams{});
  SystemOptions o;
  o.air = air;
  CHECK_THROWS_WITH_AS(System(t, o), doctest::Contains("options.air.factor"), demcal::core::InputError);
}
