// The gas solver's k–ε model against fully developed turbulent channel flow (Colebrook's and Dean's
// friction laws and the log law), the exact decay of homogeneous turbulence, its wall functions' algebra, and its input
// checks. The laminar limit is the Poiseuille case of test_dem_gas_flow.cpp.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <tuple>

#include "demcal/core/error.hpp"
#include "demcal/dem/gas_flow.hpp"

using namespace demcal::dem;
namespace ke = demcal::dem::k_epsilon;

namespace {

GasFlowOptions k_epsilon_options() {
  GasFlowOptions o;
  o.turbulence.model = GasTurbulence::k_epsilon;
  return o;
}

struct ChannelResult {
  double bulk_reynolds = 0.0;     // Re_m = U_b·2h/ν
  double friction = 0.0;          // c_f = τ_w/(½ρU_b²)
  double worst_log_law = 0.0;     // max |u⁺ − (ln y⁺/0.41 + 5.2)|/u⁺ over the log-layer cells
  int log_cells = 0;
  long steps = 0;
};

// A channel of half-height h between walls at z = 0 and 2h, periodic along x and y, driven by the
// body force f = τ_w/h that fixes the friction velocity u_τ = √(τ_w/ρ) = Re_τ·ν/h.
ChannelResult turbulent_channel(double friction_reynolds, int cells_across) {
  const double half = 0.05, rho = air_density_20c, mu = air_viscosity_20c, nu = mu / rho;
  const double u_tau = friction_reynolds * nu / half;
  GasGrid grid{Vec3::Zero(), 2 * half / cells_across, {1, 1, cells_across}};
  GasFlowOptions o = k_epsilon_options();
  o.body_force = Vec3(rho * u_tau * u_tau / half, 0, 0);
  GasFlow gas(grid, o);
  gas.set_periodic(0);
  gas.set_periodic(1);
  const double start = u_tau * (std::log(friction_reynolds) / 0.41 + 5.2);  // a plug near the answer
  gas.set_velocity([&](const Vec3&) { return Vec3(start, 0, 0); });
  gas.set_turbulence(u_tau * u_tau / std::sqrt(ke::c_mu), std::pow(u_tau, 3) / (ke::kappa * 0.2 * half));
  // Settle over 60 h/u_τ, then check the momentum has stopped changing.
  gas.advance(60 * half / u_tau);
  const double before = gas.momentum().x();
  gas.advance(5 * half / u_tau);
  CHECK(std::abs(gas.momentum().x() - before) < 2e-3 * std::abs(before));

  ChannelResult r;
  double sum = 0.0;
  for (int k = 0; k < cells_across; ++k) sum += gas.cell_velocity(gas.cell_index(0, 0, k)).x();
  const double bulk = sum / cells_across;
  r.bulk_reynolds = bulk * 2 * half / nu;
  r.friction = 2 * u_tau * u_tau / (bulk * bulk);
  for (int k = 0; k < cells_across / 2; ++k) {
    const std::size_t c = gas.cell_index(0, 0, k);
    const double y_plus = gas.cell_centre(c).z() * u_tau / nu;
    if (y_plus < 30 || y_plus > 0.3 * friction_reynolds) continue;  // the log layer
    const double u_plus = gas.cell_velocity(c).x() / u_tau;
    r.worst_log_law = std::max(r.worst_log_law, std::abs(u_plus - (std::log(y_plus) / 0.41 + 5.2)) / u_plus);
    ++r.log_cells;
  }
  r.steps = gas.steps();
  return r;
}

// Colebrook's smooth-pipe friction factor, 1/√f = −2 log₁₀(2.51/(Re √f)), as the Fanning c_f = f/4.
double colebrook_smooth_fanning(double reynolds) {
  double x = 8.0;  // 1/√f
  for (int i = 0; i < 60; ++i) x = -2.0 * std::log10(2.51 * x / reynolds);
  return 0.25 / (x * x);
}

}  // namespace

TEST_CASE("k-epsilon: the wall functions give the log law's wall shear in equilibrium, and μ below y* = 11.225") {
  const double rho = 1.2, mu = 1.8e-5, y = 0.002;
  for (double u_tau : {0.2, 0.5, 2.0}) {
    const double k = u_tau * u_tau / std::sqrt(ke::c_mu);  // equilibrium: u* = u_τ
    const double y_plus = rho * u_tau * y / mu;
    const double u_p = u_tau * std::log(ke::wall_e * y_plus) / ke::kappa;  // the log law at y
    const double shear = ke::wall_viscosity(rho, mu, k, y) * u_p / y;
    CHECK(shear == doctest::Approx(rho * u_tau * u_tau).epsilon(1e-12));
    // Production equals dissipation in the equilibrium log layer: G = ρu_τ³/(κy) = ρε.
    CHECK(ke::wall_production(rho, mu, k, y, shear) == doctest::Approx(rho * ke::wall_epsilon(k, y)).epsilon(1e-12));
  }
  CHECK(ke::wall_viscosity(rho, mu, 1e-6, y) == mu);  // y* ≈ 0.1: the viscous sublayer
  CHECK(ke::wall_production(rho, mu, 1e-6, y, 1.0) == 0.0);
}

TEST_CASE("k-epsilon: homogeneous turbulence decays as k0 (1 + t/T)^(-1/(C2-1))") {
  GasGrid grid{Vec3::Zero(), 0.01, {2, 2, 2}};
  GasFlow gas(grid, k_epsilon_options());
  for (int a = 0; a < 3; ++a) gas.set_periodic(a);
  const double k0 = 0.5, e0 = 2.0, period = k0 / e0 / (ke::c2 - 1.0);
  gas.set_turbulence(k0, e0);
  double worst = 0.0;
  for (int i = 1; i <= 40; ++i) {
    // Small steps: the point-implicit destruction is first order in Δt.
    for (int s = 0; s < 200; ++s) gas.step(period / 1000);
    const double exact = ke::decay_k(k0, e0, gas.time());
    for (std::size_t c = 0; c < gas.cell_count(); ++c) worst = std::max(worst, std::abs(gas.turbulent_kinetic_energy(c) / exact - 1));
  }
  MESSAGE(fmt::format("decay over {:.3g} T (k falls to {:.3g} k0): worst relative error of k {:.2e}", gas.time() / period,
                      ke::decay_k(k0, e0, gas.time()) / k0, worst));
  CHECK(worst < 0.005);
  // μ_t follows k and ε: ρC_μk²/ε.
  const std::size_t c = 0;
  CHECK(gas.effective_viscosity(c) - gas.options().viscosity ==
        doctest::Approx(ke::eddy_viscosity(gas.options().density, gas.turbulent_kinetic_energy(c), gas.turbulent_dissipation(c))).epsilon(1e-12));
}

TEST_CASE("k-epsilon: fully developed channel flow follows Dean's friction law and the log law") {
  // Re_τ 600, 1,200 and 2,400 (Re_m ≈ 2.3·10⁴, 5·10⁴ and 10⁵); the first cell sits at y⁺ = 50–60, in
  // the log layer where wall functions belong. Colebrook's smooth pipe at the hydraulic diameter 4h
  // bounds all three at 5 %; the standard model with wall functions falls short of Dean's channel law
  // near Re_m 10⁴ (docs/airflow.md), so there that bound is 8 %.
  for (auto [re_tau, cells, tolerance] : {std::tuple{600.0, 12, 0.08}, std::tuple{1200.0, 20, 0.05}, std::tuple{2400.0, 20, 0.05}}) {
    const ChannelResult r = turbulent_channel(re_tau, cells);
    const double dean = 0.073 * std::pow(r.bulk_reynolds, -0.25);
    const double blasius = 0.079 * std::pow(2 * r.bulk_reynolds, -0.25);  // a pipe of D_h = 4h
    const double colebrook = colebrook_smooth_fanning(2 * r.bulk_reynolds);
    MESSAGE(fmt::format("channel Re_tau {}, {} cells: Re_m {:.0f}, c_f {:.5f}, Dean {:.5f} ({:+.1f} %), at D_h: Colebrook {:.5f} ({:+.1f} %), "
                        "Blasius {:.5f} ({:+.1f} %); log law worst {:.1f} % over {} cells; {} steps",
                        re_tau, cells, r.bulk_reynolds, r.friction, dean, 100 * (r.friction / dean - 1), colebrook,
                        100 * (r.friction / colebrook - 1), blasius, 100 * (r.friction / blasius - 1), 100 * r.worst_log_law,
                        r.log_cells, r.steps));
    CHECK(std::abs(r.friction / colebrook - 1) < 0.05);
    CHECK(std::abs(r.friction / dean - 1) < tolerance);
    CHECK(r.log_cells >= 2);
    CHECK(r.worst_log_law < 0.05);
  }
}

TEST_CASE("k-epsilon: bad input names the field") {
  GasGrid grid{Vec3::Zero(), 0.01, {2, 2, 4}};
  {
    GasFlowOptions o = k_epsilon_options();
    o.eddy_viscosity = 1e-4;
    CHECK_THROWS_WITH_AS(GasFlow(grid, o), doctest::Contains("gas.eddy_viscosity"), demcal::core::InputError);
  }
  {
    GasFlowOptions o = k_epsilon_options();
    o.turbulence.inlet_intensity = 2.0;
    CHECK_THROWS_WITH_AS(GasFlow(grid, o), doctest::Contains("gas.turbulence.inlet_intensity"), demcal::core::InputError);
  }
  {
    GasFlow gas(grid, k_epsilon_options());  // an inlet without a length scale
    gas.set_boundary(BoxFace::z_low, GasBoundary{GasBoundaryKind::inlet, Vec3(0, 0, 1), {}});
    gas.set_boundary(BoxFace::z_high, GasBoundary{GasBoundaryKind::outlet, Vec3::Zero(), {}});
    CHECK_THROWS_WITH_AS(gas.advance(0.01), doctest::Contains("gas.turbulence.inlet_length_scale"), demcal::core::InputError);
  }
  {
    GasFlow gas(grid, k_epsilon_options());  // a closed box and no initial k, ε
    CHECK_THROWS_WITH_AS(gas.advance(0.01), doctest::Contains("gas.turbulence"), demcal::core::InputError);
    CHECK_THROWS_WITH_AS(gas.set_turbulence(-1, 1), doctest::Contains("gas.turbulence.k"), demcal::core::InputError);
  }
  CHECK_THROWS_WITH_AS(gas_turbulence_from("k-omega", "mixing.turbulence"), doctest::Contains("mixing.turbulence"), demcal::core::InputError);
}
