// Gas drag on a sphere: F_D = ½·C_D·ρ_g·A·|u − v|·(u − v) [N] (the paper's Eq. 13), A = π d²/4 [m²],
// Re = ρ_g·|u − v|·d/μ (Eq. 14), C_D(Re) of Eq. 15 (Stokes 24/Re, Allen 10/√Re, Newton 0.44).
//
// Eq. 15 selects the branch by the diameter criterion d ≤ 2.2·[μ²/(ρ(ρs−ρ))]^(1/3), ... which is
// not dimensionally consistent: the textbook criterion is K = d·[gρ(ρs−ρ)/μ²]^(1/3) with bounds
// 4.7, 43.7, 2355, and 2.2, 20.4, 1100 are those bounds divided by g^(1/3) = 2.141 (SI, g = 9.81).
// Both select the regime a particle settles in at its terminal velocity. A particle in general
// motion needs the branch of its own Reynolds number, so the law here switches where neighbouring
// branches meet (24/Re = 10/√Re at Re = 5.76; 10/√Re = 0.44 at Re = 516.5), which keeps C_D
// continuous and gives the same terminal regimes as the paper's criteria. Above Re ≈ 2·10⁵ (the
// drag crisis) 0.44 is kept; seeds and powder in this work stay below Re ≈ 10³.
#pragma once
#include <Eigen/Core>
#include <cmath>
#include <numbers>
#include <string_view>

namespace demcal::dem {

// Air at 20 °C and 1 atm.
inline constexpr double air_density_20c = 1.205;      // [kg/m³]
inline constexpr double air_viscosity_20c = 1.81e-5;  // [Pa·s]

namespace drag {
inline constexpr double stokes_allen_reynolds = 5.76;   // (24/10)²
inline constexpr double allen_newton_reynolds = 516.5;  // (10/0.44)²

// The paper's Eq. 15 as a function of the particle Reynolds number (Re > 0).
inline double paper_drag_coefficient(double reynolds) {
  if (reynolds <= stokes_allen_reynolds) return 24.0 / reynolds;
  if (reynolds <= allen_newton_reynolds) return 10.0 / std::sqrt(reynolds);
  return 0.44;
}
inline double reynolds_number(double slip_speed, double diameter, double gas_density, double gas_viscosity) {
  return gas_density * slip_speed * diameter / gas_viscosity;
}
}  // namespace drag

// Drag of still or moving air on free-flying bodies. factor multiplies C_D: a shape correction for
// non-spherical bodies (1 for a sphere; a seed's C_D exceeds its volume-equivalent sphere's).
struct AirDrag {
  bool enabled = false;
  double density = air_density_20c;      // ρ_g [kg/m³]
  double viscosity = air_viscosity_20c;  // μ [Pa·s]
  double factor = 1.0;                   // C_D multiplier [-]
  Eigen::Vector3d gas_velocity = Eigen::Vector3d::Zero();  // u [m/s]; zero: still air

  // F_D on a body of volume-equivalent diameter d moving at v [N].
  Eigen::Vector3d force(const Eigen::Vector3d& v, double diameter) const {
    const Eigen::Vector3d slip = gas_velocity - v;
    const double s = slip.norm();
    if (s == 0.0) return Eigen::Vector3d::Zero();
    const double cd = factor * drag::paper_drag_coefficient(drag::reynolds_number(s, diameter, density, viscosity));
    const double area = 0.25 * std::numbers::pi * diameter * diameter;
    return (0.5 * cd * density * area * s) * slip;
  }
};

// Terminal settling speed of a sphere under this law in still gas [m/s]: the root of
// ½·C_D(Re(v))·ρ_g·A·v² = (ρ_s − ρ_g)·V·g, found by bisection (C_D·v² rises monotonically with v).
double terminal_velocity(const AirDrag& air, double diameter, double particle_density, double g = 9.81);

// Throws core::InputError naming `field` unless density > 0, viscosity > 0 and factor in (0, 100].
void validate(const AirDrag& air, std::string_view field);

}  // namespace demcal::dem
