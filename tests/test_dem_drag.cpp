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

// --- Drag laws for gas–particle coupling (Schiller–Naumann, Gidaspow, shape, coarse grain) ---

TEST_CASE("every drag law tends to Stokes' 3πμd as the slip vanishes") {
  const double d = 0.2e-3;
  DragLaw law;
  const double stokes = 3 * std::numbers::pi * law.viscosity * d;
  for (DragCorrelation c : {DragCorrelation::paper, DragCorrelation::schiller_naumann, DragCorrelation::gidaspow}) {
    law.correlation = c;
    CAPTURE(keyword(c));
    CHECK(law.coefficient(0.0, d, 1.0) == doctest::Approx(stokes).epsilon(1e-12));
    CHECK(law.coefficient(1e-6, d, 1.0) == doctest::Approx(stokes).epsilon(1e-3));  // Re ≈ 1.3e-5
  }
  law.shape = ShapeCorrection::haider_levenspiel;
  law.sphericity = 0.64;
  CHECK(law.coefficient(1e-7, d, 1.0) == doctest::Approx(stokes).epsilon(1e-2));
}

TEST_CASE("Schiller–Naumann and Haider–Levenspiel follow the sphere's standard drag curve; shape raises C_D") {
  // Standard sphere drag (Clift, Grace & Weber 1978): C_D ≈ 26.5 at Re 1, 1.09 at Re 100, 0.471 at Re 1000.
  // Haider–Levenspiel's ψ = 1 fit is 7 % high at Re 1 (28.5), hence its wider band.
  const std::vector<std::pair<double, double>> sphere{{1.0, 26.5}, {100.0, 1.09}, {1000.0, 0.471}};
  for (auto [re, cd] : sphere) {
    CAPTURE(re);
    CHECK(drag::schiller_naumann_coefficient(re) == doctest::Approx(cd).epsilon(0.05));
    CHECK(drag::haider_levenspiel_coefficient(re, 1.0) == doctest::Approx(cd).epsilon(0.08));
  }
  CHECK(drag::schiller_naumann_coefficient(1e4) == doctest::Approx(0.44));
  // Newton's regime: the sphere's C_D ≈ 0.405 at Re 10⁴ (Clift et al.).
  CHECK(drag::haider_levenspiel_coefficient(1e4, 1.0) == doctest::Approx(0.405).epsilon(0.08));
  CHECK(drag::haider_levenspiel_coefficient(500, 0.8) > drag::haider_levenspiel_coefficient(500, 1.0));
}

TEST_CASE("Gidaspow: Wen–Yu tends to the single particle in dilute gas; Ergun gives the packed-bed pressure drop") {
  DragLaw law;  // gidaspow
  DragLaw single;
  single.correlation = DragCorrelation::schiller_naumann;
  const double d = 1.5e-3, s = 2.0;
  CHECK(law.coefficient(s, d, 1.0) == doctest::Approx(single.coefficient(s, d, 1.0)).epsilon(1e-12));
  // Crowding raises the drag of each particle: ε_g^(−2.65) (at ε_g·Re).
  CHECK(law.coefficient(s, d, 0.9) > law.coefficient(s, d, 1.0));
  // Ergun (1952): ΔP/L = 150·μ·ε_s²·U/(ε_g³·d²) + 1.75·ρ·ε_s·U²/(ε_g³·d), superficial U = ε_g·s.
  // The bed's drag per unit volume, n·K_p·s with n = ε_s/V_p, balances ε_g·ΔP/L: Gidaspow's β is the model-A
  // coefficient (its gas feels −ε_g∇p); the coupling divides it by ε_g for demcal's −∇p gas (dem/cfd_coupling.hpp).
  const double eps = 0.45, solids = 1 - eps, U = eps * s;
  const double ergun = 150 * law.viscosity * solids * solids * U / (eps * eps * eps * d * d) +
                       1.75 * law.density * solids * U * U / (eps * eps * eps * d);
  const double volume = std::numbers::pi / 6 * d * d * d;
  CHECK(solids / volume * law.coefficient(s, d, eps) * s == doctest::Approx(eps * ergun).epsilon(1e-12));
}

TEST_CASE("coarse-grain drag: a 6× parcel of powder suspends at the real particle's speed") {
  DragLaw law;
  law.correlation = DragCorrelation::paper;
  const double d = 0.212e-3, rho = 1833, h = 6;
  const double real = terminal_velocity(law, d, rho);
  const double parcel = terminal_velocity(law, h * d, rho, h);
  const double unscaled = terminal_velocity(law, h * d, rho);
  MESSAGE(fmt::format("powder 0.212 mm: {:.3f} m/s; 1.272 mm parcel with Sakai scaling {:.3f} m/s, without {:.3f} m/s",
                      real, parcel, unscaled));
  CHECK(parcel == doctest::Approx(real).epsilon(1e-9));
  CHECK(unscaled > 3 * real);
  // The paper's law and the AirDrag of free flight are the same law.
  AirDrag air;
  CHECK(terminal_velocity(air, d, rho) == doctest::Approx(real).epsilon(1e-9));
}

TEST_CASE("drag-law keywords and ranges are checked") {
  CHECK(drag_correlation_from_keyword("gidaspow", "f") == DragCorrelation::gidaspow);
  CHECK(shape_correction_from_keyword("haider_levenspiel", "f") == ShapeCorrection::haider_levenspiel);
  CHECK_THROWS_WITH_AS(drag_correlation_from_keyword("ergun", "gas.drag"), doctest::Contains("gas.drag"),
                       demcal::core::InputError);
  DragLaw law;
  law.sphericity = 1.2;
  CHECK_THROWS_WITH_AS(validate(law, "gas"), doctest::Contains("gas.sphericity"), demcal::core::InputError);
}
