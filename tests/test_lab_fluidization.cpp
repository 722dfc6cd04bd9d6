// Fluidization: the coupled gas through a frozen packed bed against Ergun, the U_mf estimator on a
// curve with a known break, the Wen–Yu and Ergun correlations, a small defluidization run, and the
// config checks.
#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <vector>

#include "demcal/calib/paper_calibration.hpp"
#include "demcal/core/error.hpp"
#include "demcal/dem/cfd_coupling.hpp"
#include "demcal/lab/fluidization_curve.hpp"
#include "demcal/lab/fluidization_test.hpp"
#include "demcal/lab/registry.hpp"

using namespace demcal;
using Vec3 = Eigen::Vector3d;

namespace {

struct FrozenBed {
  double drop_per_length = 0;  // interior −dp/dz [Pa/m]
  double voidage = 0;          // interior cell voidage
};

// A body-centred cubic lattice of fixed spheres (diameter d, cube edge a = Δ/2) filling cell layers
// [6, 18) of a 3 × 3 × 24-cell periodic column, gas rising at U; the pressure gradient between the
// centres of the cells 3.5 layers inside the packing, after the gas has settled. Any lattice of
// spacing Δ/n deposits a uniform voidage by cloud-in-cell (the hat weights sampled at Δ/n sum to n);
// the packing's edges are smeared over a cell, and particles there, seeing that voidage, smear
// their lower drag over the next: two layers at each edge are left out.
FrozenBed frozen_bed(double u, double d, bool model_b, bool with_spheres = true) {
  const double cell = 3e-3, a = cell / 2;
  const int lateral = 3, nz = 24, first = 6, last = 18;
  dem::InteractionTable table({dem::Material{"p", 1e4, 0.3, 1000}});
  table.set_pair(0, 0, dem::PairParams{});
  dem::SystemOptions so;
  so.gravity = Vec3::Zero();
  so.threads = 1;
  dem::System s(table, so);
  const double width = lateral * cell;
  s.set_periodic(0, 0, width);
  s.set_periodic(1, 0, width);
  const int per_row = static_cast<int>(std::lround(width / a));
  for (int k = 0; with_spheres && k < (last - first) * 2; ++k)
    for (int j = 0; j < per_row; ++j)
      for (int i = 0; i < per_row; ++i)
        for (double off : {0.25, 0.75}) {
          dem::SphereSpec sp;
          sp.position = Vec3((i + off) * a, (j + off) * a, first * cell + (k + off) * a);
          sp.radius = d / 2;
          sp.fixed = true;
          s.add_sphere(sp);
        }
  if (!with_spheres) s.add_sphere(dem::SphereSpec{Vec3(width / 2, width / 2, (nz + 5) * cell), Vec3::Zero(), Vec3::Zero(), d / 2, 0, true});
  s.set_time_step(5e-4);
  dem::GasFlow gas(dem::GasGrid{Vec3::Zero(), cell, {lateral, lateral, nz}});
  gas.set_periodic(0);
  gas.set_periodic(1);
  gas.set_boundary(dem::BoxFace::z_low, dem::GasBoundary{dem::GasBoundaryKind::inlet, Vec3(0, 0, u), {}});
  gas.set_boundary(dem::BoxFace::z_high, dem::GasBoundary{dem::GasBoundaryKind::outlet, Vec3::Zero(), {}});
  dem::CfdCouplingOptions co;
  co.dem_steps_per_coupling = 1;
  co.model_b_drag = model_b;
  dem::CfdCoupling coupling(s, gas, co);
  coupling.run(400);
  const double z1 = (first + 3.5) * cell, z2 = (last - 3.5) * cell;
  return {gas.pressure_drop(2, z1, z2) / (z2 - z1), gas.voidage(gas.cell_index(1, 1, (first + last) / 2))};
}

const core::ParameterSet& paper_set() {
  static const core::ParameterSet s = calib::calibrate_from_paper_data({std::string(DEMCAL_SOURCE_DIR) + "/data/paper", 1});
  return s;
}

}  // namespace

TEST_CASE("fluidization: a frozen packed bed's pressure drop is Ergun's with model-B drag, ε_g times it without") {
  // Gidaspow's dense branch is Ergun's equation written as the model-A coefficient β; in demcal's
  // −∇p gas the steady interior gradient is K·u = β·U/ε = ε·Ergun exactly, and β/ε gives Ergun.
  // The lattice makes the interior voidage uniform to round-off and the plug flow makes u = U/ε, so
  // the only error left is the pressure solve's (relative 1e-10): 1e-6 is a tolerance, not a fudge.
  const double d = 1.25e-3;
  const double eps_lattice = 1 - 2 * (std::numbers::pi / 6 * d * d * d) / std::pow(1.5e-3, 3);
  for (double u : {0.02, 0.5, 2.0}) {  // viscous (Re_p 1.7), mixed (41), inertial (166)
    const FrozenBed a = frozen_bed(u, d, false), b = frozen_bed(u, d, true);
    const double ergun = lab::ergun_pressure_gradient(u, d, a.voidage, 1.0, dem::air_density_20c, dem::air_viscosity_20c);
    const double viscous = lab::ergun_pressure_gradient(u, d, a.voidage, 1.0, 0.0, dem::air_viscosity_20c);
    MESSAGE(fmt::format("U {} m/s: voidage {:.4f} (lattice {:.4f}), -dp/dz {:.6g} Pa/m (model B {:.6g}), Ergun {:.6g}, viscous share {:.2f}",
                        u, a.voidage, eps_lattice, a.drop_per_length, b.drop_per_length, ergun, viscous / ergun));
    CHECK(a.voidage == doctest::Approx(eps_lattice).epsilon(1e-9));
    CHECK(b.drop_per_length == doctest::Approx(ergun).epsilon(1e-6));
    CHECK(a.drop_per_length == doctest::Approx(a.voidage * ergun).epsilon(1e-6));
  }
  CHECK(std::abs(frozen_bed(0.5, d, false, false).drop_per_length) < 1e-9);  // the empty periodic column
}

TEST_CASE("fluidization: U_mf is the fixed-bed line's intersection with W/A, exact on a curve with a known break") {
  std::vector<lab::DefluidizationPoint> curve;
  for (double u = 1.2; u > -1e-9; u -= 0.1) curve.push_back({u, u < 0.45 ? 30 + 1000 * u : 480.0 + 0.0 * u});
  // Fixed-bed line 30 + 1000·U meets W/A = 480 at U = 0.45; the points below 0.8·W/A = 384 Pa (U ≤ 0.3) make the fit.
  const lab::MinimumFluidization m = lab::minimum_fluidization(curve, 480.0, 0.8);
  CHECK(m.velocity == doctest::Approx(0.45).epsilon(1e-12));
  CHECK(m.slope == doctest::Approx(1000).epsilon(1e-12));
  CHECK(m.intercept == doctest::Approx(30).epsilon(1e-9));
  CHECK(m.fixed_bed_points == 4);
  CHECK(m.plateau_points == 8);
  CHECK(m.plateau == doctest::Approx(480));
  // A slugging bed's step mean below 0.8·W/A above the branch (ΔP falls) ends the fixed bed there.
  curve.push_back({0.35, 300});
  CHECK(lab::minimum_fluidization(curve, 480.0, 0.8).velocity == doctest::Approx(0.45).epsilon(1e-12));
  CHECK(lab::minimum_fluidization(curve, 480.0, 0.8).fixed_bed_top_velocity == doctest::Approx(0.3));
  curve.pop_back();
  // A measured plateau 5 % low leaves U_mf on the W/A line and reports the plateau as measured.
  for (auto& p : curve)
    if (p.velocity > 0.45) p.pressure_drop = 456;
  CHECK(lab::minimum_fluidization(curve, 480.0, 0.8).velocity == doctest::Approx(0.45).epsilon(1e-12));
  CHECK(lab::minimum_fluidization(curve, 480.0, 0.8).plateau == doctest::Approx(456));
  const std::vector<lab::DefluidizationPoint> fluidized{{1.0, 480}, {0.8, 479}, {0.1, 100}};
  CHECK_THROWS_WITH_AS(lab::minimum_fluidization(fluidized, 480.0, 0.8), doctest::Contains("two"), core::InputError);
}

TEST_CASE("fluidization: Wen–Yu is Ergun at 1/(ψε³) = 14 and (1−ε)/(ψ²ε³) = 11, and Ergun's U_mf balances the weight") {
  // Wen & Yu (1966) took those two ratios as constant; with both, Ergun's U_mf is theirs up to the rounding of 33.7 and 0.0408.
  double eps = 0.4747;  // (1 − ε)ε³ = 11/196
  for (int it = 0; it < 60; ++it) eps = std::cbrt(11.0 / 196.0 / (1 - eps));
  const double psi = 14 * (1 - eps) / 11;
  const double g = 9.81, rho_g = dem::air_density_20c, mu = dem::air_viscosity_20c;
  for (double d : {0.2e-3, 1.366e-3, 5e-3}) {
    const double wy = lab::wen_yu_minimum_fluidization(d, 1279, rho_g, mu, g);
    const double er = lab::ergun_minimum_fluidization(d, 1279, rho_g, mu, eps, psi, g);
    CAPTURE(d);
    CHECK(er == doctest::Approx(wy).epsilon(2e-3));
    CHECK(lab::ergun_pressure_gradient(er, d, eps, psi, rho_g, mu) == doctest::Approx((1 - eps) * (1279 - rho_g) * g).epsilon(1e-12));
  }
  // The seed: d_eq 1.366 mm, 1279 kg/m³ in air: Ar ≈ 1.18e5, Re_mf ≈ 43, U_mf ≈ 0.48 m/s.
  CHECK(lab::archimedes_number(1.366e-3, 1279, rho_g, mu, g) == doctest::Approx(1.175e5).epsilon(0.01));
  CHECK(lab::wen_yu_minimum_fluidization(1.366e-3, 1279, rho_g, mu, g) == doctest::Approx(0.476).epsilon(0.01));
}

TEST_CASE("fluidization: config keys are checked by name and range") {
  auto make = [](const nlohmann::json& j) { return lab::make_virtual_test("fluidization", j); };
  CHECK(make(nlohmann::json::object())->name() == "fluidization");
  CHECK_THROWS_WITH_AS(make({{"blower", 1}}), doctest::Contains("fluidization.blower"), core::InputError);
  CHECK_THROWS_WITH_AS(make({{"column_width_mm", 2}}), doctest::Contains("fluidization.column_width_mm"), core::InputError);
  CHECK_THROWS_WITH_AS(make({{"cell_size_mm", 1.5}}), doctest::Contains("fluidization.cell_size_mm"), core::InputError);
  CHECK_THROWS_WITH_AS(make({{"seeds_quick", 10.5}}), doctest::Contains("fluidization.seeds_quick"), core::InputError);
  CHECK_THROWS_WITH_AS(make({{"velocity_fractions", {1.0, 1.5, 0.5}}}), doctest::Contains("decrease"), core::InputError);
  CHECK_THROWS_WITH_AS(make({{"velocity_fractions", {60, 1, 0.5}}}), doctest::Contains("fluidization.velocity_fractions"), core::InputError);
  CHECK_THROWS_WITH_AS(make({{"drag", "ergun"}}), doctest::Contains("fluidization.drag"), core::InputError);
  CHECK_THROWS_WITH_AS(make({{"model_b_drag", 1}}), doctest::Contains("fluidization.model_b_drag"), core::InputError);
  CHECK_THROWS_WITH_AS(make({{"fixed_bed_fraction", 1.5}}), doctest::Contains("fluidization.fixed_bed_fraction"), core::InputError);
  // The cost bound refuses a run before it starts.
  lab::RunOptions o;
  o.max_particle_steps = 1e6;
  CHECK_THROWS_WITH_AS(make({{"progress", false}})->run(paper_set(), o), doctest::Contains("particle-steps"), core::InputError);
}

TEST_CASE("fluidization: a small seed bed defluidizes near W/A, and its U_mf rises with the seed's density") {
  // 60 seeds in the 6.6 mm periodic column form a bed a few seeds deep, still loose when it starts to
  // move (ε far above the ε_mf ≈ 0.47 Wen–Yu's constants stand for), whose top and bottom are smeared
  // over a 2.2 mm gas cell: its U_mf is compared with Ergun's at its own voidage (within a factor 2),
  // not with Wen–Yu's, and the check that cannot depend on that is the trend with density. Wen–Yu
  // puts U_mf at 2.5 × for four times the density (Ar × 4); 1.5 × is required.
  const nlohmann::json config{{"seeds_quick", 60},     {"velocity_fractions", {6.0, 4.5, 3.3, 2.4, 1.6, 1.0, 0.5}},
                              {"settle_time", 0.15},   {"hold_time_quick", 0.06},
                              {"model_b_drag", true},  {"progress", false}};
  const auto test = lab::make_virtual_test("fluidization", config);
  auto run = [&](double density) {
    core::ParameterSet p = paper_set();
    for (auto& q : p.parameters)
      if (q.name == "seed.density") q.value = density;
    return test->run(p, lab::RunOptions{});
  };
  const lab::Responses light = run(1279), heavy = run(4 * 1279);
  for (const auto* r : {&light, &heavy}) {
    const auto& d = r->diagnostics;
    MESSAGE(fmt::format("rho {}: U_mf {:.3f} m/s = {:.2f} x Wen-Yu, {:.2f} x Ergun at voidage {:.3f}; plateau {:.3f} W/A", d["grain_density_kg_per_m3"].get<double>(),
                        r->value("minimum_fluidization_velocity"), d["umf_over_wen_yu"].get<double>(), d["umf_over_ergun"].get<double>(),
                        d["voidage_at_umf"].get<double>(), r->value("plateau_over_weight")));
    // The plateau is the mean of the steps above U_mf; the slugging bed's ΔP swings by tens of % within
    // a step, and 0.03 s of averaging catches part of a cycle: 25 %.
    CHECK(std::abs(r->value("plateau_over_weight") - 1.0) < 0.25);
    CHECK(d["umf_over_ergun"].get<double>() > 0.5);
    CHECK(d["umf_over_ergun"].get<double>() < 2.0);
    CHECK(d["curve"].size() == 7);
  }
  CHECK(heavy.value("minimum_fluidization_velocity") > 1.5 * light.value("minimum_fluidization_velocity"));
}

TEST_CASE("fluidization: a bed of cohesionless powder parcels with coarse-grain drag defluidizes at Ergun's U_mf of the real powder") {
  // 400 parcels of 6 × 0.212 mm, blown against the screen first (the lattice they are poured on is a
  // loose stack that would not fluidize), then stepped down. Coarse-grain drag gives a parcel bed the
  // real bed's drag per volume, so its U_mf is the real powder's: Ergun's at the bed's own voidage
  // with d = 0.212 mm, within 35 %. A bed only a few gas cells deep settles loose and does not carry
  // its weight, hence 400 parcels.
  const nlohmann::json config{{"bed", "powder"}, {"powder_quick", 400}, {"velocity_fractions", {40, 10, 6, 4, 2.8, 2, 1.4, 1.0, 0.6, 0.3}},
                              {"settle_time", 0.1}, {"hold_time_quick", 0.1}, {"progress", false}};
  core::ParameterSet p = paper_set();
  for (auto& q : p.parameters)
    if (q.name == "powder-powder.surface_energy") q.value = 0;
  const lab::Responses r = lab::make_virtual_test("fluidization", config)->run(p, lab::RunOptions{});
  const auto& d = r.diagnostics;
  MESSAGE(fmt::format("powder bed: U_mf {:.4f} m/s = {:.2f} x Wen-Yu, {:.2f} x Ergun at voidage {:.3f}; plateau {:.3f} W/A; {:.1f} s",
                      r.value("minimum_fluidization_velocity"), d["umf_over_wen_yu"].get<double>(), d["umf_over_ergun"].get<double>(),
                      d["voidage_at_umf"].get<double>(), r.value("plateau_over_weight"), d["wall_time_s"].get<double>()));
  CHECK(d["bed"] == "powder");
  CHECK(d["correlation_diameter_mm"].get<double>() == doctest::Approx(0.212).epsilon(1e-12));
  CHECK(d["curve"][0]["preparation"].get<bool>());
  CHECK(std::abs(d["umf_over_ergun"].get<double>() - 1.0) < 0.35);
  CHECK(std::abs(r.value("plateau_over_weight") - 1.0) < 0.25);
}
